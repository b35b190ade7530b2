//! Headless instance creation, with optional Khronos validation and a collecting messenger.

use std::ffi::{c_char, CStr};

use ash::vk;

use crate::device::{self, DeviceInfo};
use crate::error::{VkCall, VkError, VkResult};
use crate::validation::{messenger_info, CallbackState, MessageSink};

/// Name of the Khronos validation layer.
pub const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Vulkan API version the instance asks for.
pub const INSTANCE_API_VERSION: u32 = vk::API_VERSION_1_3;

/// True when `LUCENT_VALIDATE` is `1`/`true`/`yes` (forces validation on).
pub fn validation_forced_by_env() -> bool {
    env_flag(std::env::var("LUCENT_VALIDATE").ok().as_deref())
}

/// `1`, `true`, `yes`, `on` (any case, surrounding blanks ignored) are true.
fn env_flag(value: Option<&str>) -> bool {
    value.is_some_and(|v| {
        let v = v.trim().to_ascii_lowercase();
        v == "1" || v == "true" || v == "yes" || v == "on"
    })
}

/// Options of instance creation.
#[derive(Debug, Clone)]
pub(crate) struct InstanceOptions<'a> {
    pub app_name: &'a str,
    pub validation: bool,
    pub verbose: bool,
    pub sync_validation: bool,
    pub window: bool,
}

/// The window-system instance extensions Lucent can present through.
pub const SURFACE_EXTENSIONS: [&CStr; 4] = [
    ash::khr::surface::NAME,
    ash::khr::xlib_surface::NAME,
    ash::khr::xcb_surface::NAME,
    ash::khr::wayland_surface::NAME,
];

struct DebugParts {
    loader: ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
}

/// An instance plus (optionally) its debug messenger. Destroy with [`InstanceParts::destroy`].
pub(crate) struct InstanceParts {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    debug: Option<DebugParts>,
    /// Must outlive the instance: the callback dereferences it.
    _state: Option<Box<CallbackState>>,
    pub validation: bool,
}

