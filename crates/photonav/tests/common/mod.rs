//! What the CLI tests share: the binary, run from the repository root as a user would.

// Each test file uses its own part of this module.
#![allow(dead_code)]

use std::process::{Command, Output};

/// The repository root (configs/, scenarios/, models/ are relative to it).
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
/// The `photonav` binary under test.
pub const EXE: &str = env!("CARGO_BIN_EXE_photonav");

/// Runs `photonav ARGS` in the repository root.
pub fn photonav(args: &[&str]) -> Output {
    Command::new(EXE)
        .args(args)
        .current_dir(ROOT)
        .output()
        .unwrap()
}
