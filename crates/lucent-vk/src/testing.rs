//! Helpers for tests that run under the validation layer — this crate's and every GPU crate's:
//! a validated context, and checks that no warning or error was reported and nothing leaked.

use crate::{Context, ContextConfig, ValidationMessage};

/// A config with validation on, plus synchronization validation unless
/// `LUCENT_SYNC_VALIDATE=0`, and verbose messages with `LUCENT_VALIDATE_VERBOSE=1`.
pub fn validated_config(app_name: &str) -> ContextConfig {
    ContextConfig {
        app_name: app_name.into(),
        validation: true,
        sync_validation: std::env::var("LUCENT_SYNC_VALIDATE").map_or(true, |v| v != "0"),
        validation_verbose: std::env::var("LUCENT_VALIDATE_VERBOSE").is_ok_and(|v| v == "1"),
        ..Default::default()
    }
}

/// A validated context from `config` (validation forced on). Panics when it cannot be made.
pub fn validated_context(mut config: ContextConfig) -> Context {
    config.validation = true;
    let ctx = Context::new(&config)
        .expect("create a Vulkan context (scripts/setup.sh installs lavapipe)");
    assert!(
        ctx.validation_enabled(),
        "the validation layer is not active"
    );
    ctx
}

fn report(messages: &[ValidationMessage]) -> Option<String> {
    let bad: Vec<String> = messages
        .iter()
        .filter(|m| m.is_problem())
        .map(|m| m.to_string())
        .collect();
    (!bad.is_empty()).then(|| format!("{} validation problem(s):\n{}", bad.len(), bad.join("\n")))
}

/// Panics if a warning or error has been reported so far.
pub fn assert_clean_so_far(ctx: &Context) {
    if let Some(r) = report(&ctx.validation_messages()) {
        panic!("{r}");
    }
}

/// Destroys the context and panics on any warning or error (teardown included: leaked
/// objects are reported when the device is destroyed) or on live lucent-vk resources.
pub fn finish_clean(ctx: Context) {
    let live = ctx.live_resources();
    if let Some(r) = report(&ctx.finish()) {
        panic!("{r}");
    }
    assert_eq!(live, 0, "resources leaked");
}