impl InstanceParts {
    pub(crate) fn new(opts: &InstanceOptions<'_>, sink: &MessageSink) -> VkResult<Self> {
        // SAFETY: loading libvulkan.so.1 runs its initialisers; that is the documented way to get
        // an entry with the `loaded` feature.
        let entry = unsafe { ash::Entry::load()? };

        let mut layers: Vec<*const c_char> = Vec::new();
        let mut extensions: Vec<*const c_char> = Vec::new();
        let mut sync_validation = false;
        if opts.validation {
            // SAFETY: plain enumeration calls on a loaded entry.
            let avail_layers = unsafe { entry.enumerate_instance_layer_properties() }
                .vk("vkEnumerateInstanceLayerProperties")?;
            let has_layer = avail_layers
                .iter()
                .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
            if !has_layer {
                return Err(VkError::ValidationLayerMissing);
            }
            // SAFETY: as above.
            let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
                .vk("vkEnumerateInstanceExtensionProperties")?;
            // SAFETY: as above; the layer name is a valid C string.
            let layer_exts =
                unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                    .vk("vkEnumerateInstanceExtensionProperties(layer)")?;
            let has = |list: &[vk::ExtensionProperties], name: &CStr| {
                list.iter()
                    .any(|e| e.extension_name_as_c_str().ok() == Some(name))
            };
            if !has(&exts, ash::ext::debug_utils::NAME)
                && !has(&layer_exts, ash::ext::debug_utils::NAME)
            {
                return Err(VkError::DebugUtilsMissing);
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
            if opts.sync_validation {
                if has(&layer_exts, ash::ext::validation_features::NAME) {
                    extensions.push(ash::ext::validation_features::NAME.as_ptr());
                    sync_validation = true;
                } else {
                    tracing::warn!(
                        "VK_EXT_validation_features missing: no synchronization validation"
                    );
                }
            }
        }

        if opts.window {
            // SAFETY: plain enumeration call on a loaded entry.
            let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
                .vk("vkEnumerateInstanceExtensionProperties")?;
            let has = |name: &CStr| {
                exts.iter()
                    .any(|e| e.extension_name_as_c_str().ok() == Some(name))
            };
            if !has(ash::khr::surface::NAME) {
                return Err(VkError::SurfaceUnsupported(
                    "the Vulkan loader offers no VK_KHR_surface".into(),
                ));
            }
            extensions.extend(
                SURFACE_EXTENSIONS
                    .iter()
                    .filter(|e| has(e))
                    .map(|e| e.as_ptr()),
            );
        }

        let app_name = std::ffi::CString::new(opts.app_name.replace('\0', " "))
            .unwrap_or_else(|_| c"lucent".to_owned());
        let app_info = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .application_version(1)
            .engine_name(c"lucent")
            .engine_version(1)
            .api_version(INSTANCE_API_VERSION);

        let state = opts
            .validation
            .then(|| Box::new(CallbackState { sink: sink.clone() }));
        let mut messenger_ci = state.as_ref().map(|s| messenger_info(s, opts.verbose));
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut vfeatures =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);

        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if let Some(ci) = messenger_ci.as_mut() {
            // Catches messages from vkCreateInstance / vkDestroyInstance themselves.
            create_info = create_info.push_next(ci);
        }
        if sync_validation {
            create_info = create_info.push_next(&mut vfeatures);
        }

        // SAFETY: every pointer in `create_info` (names, app info, chained structs) points to
        // locals that live until after this call.
        let instance =
            unsafe { entry.create_instance(&create_info, None) }.vk("vkCreateInstance")?;

        let debug = match state.as_ref() {
            Some(s) => {
                let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
                let info = messenger_info(s, opts.verbose);
                // SAFETY: the instance was created with VK_EXT_debug_utils; `info.user_data`
                // points into the boxed state, which lives as long as `InstanceParts`.
                match unsafe { loader.create_debug_utils_messenger(&info, None) } {
                    Ok(messenger) => Some(DebugParts { loader, messenger }),
                    Err(result) => {
                        // SAFETY: nothing was created from the instance yet.
                        unsafe { instance.destroy_instance(None) };
                        return Err(VkError::Vulkan {
                            call: "vkCreateDebugUtilsMessengerEXT",
                            result,
                        });
                    }
                }
            }
            None => None,
        };

        Ok(Self {
            entry,
            instance,
            debug,
            _state: state,
            validation: opts.validation,
        })
    }

    /// Destroy the messenger and the instance. All child objects must be gone.
    ///
    /// # Safety
    /// Must be called once, after every object created from the instance has been destroyed.
    pub(crate) unsafe fn destroy(&mut self) {
        // SAFETY: guaranteed by the caller; the messenger is destroyed before its instance.
        unsafe {
            if let Some(d) = self.debug.take() {
                d.loader.destroy_debug_utils_messenger(d.messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Enumerate all physical devices (a short-lived instance without validation is created).
pub fn list_devices() -> VkResult<Vec<DeviceInfo>> {
    let sink = MessageSink::default();
    let mut parts = InstanceParts::new(
        &InstanceOptions {
            app_name: "lucent-devices",
            validation: false,
            verbose: false,
            sync_validation: false,
            window: false,
        },
        &sink,
    )?;
    let result =
        device::enumerate(&parts.instance).map(|v| v.into_iter().map(|(_, i)| i).collect());
    // SAFETY: no object was created from this instance.
    unsafe { parts.destroy() };
    result
}

#[cfg(test)]
mod tests {
    #[test]
    fn env_flag_values() {
        for v in ["1", "true", " YES ", "On"] {
            assert!(super::env_flag(Some(v)), "{v}");
        }
        for v in [None, Some(""), Some("0"), Some("false"), Some("no")] {
            assert!(!super::env_flag(v), "{v:?}");
        }
    }
}
