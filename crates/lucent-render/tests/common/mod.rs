//! Helpers shared by the integration tests: validated contexts, a clean-teardown check, a
//! small RNG. The corpus comes from `lucent_testdata`.
#![allow(dead_code, unused_imports)]

use lucent_vk::{Context, ContextConfig, ValidationMessage};

/// A validated context (synchronization validation too unless LUCENT_SYNC_VALIDATE=0).
pub fn context_with(ray_tracing: bool) -> Context {
    let config = lucent_vk::ContextConfig {
        ray_tracing,
        ..lucent_vk::testing::validated_config("lucent-render-tests")
    };
    lucent_vk::testing::validated_context(config)
}

/// A validated context with ray tracing (the tests need it; lavapipe has it).
pub fn context() -> Context {
    let ctx = context_with(true);
    assert!(
        ctx.ray_tracing(),
        "ray tracing unavailable: {:?}",
        ctx.ray_tracing_unavailable_reason()
    );
    ctx
}

pub use lucent_vk::testing::assert_clean_so_far;

pub use lucent_vk::testing::finish_clean as finish;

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

    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Assert the mirror is in sync with the scene.
pub fn assert_in_sync(
    ctx: &Context,
    gpu: &lucent_render::GpuScene,
    scene: &lucent_scene::Scene,
    what: &str,
) {
    let m = gpu.validate(ctx, scene).expect("validate");
    assert!(
        m.is_empty(),
        "{what}: {} mismatch(es):\n{}",
        m.len(),
        m.iter()
            .take(20)
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
}
