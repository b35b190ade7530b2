//! What every test of the `lucent` binary needs: running it.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs the `lucent` binary with `args` (without `LUCENT_LOG`, so the output is the default).
pub fn lucent(args: &[&str]) -> Output {
    lucent_with(args, &[])
}

/// [`lucent`] with extra environment variables.
pub fn lucent_with(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_lucent"));
    cmd.args(args).env_remove("LUCENT_LOG");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run lucent")
}
