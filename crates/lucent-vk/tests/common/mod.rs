//! Shared helpers of the integration tests: validated contexts and a clean-teardown check.
#![allow(dead_code, unused_imports)]

use lucent_vk::{Context, ContextConfig};

/// Config with validation on (the tests always run under the Khronos layer).
pub fn validated_config() -> ContextConfig {
    lucent_vk::testing::validated_config("lucent-vk-tests")
}

/// A validated context with default settings.
pub fn context() -> Context {
    context_with(validated_config())
}

/// A validated context from `config` (validation forced on).
pub fn context_with(config: ContextConfig) -> Context {
    lucent_vk::testing::validated_context(config)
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
}

/// Little-endian u32s from bytes.
pub fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
