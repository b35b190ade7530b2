//! Shared helpers of the integration tests: validated contexts and a clean-teardown check.
#![allow(dead_code)]

use lucent_vk::{Context, ContextConfig, ValidationMessage};

/// Config with validation on (the tests always run under the Khronos layer).
pub fn validated_config() -> ContextConfig {
    ContextConfig {
        app_name: "lucent-vk-tests".into(),
        validation: true,
        // Synchronization validation too, unless LUCENT_SYNC_VALIDATE=0.
        sync_validation: std::env::var("LUCENT_SYNC_VALIDATE").map_or(true, |v| v != "0"),
        validation_verbose: std::env::var("LUCENT_VALIDATE_VERBOSE").is_ok_and(|v| v == "1"),
        ..Default::default()
    }
}

/// A validated context with default settings.
pub fn context() -> Context {
    context_with(validated_config())
}

/// A validated context from `config` (validation forced on).
pub fn context_with(mut config: ContextConfig) -> Context {
    config.validation = true;
    let ctx = Context::new(&config).expect("create Vulkan context");
    assert!(ctx.validation_enabled());
    ctx
}

fn problems(msgs: &[ValidationMessage]) -> Vec<&ValidationMessage> {
    msgs.iter().filter(|m| m.is_problem()).collect()
}

/// Assert no warning/error message has been collected so far.
pub fn assert_clean_so_far(ctx: &Context) {
    let msgs = ctx.validation_messages();
    let bad = problems(&msgs);
    assert!(
        bad.is_empty(),
        "{} validation problem(s):\n{}",
        bad.len(),
        bad.iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Destroy the context and assert: no live lucent-vk resources and no warning/error message,
/// including those raised while destroying the device (leaked objects).
pub fn finish(ctx: Context) {
    let live = ctx.live_resources();
    let msgs = ctx.finish();
    let bad = problems(&msgs);
    assert!(
        bad.is_empty(),
        "{} validation problem(s):\n{}",
        bad.len(),
        bad.iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(live, 0, "resources leaked");
}

/// SPIR-V words of a shader compiled by build.rs.
#[macro_export]
macro_rules! spirv {
    ($name:literal) => {
        lucent_vk::spirv_words(include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv")))
            .expect("valid SPIR-V")
    };
}

/// Deterministic pseudo-random numbers (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
}

/// Little-endian u32s from bytes.
pub fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
