//! What the CLI tests share: the real binary, run with arguments, and what every refused
//! command must show.
// Each test binary includes this module and uses a part of it.
#![allow(dead_code)]

use std::fmt::Debug;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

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

/// Runs `cmd` with a deadline; a run past it is killed and fails the test (a limit is tested by
/// its refusal coming before the work, not by waiting for the work).
pub fn run_with_deadline(mut cmd: Command, deadline: Duration) -> Output {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > deadline {
            child.kill().ok();
            child.wait().ok();
            panic!("{cmd:?} ran longer than {deadline:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// [`run_with_deadline`] of `eaplan args`.
pub fn eaplan_with_deadline(args: &[&str], deadline: Duration) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_eaplan"));
    cmd.args(args);
    run_with_deadline(cmd, deadline)
}

/// What `o` printed on stdout.
pub fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// What `o` printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// The JSON document `o` printed (it must have succeeded).
pub fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "exit {:?}: {}", o.status, stderr(o));
    serde_json::from_slice(&o.stdout).expect("JSON output")
}

/// A fresh scratch directory `eaplan-<tag>-<name>-<pid>` for one test.
pub fn scratch_dir(tag: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-{tag}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `eaplan args`, which must succeed: its stdout.
#[track_caller]
pub fn ok(args: &[&str]) -> String {
    let o = eaplan(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}
