//! Replays every input the fuzzers found (`tests/fuzz-regressions/`) through the fuzz
//! targets' own pipeline (`tests/fuzz_pipeline/`): load → flatten → save as .gltf and .glb →
//! reload → same flattening, saving a fixed point. Each file must end in a clean refusal (a
//! message, no panic) or a full round trip — except the files of a finding still listed in
//! `fuzz_pipeline::KNOWN` (named `<id>-…`), which must still fail with that finding's message,
//! so that fixing one tells you to take it off the list.

mod fuzz_pipeline;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use fuzz_pipeline::{Dirs, Mode, Outcome, KNOWN};

fn regression_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("read {}: {e}", dir.display()))
        .map(|e| e.expect("read a directory entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "gltf" || e == "glb"))
        .collect();
    files.sort();
    files
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a panic without a message".into())
}

#[test]
fn every_fuzz_finding_is_refused_cleanly_or_round_trips() {
    let files = regression_files();
    assert!(
        !files.is_empty(),
        "tests/fuzz-regressions/ holds no .gltf or .glb file"
    );
    let dirs = Dirs::new("regressions");
    let mut problems = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(path).unwrap();
        let result = catch_unwind(AssertUnwindSafe(|| {
            fuzz_pipeline::run(&bytes, &dirs, Mode::Strict)
        }))
        .map_err(panic_message);
        let open = KNOWN.iter().find(|k| name.starts_with(k.id));
        match (open, result) {
            (None, Ok(Outcome::Refused(message))) => eprintln!("{name}: refused: {message}"),
            (None, Ok(outcome)) => eprintln!("{name}: {outcome:?}"),
            (None, Err(message)) => problems.push(format!("{name}: {message}")),
            (Some(known), Err(message)) if message.contains(known.message) => {
                eprintln!("{name}: still open ({}): {message}", known.id)
            }
            (Some(known), Err(message)) => problems.push(format!(
                "{name}: expected the open finding {} ({:?}), got: {message}",
                known.id, known.message
            )),
            (Some(known), Ok(outcome)) => problems.push(format!(
                "{name}: {outcome:?} — finding {} looks fixed: remove it from KNOWN",
                known.id
            )),
        }
    }
    assert!(
        problems.is_empty(),
        "{} of {} regression inputs:\n{}",
        problems.len(),
        files.len(),
        problems.join("\n")
    );
}

#[test]
fn every_open_finding_has_a_regression_file() {
    let files = regression_files();
    for known in KNOWN {
        assert!(
            files.iter().any(|p| p
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(known.id))),
            "open finding {} has no file in tests/fuzz-regressions/",
            known.id
        );
    }
}
