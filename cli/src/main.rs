//! `eaplan` — battery-life planning of electric-aircraft fleets.
//!
//! A thin binary over `ea-model` and `ea-sweep`: it parses arguments (values with units), calls
//! the library, and renders tables, CSV or JSON. See `eaplan --help`.

// Two audited uses of `unsafe`, both at process start-up (see `closed_stdout` and
// `ignore_sigxfsz`): the workspace denies unsafe code everywhere else.
#![allow(unsafe_code)]
// The doc comments of the argument structs are clap's help texts (`MIN..MAX[:STEP]`), not
// rustdoc links.
#![allow(rustdoc::broken_intra_doc_links)]

mod cmd;
mod common;
mod error;
mod figures;
mod montecarlo;
mod output;
mod plot;
mod render;
mod units;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{CliError, EXIT_USAGE};

/// Battery-life planning for electric aircraft: cruise speed, battery choice and lifetime, from
/// the physics of Paek, Kim & Raj (drag polar, Li-ion fade laws) and Traub (constant-power
/// discharge).
#[derive(Parser, Debug)]
#[command(name = "eaplan", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Fly one lifetime at constant speed and print the per-cycle history (Figs. 3 and 5; with
    /// --mission uam the per-flight DOD history of Fig. 6(b)).
    Lifetime(cmd::lifetime::Args),
    /// Total lifetime endurance and range over a speed range (Figs. 2 and 4).
    Sweep(cmd::sweep::Args),
    /// The cruise speed that maximises total lifetime endurance or range; with --mission uam,
    /// which battery gives the most flights of a fixed leg at which speed (Fig. 6(a)).
    Optimize(cmd::optimize::Args),
    /// Print the built-in scenario as a TOML file that `--config` accepts.
    Config(cmd::config::Args),
    /// Constant-power discharge from constant-current curves (Traub): fit a cell, simulate.
    Discharge(cmd::discharge::Args),
    /// Capacity-fade laws fitted to capacity checks: parameters, errors, flights to end of life.
    Fade(cmd::fade::Args),
    /// The charge model from data: the charge resistance from timed charges, the fade's charge
    /// exponent from cells charged at different rates.
    Charge(cmd::charge::Args),
    /// A whole fleet over years: packs bought and when, spares, stock-outs, cost per km; the
    /// speed and battery per route and group that make it lowest.
    Fleet(cmd::fleet::Args),
}

fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Lifetime(a) => cmd::lifetime::run(&a),
        Command::Sweep(a) => cmd::sweep::run(&a),
        Command::Optimize(a) => cmd::optimize::run(&a),
        Command::Config(a) => cmd::config::run(&a),
        Command::Discharge(a) => cmd::discharge::run(&a),
        Command::Fade(a) => cmd::fade::run(&a),
        Command::Fleet(a) => cmd::fleet::run(&a),
        Command::Charge(a) => cmd::charge::run(&a),
    }
}

/// Exit code when stdout cannot be written (full disk, closed descriptor).
const EXIT_OUTPUT: u8 = 1;

/// The most threads `RAYON_NUM_THREADS` may ask for, per available core.
const MAX_THREADS_PER_CORE: usize = 4;

