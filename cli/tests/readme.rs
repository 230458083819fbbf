//! Every `eaplan …` command of the shell code blocks of README.md and py/README.md runs as
//! written, against the built binary.
//!
//! The extraction is generic, so it follows the READMEs as they change: every fenced block
//! whose language is `sh`, `bash`, `shell` or `console` is read line by line (a trailing `\`
//! joins lines, a leading `$ ` prompt is dropped), and every line whose command (after
//! `VAR=value` assignments) is `eaplan` runs with `sh -c`, in document order, in one scratch
//! directory with the repository's top-level entries linked in (so `tests/data/…` paths work
//! and a file written by one line, such as `lgm50.json`, is there for the next). Other lines
//! (`cargo run`, `pip`, `./scripts/test-all.sh`) are skipped. A line must exit 0, or the code
//! given by a trailing `# exit N` comment. A block preceded by the line `<!-- no-run -->` is
//! skipped entirely. The companion for Python blocks is `py/tests/test_readme_blocks.py`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const NO_RUN: &str = "<!-- no-run -->";
const SHELLS: &[&str] = &["sh", "bash", "shell", "console"];
const TIMEOUT: Duration = Duration::from_secs(300);

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A fenced block: the line of its opening fence (1-based), its language, its lines, and
/// whether it may run.
#[derive(Debug, PartialEq)]
struct Block {
    line: usize,
    lang: String,
    body: Vec<String>,
    runnable: bool,
}

fn blocks(text: &str) -> Vec<Block> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        let ch = match t.chars().next() {
            Some(c @ ('`' | '~')) => c,
            _ => {
                i += 1;
                continue;
            }
        };
        let n = t.chars().take_while(|&c| c == ch).count();
        if n < 3 {
            i += 1;
            continue;
        }
        let lang = t[n..]
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_lowercase();
        let closes = |l: &str| {
            let l = l.trim();
            l.len() >= n && l.chars().all(|c| c == ch)
        };
        let mut j = i + 1;
        while j < lines.len() && !closes(lines[j]) {
            j += 1;
        }
        let before = lines[..i]
            .iter()
            .rev()
            .map(|l| l.trim())
            .find(|l| !l.is_empty())
            .unwrap_or("");
        out.push(Block {
            line: i + 1,
            lang,
            body: lines[i + 1..j.min(lines.len())]
                .iter()
                .map(|l| l.to_string())
                .collect(),
            runnable: before != NO_RUN,
        });
        i = j + 1;
    }
    out
}

/// The command lines of a shell block: continuations joined, prompts dropped, blanks and
/// comment lines removed, with the line number of their first line.
fn commands(block: &Block) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut start = 0;
    for (k, raw) in block.body.iter().enumerate() {
        let l = raw.trim();
        let l = l.strip_prefix("$ ").unwrap_or(l);
        if cur.is_empty() {
            start = block.line + 1 + k;
        }
        if let Some(head) = l.strip_suffix('\\') {
            cur.push_str(head);
            cur.push(' ');
            continue;
        }
        cur.push_str(l);
        let c = std::mem::take(&mut cur);
        if !c.trim().is_empty() && !c.trim_start().starts_with('#') {
            out.push((start, c.trim().to_string()));
        }
    }
    out
}

/// The command word of a shell line, after `VAR=value` assignments.
fn command_word(line: &str) -> &str {
    line.split_whitespace()
        .find(|w| !w.contains('=') || w.starts_with('-'))
        .unwrap_or("")
}

