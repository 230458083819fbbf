//! What the CLI tests share: the real binary, run with arguments, and what every refused
//! command must show.
// Each test binary includes this module and uses a part of it.
#![allow(dead_code)]

use std::fmt::Debug;
use std::process::{Command, Output};

/// Runs the `eaplan` binary of this build with `args`.
pub fn eaplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .output()
        .expect("run eaplan")
}

/// What every refused command shows: a failure exit, nothing on stdout, and exactly one line
/// on stderr, `error: …`, with no panic. `context` (the arguments, the file) goes into the
/// failure messages. Returns the exit code and the line.
#[track_caller]
pub fn refusal_of(o: &Output, context: &dyn Debug) -> (i32, String) {
    let err = String::from_utf8_lossy(&o.stderr).trim_end().to_string();
    assert!(!o.status.success(), "{context:?} should fail");
    assert!(
        o.stdout.is_empty(),
        "{context:?}: partial output on stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(err.lines().count(), 1, "{context:?}: not one line: {err}");
    assert!(err.starts_with("error: "), "{context:?}: {err}");
    assert!(!err.contains("panicked"), "{context:?}: {err}");
    (o.status.code().expect("an exit code, not a signal"), err)
}

/// [`refusal_of`] with exit `code` and `needle` in the line; returns the line.
#[track_caller]
pub fn refused_with(o: &Output, context: &dyn Debug, code: i32, needle: &str) -> String {
    let (got, err) = refusal_of(o, context);
    assert_eq!(got, code, "{context:?}: {err}");
    assert!(
        err.contains(needle),
        "{context:?}: want {needle:?} in: {err}"
    );
    err
}

/// Runs `eaplan args`, which must be refused ([`refusal_of`]): its exit code and line.
#[track_caller]
pub fn fails(args: &[&str]) -> (i32, String) {
    refusal_of(&eaplan(args), &args)
}

/// Bad input: `eaplan args` exits 2 with one line containing `needle` ([`refused_with`]).
#[track_caller]
pub fn usage_error(args: &[&str], needle: &str) -> String {
    refused_with(&eaplan(args), &args, 2, needle)
}

/// Bad input: `o` exited 2 with one line containing `needle` ([`refused_with`]).
#[track_caller]
pub fn usage_error_of(o: &Output, needle: &str) -> String {
    refused_with(o, &"the command", 2, needle)
}
