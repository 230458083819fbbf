//! What the CLI tests share: the real binary, run with arguments.

use std::process::{Command, Output};

/// Runs the `eaplan` binary of this build with `args`.
pub fn eaplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .output()
        .expect("run eaplan")
}