/// The exit code a line expects: `# exit N` at its end, else 0.
fn expected_exit(line: &str) -> i32 {
    line.rsplit_once("# exit ")
        .and_then(|(_, n)| n.trim().parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_extractor_reads_fences_prompts_and_markers() {
    let doc = "text\n```sh\n$ eaplan sweep \\\n  --speed 50..60   # exit 0\n# a comment\n\nFOO=1 eaplan --help\ncargo run\n```\n\n<!-- no-run -->\n```bash\neaplan x\n```\n````text\n```sh\nnot a block\n```\n````\n";
    let b = blocks(doc);
    assert_eq!(b.len(), 3, "{b:?}");
    assert_eq!(
        (b[0].line, b[0].lang.as_str(), b[0].runnable),
        (2, "sh", true)
    );
    assert_eq!(
        (b[1].line, b[1].lang.as_str(), b[1].runnable),
        (12, "bash", false)
    );
    assert_eq!(b[2].lang, "text");
    let c = commands(&b[0]);
    assert_eq!(
        c,
        [
            (3, "eaplan sweep  --speed 50..60   # exit 0".to_string()),
            (7, "FOO=1 eaplan --help".to_string()),
            (8, "cargo run".to_string()),
        ]
    );
    assert_eq!(command_word(&c[1].1), "eaplan");
    assert_eq!(
        command_word("cargo run --release -p eaplan-cli -- x"),
        "cargo"
    );
    assert_eq!(expected_exit("eaplan sweep --speed 100  # exit 2"), 2);
    assert_eq!(expected_exit("eaplan sweep"), 0);
}

/// A scratch directory with the repository's top-level entries linked in.
#[cfg(unix)]
fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(root()).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        let n = name.to_string_lossy();
        if n == ".git" || n == "target" || n.starts_with(".venv") {
            continue;
        }
        std::os::unix::fs::symlink(e.path(), dir.join(&name)).unwrap();
    }
    dir
}

