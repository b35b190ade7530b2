//! Collection of validation-layer messages through `VK_EXT_debug_utils`.

use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

use ash::vk;

/// Severity of a collected message (mirrors `VkDebugUtilsMessageSeverityFlagBitsEXT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// Diagnostic chatter.
    Verbose,
    /// Informational (loader, layer start-up, ...).
    Info,
    /// Likely misuse or bad practice.
    Warning,
    /// A violation of the specification.
    Error,
}

impl Severity {
    fn from_vk(flags: vk::DebugUtilsMessageSeverityFlagsEXT) -> Self {
        if flags.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            Severity::Error
        } else if flags.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            Severity::Warning
        } else if flags.contains(vk::DebugUtilsMessageSeverityFlagsEXT::INFO) {
            Severity::Info
        } else {
            Severity::Verbose
        }
    }
}

/// One message delivered by the validation layer (or the loader) to our messenger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ValidationMessage {
    /// Message severity.
    pub severity: Severity,
    /// Message type bits (general / validation / performance), as raw `vk` flags.
    pub kind: vk::DebugUtilsMessageTypeFlagsEXT,
    /// The VUID or other message id name (may be empty).
    pub id_name: String,
    /// The numeric message id.
    pub id_number: i32,
    /// Full message text.
    pub text: String,
}

impl ValidationMessage {
    /// Warning or error severity.
    pub fn is_problem(&self) -> bool {
        self.severity >= Severity::Warning
    }
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{:?}] {}: {}", self.severity, self.id_name, self.text)
    }
}

/// The shared sink the messenger callback appends to.
pub type MessageSink = Arc<Mutex<Vec<ValidationMessage>>>;

/// Boxed state handed to the callback as `pUserData`. Lives at a stable heap address
/// until the instance (and messenger) are destroyed.
pub(crate) struct CallbackState {
    pub(crate) sink: MessageSink,
}

fn cstr_lossy(ptr: *const std::ffi::c_char) -> String {
    if ptr.is_null() {
        return String::new();
    }
    // SAFETY: the layer passes NUL-terminated strings that live for the duration of the callback;
    // null was handled above.
    unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned()
}

/// The `PFN_vkDebugUtilsMessengerCallbackEXT` installed by the context.
///
/// # Safety
/// Called by the Vulkan loader only: `data` must be null or a valid callback-data struct and
/// `user` null or the `CallbackState` pointer registered with the messenger.
pub(crate) unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `data` is a valid callback-data struct for the duration of this call (Vulkan spec),
    // and `user` is the `CallbackState` box pointer we registered, which outlives the messenger.
    let (data, state) = unsafe { (&*data, &*(user as *const CallbackState)) };
    let msg = ValidationMessage {
        severity: Severity::from_vk(severity),
        kind,
        id_name: cstr_lossy(data.p_message_id_name),
        id_number: data.message_id_number,
        text: cstr_lossy(data.p_message),
    };
    match msg.severity {
        Severity::Error => tracing::error!(target: "lucent_vk::validation", "{msg}"),
        Severity::Warning => tracing::warn!(target: "lucent_vk::validation", "{msg}"),
        Severity::Info => tracing::debug!(target: "lucent_vk::validation", "{msg}"),
        Severity::Verbose => tracing::trace!(target: "lucent_vk::validation", "{msg}"),
    }
    if let Ok(mut v) = state.sink.lock() {
        v.push(msg);
    }
    vk::FALSE
}

/// Messenger create info used both in the instance `pNext` chain and for the persistent messenger.
pub(crate) fn messenger_info(
    state: &CallbackState,
    verbose: bool,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    let mut severity = vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR;
    if verbose {
        severity |= vk::DebugUtilsMessageSeverityFlagsEXT::INFO
            | vk::DebugUtilsMessageSeverityFlagsEXT::VERBOSE;
    }
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(severity)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(state as *const CallbackState as *mut c_void)
}
