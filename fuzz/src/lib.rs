//! The fuzz targets' pipeline: the same module `crates/lucent-scene/tests/fuzz_regressions.rs`
//! replays saved findings with, so a finding fails there exactly as it failed here.

#[path = "../../crates/lucent-scene/tests/fuzz_pipeline/mod.rs"]
pub mod pipeline;

use std::sync::OnceLock;

use pipeline::{Dirs, Mode};

/// Runs one input. `LUCENT_FUZZ_TOLERATE_KNOWN=1` lets the open findings listed in
/// `pipeline::KNOWN` pass (to fuzz past them); without it every finding is a crash.
pub fn check(data: &[u8]) {
    static SETUP: OnceLock<(Dirs, Mode)> = OnceLock::new();
    let (dirs, mode) = SETUP.get_or_init(|| {
        let tolerate = std::env::var("LUCENT_FUZZ_TOLERATE_KNOWN").is_ok_and(|v| v == "1");
        let mode = if tolerate {
            Mode::TolerateKnown
        } else {
            Mode::Strict
        };
        (Dirs::new("libfuzzer"), mode)
    });
    pipeline::run(data, dirs, *mode);
}