#[cfg(unix)]
#[test]
fn readme_shell_commands_run() {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_eaplan")).parent().unwrap();
    let path = std::env::join_paths(std::iter::once(bin_dir.to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    let dir = scratch();
    let mut ran = 0;
    let mut failures = Vec::new();
    for readme in ["README.md", "py/README.md"] {
        let Ok(text) = std::fs::read_to_string(root().join(readme)) else {
            continue;
        };
        for block in blocks(&text) {
            if !block.runnable || !SHELLS.contains(&block.lang.as_str()) {
                continue;
            }
            for (line, cmd) in commands(&block) {
                if command_word(&cmd) != "eaplan" {
                    continue;
                }
                ran += 1;
                let mut child = Command::new("sh")
                    .arg("-c")
                    .arg(&cmd)
                    .current_dir(&dir)
                    .env("PATH", &path)
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap();
                let start = Instant::now();
                let status = loop {
                    if let Some(s) = child.try_wait().unwrap() {
                        break Some(s);
                    }
                    if start.elapsed() > TIMEOUT {
                        child.kill().ok();
                        child.wait().ok();
                        break None;
                    }
                    std::thread::sleep(Duration::from_millis(20));
                };
                let out = child.wait_with_output().unwrap();
                let err = String::from_utf8_lossy(&out.stderr);
                let want = expected_exit(&cmd);
                match status.and_then(|s| s.code()) {
                    Some(c) if c == want => {}
                    got => failures.push(format!(
                        "{readme}:{line}: `{cmd}` exited {got:?}, expected {want}: {err}"
                    )),
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        ran > 0,
        "no eaplan command found in the READMEs' shell blocks"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Runs the built `eaplan` in the repository root: its stdout and stderr.
fn run_in_root(args: &[&str]) -> (String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

/// A number as the README writes it: a true minus sign.
fn signed(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}").replace('-', "−")
}

/// The README's quoted outputs of the fits, rebuilt from what the runs print now: a quoted
/// number a run no longer gives fails here (issue 18: the Traub pole and the VAH01 resistance
/// law had drifted). Three fits, well under a second.
#[test]
fn readme_quotes_what_the_fits_print() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut quotes = Vec::new();
    // Traub's fit of the shipped PyBaMM curves: n and the pole that rejects the rational form
    let (cell, err) = run_in_root(&[
        "discharge",
        "fit",
        "--curves",
        "tests/data/pybamm-chen2020/constant_current.csv",
    ]);
    let cell: serde_json::Value = serde_json::from_str(&cell).unwrap();
    quotes.push(format!("n = {:.4}", cell["n"].as_f64().unwrap()));
    let pole = err
        .lines()
        .find(|l| l.contains("rational form rejected"))
        .and_then(|l| l.split("at D = ").nth(1))
        .and_then(|t| t.split(' ').next())
        .unwrap_or_else(|| panic!("no rejected rational form in: {err}"));
    quotes.push(format!("D = {pole} mAh"));
    // The VAH01 capacity and resistance laws (the shared data)
    let dir = root().join("../shared/data/cmu-evtol-vah01");
    if dir.is_dir() {
        let file = |f: &str| dir.join(f).to_str().unwrap().to_string();
        let (out, _) = run_in_root(&[
            "fade",
            "fit",
            "--capacity",
            &file("rpt_capacity_VAH01.csv"),
            "--format",
            "json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let chosen = v["chosen"].as_str().unwrap();
        let law = v["laws"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["law"] == chosen)
            .unwrap();
        let p = &v["prediction"];
        let f = |k: &str| p[k].as_f64().unwrap();
        let weight = p["per_law"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["law"] == chosen)
            .unwrap()["weight"]
            .as_f64()
            .unwrap();
        quotes.push(format!(
            "the {chosen} law wins (z = {:.2}, RMSE {:.1} mAh) and predicts {:.0} flights to SOH 0.8 (P10 {:.0}, P90 {:.0}): its Akaike weight is {weight:.2}",
            law["params"]["z"].as_f64().unwrap_or(f64::NAN),
            law["rmse"].as_f64().unwrap() * 1e3,
            f("flights_p50"),
            f("flights_p10"),
            f("flights_p90")
        ));
        let dcir = file("dcir_VAH01.csv");
        let (out, _) = run_in_root(&["fade", "fit", "--resistance", &dcir, "--format", "json"]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let r = &v["resistance"];
        let laws = r["laws"].as_array().unwrap();
        let by = |name: &str| laws.iter().find(|l| l["law"] == name).unwrap();
        let (chosen, lin) = (by(r["chosen"].as_str().unwrap()), by("linear"));
        let num = |l: &serde_json::Value, k: &str| l[k].as_f64().unwrap();
        let par = |l: &serde_json::Value, k: &str| l["params"][k].as_f64().unwrap();
        quotes.push(format!(
            "the {} law wins (BIC {}, linear {}): R0 = {:.2} mΩ, z = {:.2} (±{:.2}), RMSE {:.2} mΩ",
            r["chosen"].as_str().unwrap(),
            signed(num(chosen, "bic"), 1),
            signed(num(lin, "bic"), 1),
            par(chosen, "r0_ohm") * 1e3,
            par(chosen, "z"),
            chosen["stderr"]["z"].as_f64().unwrap(),
            num(chosen, "rmse") * 1e3
        ));
        quotes.push(format!(
            "would give R0 = {:.1} mΩ, RMSE {:.1} mΩ",
            par(lin, "r0_ohm") * 1e3,
            num(lin, "rmse") * 1e3
        ));
        let (table, _) = run_in_root(&["fade", "fit", "--resistance", &dcir]);
        let factor = table
            .split(" x")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .unwrap();
        quotes.push(format!("×{factor} after 800 flights"));
    } else {
        eprintln!("skipped the VAH01 quotes: {} is absent", dir.display());
    }
    // line breaks and indentation are the README's layout, not its words
    let words = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let readme = words(&readme);
    let missing: Vec<&String> = quotes
        .iter()
        .filter(|q| !readme.contains(&words(q)))
        .collect();
    assert!(
        missing.is_empty(),
        "README.md no longer quotes what the runs print; update it to: {missing:#?}"
    );
}