/// F16: an absurd or unparsable `RAYON_NUM_THREADS` would make rayon spawn threads until the
/// system's limits. Builds the global pool here instead, with the available parallelism, and
/// says so on stderr. An unset, empty or `0` value is rayon's default; a sane count is kept.
fn configure_threads() {
    let Ok(raw) = std::env::var("RAYON_NUM_THREADS") else {
        return;
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    let why = match raw.trim().parse::<usize>() {
        Ok(n) if n <= max => return,
        Ok(_) => format!("is more than {MAX_THREADS_PER_CORE} × the {cores} available cores"),
        Err(_) if raw.trim().is_empty() => return,
        Err(_) => "is not a thread count".to_string(),
    };
    eprintln!(
        "warning: RAYON_NUM_THREADS={} {why}; using {cores} threads",
        units::echo(&raw)
    );
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .num_threads(cores)
        .build_global()
    {
        eprintln!("warning: cannot configure the thread pool: {e}");
    }
}

/// F17: whether file descriptor 1 was closed when the process started (`eaplan sweep >&-`).
///
/// Rust's runtime reopens a closed descriptor 1 on `/dev/null` before `main`, so every write
/// would then "succeed" and the output vanish. On Linux the check runs earlier, as an ELF
/// constructor (`.init_array`, run by the loader before the runtime's start-up code), and
/// records the answer. Elsewhere a closed stdout is not detected.
#[cfg(target_os = "linux")]
mod closed_stdout {
    use std::sync::atomic::{AtomicBool, Ordering};

    static CLOSED: AtomicBool = AtomicBool::new(false);

    extern "C" fn check() {
        // SAFETY: descriptor 1 is only borrowed for the duplication, which fails with EBADF
        // when it is closed; the duplicate is closed again when dropped.
        let fd = unsafe { std::os::fd::BorrowedFd::borrow_raw(1) };
        if fd.try_clone_to_owned().is_err() {
            CLOSED.store(true, Ordering::Relaxed);
        }
    }

    #[used]
    #[unsafe(link_section = ".init_array")]
    static CHECK: extern "C" fn() = check;

    pub fn was_closed() -> bool {
        CLOSED.load(Ordering::Relaxed)
    }
}

#[cfg(not(target_os = "linux"))]
mod closed_stdout {
    pub fn was_closed() -> bool {
        false
    }
}

/// F9: with `ulimit -f`, writing past the limit raises SIGXFSZ, which kills the process before
/// it can remove a temporary plot file. Ignored, the write fails with EFBIG instead and the
/// error path cleans up and reports it.
fn ignore_file_size_signal() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN installs no handler code.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// Writes `text` to stdout; a reader that left (`| head`) is not an error, any other failure is
/// one line on stderr and exit 1.
fn print_stdout(text: &[u8], success: ExitCode) -> ExitCode {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text).and_then(|_| stdout.flush()) {
        Ok(()) => success,
        // `eaplan … | head`: the reader left; that is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => success,
        Err(e) => {
            eprintln!("error: writing to stdout: {e}");
            ExitCode::from(EXIT_OUTPUT)
        }
    }
}

/// F18: the one-line error for a missing subcommand, naming the available ones. Follows the
/// command line down the subcommands that it names.
fn missing_subcommand_line() -> String {
    let mut cmd = <Cli as clap::CommandFactory>::command();
    let mut path = vec![cmd.get_name().to_string()];
    for arg in std::env::args_os().skip(1) {
        let Some(arg) = arg.to_str() else { break };
        match cmd.find_subcommand(arg) {
            Some(sub) => {
                path.push(sub.get_name().to_string());
                let sub = sub.clone();
                cmd = sub;
            }
            None if arg.starts_with('-') => continue,
            None => break,
        }
    }
    let names: Vec<&str> = cmd
        .get_subcommands()
        .map(|c| c.get_name())
        .filter(|n| *n != "help")
        .collect();
    let path = path.join(" ");
    format!(
        "error: {path} needs a command, one of: {} (see {path} --help)",
        names.join(", ")
    )
}

/// F22: clap quotes the offending value in single quotes; a value longer than
/// [`units::ECHO_MAX_CHARS`] is cut with `…` so the error stays one short line.
fn shorten_quoted(line: &str) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(open) = rest.find('\'') {
        out.push_str(&rest[..=open]);
        rest = &rest[open + 1..];
        let Some(close) = rest.find('\'') else { break };
        out.push_str(&units::echo(&rest[..close]));
        out.push('\'');
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    out
}

fn main() -> ExitCode {
    if closed_stdout::was_closed() {
        eprintln!("error: stdout is closed: nothing could be written");
        return ExitCode::from(EXIT_OUTPUT);
    }
    ignore_file_size_signal();
    configure_threads();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind::*;
            return match e.kind() {
                DisplayHelp | DisplayVersion => {
                    print_stdout(e.render().to_string().as_bytes(), ExitCode::SUCCESS)
                }
                DisplayHelpOnMissingArgumentOrSubcommand => {
                    eprintln!("{}", missing_subcommand_line());
                    ExitCode::from(EXIT_USAGE as u8)
                }
                _ => {
                    // clap's message is several lines (usage, hint); keep its first paragraph,
                    // which names the argument, the value and what was expected, as one line.
                    let text = e.render().to_string();
                    let head: Vec<&str> = text
                        .lines()
                        .take_while(|l| !l.trim().is_empty())
                        .map(str::trim)
                        .collect();
                    let line = if head.is_empty() {
                        "error: invalid arguments".to_string()
                    } else {
                        shorten_quoted(&head.join(" "))
                    };
                    eprintln!("{line}");
                    ExitCode::from(EXIT_USAGE as u8)
                }
            };
        }
    };
    match run(cli) {
        Ok(out) => {
            // Notes and warnings qualify an answer; a failed command has none to qualify.
            for n in output::notes() {
                eprintln!("note: {n}");
            }
            for w in output::warnings() {
                eprintln!("warning: {w}");
            }
            print_stdout(out.as_bytes(), ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code as u8)
        }
    }
}
