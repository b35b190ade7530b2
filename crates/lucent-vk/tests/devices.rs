//! Device enumeration and selection on lavapipe.

mod common;

use lucent_vk::{list_devices, Context, DeviceSelector, DeviceType, VkError};

#[test]
fn lists_lavapipe_with_ray_tracing() {
    let devices = list_devices().expect("list devices");
    assert!(!devices.is_empty());
    let lvp = devices
        .iter()
        .find(|d| d.name.to_lowercase().contains("llvmpipe"))
        .unwrap_or_else(|| panic!("no llvmpipe among {devices:#?}"));
    assert_eq!(lvp.device_type, DeviceType::Cpu);
    assert!(lvp.api_version.at_least(1, 3), "{}", lvp.api_version);
    assert!(!lvp.driver_name.is_empty());
    assert!(lvp.ext_acceleration_structure);
    assert!(lvp.ext_ray_tracing_pipeline);
    assert!(lvp.ext_deferred_host_operations);
    assert!(
        lvp.supports_ray_tracing(),
        "{:?}",
        lvp.ray_tracing_missing()
    );
    assert!(
        lvp.unsuitable_reason().is_none(),
        "{:?}",
        lvp.unsuitable_reason()
    );
    let f = &lvp.features;
    assert!(f.buffer_device_address && f.descriptor_indexing && f.runtime_descriptor_array);
    assert!(f.shader_sampled_image_array_non_uniform_indexing);
    assert!(f.synchronization2 && f.dynamic_rendering);
    let rt = lvp.rt_properties.expect("rt properties");
    assert!(rt.shader_group_handle_size >= 16);
    assert!(rt.shader_group_base_alignment.is_power_of_two());
    assert!(rt.shader_group_handle_alignment.is_power_of_two());
    assert!(rt.max_ray_recursion_depth >= 1);
    assert!(rt
        .min_acceleration_structure_scratch_offset_alignment
        .is_power_of_two());
    // The report prints.
    let text = lvp.to_string();
    assert!(text.contains("ray tracing: yes"), "{text}");
}

#[test]
fn selects_by_name_and_index() {
    let ctx = common::context_with(lucent_vk::ContextConfig {
        device: DeviceSelector::Name("LLVMPIPE".into()),
        ..common::validated_config()
    });
    assert!(ctx.info().name.contains("llvmpipe"));
    assert!(
        ctx.ray_tracing(),
        "{:?}",
        ctx.ray_tracing_unavailable_reason()
    );
    let props = ctx.rt_properties().copied().expect("rt props");
    assert_eq!(Some(props), ctx.info().rt_properties);
    let index = ctx.info().index;
    common::finish(ctx);

    let ctx = common::context_with(lucent_vk::ContextConfig {
        device: DeviceSelector::Index(index),
        ..common::validated_config()
    });
    assert_eq!(ctx.info().index, index);
    common::finish(ctx);
}

#[test]
fn bad_selectors_are_clear_errors() {
    let err = Context::new(&lucent_vk::ContextConfig {
        device: DeviceSelector::Index(999),
        ..Default::default()
    })
    .unwrap_err();
    assert!(matches!(err, VkError::NoMatchingDevice(_)), "{err}");
    let err = Context::new(&lucent_vk::ContextConfig {
        device: DeviceSelector::Name("no such gpu".into()),
        ..Default::default()
    })
    .unwrap_err();
    assert!(err.to_string().contains("no such gpu"), "{err}");
}

#[test]
fn auto_selection_prefers_discrete_then_integrated() {
    let devices = list_devices().expect("list devices");
    let chosen = lucent_vk::select_device(&devices, &DeviceSelector::Auto).expect("select");
    let best_rank = devices
        .iter()
        .filter(|d| d.unsuitable_reason().is_none())
        .map(|d| d.device_type.preference_rank())
        .min()
        .unwrap();
    assert_eq!(devices[chosen].device_type.preference_rank(), best_rank);
}
