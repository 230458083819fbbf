//! # ea-report — the fleet report: one self-contained HTML file
//!
//! `eaplan fleet report` and Python's `eaplan.fleet_report` both call [`run`] then
//! [`Report::html`], so they write the same bytes. The page has no script, no font, no
//! stylesheet or image from outside: its charts are inline SVG, so it opens from disk in any
//! browser, sends no request, and prints on A4 (`@page` rules; each section avoids a page
//! break inside).
//!
//! Sections, in order: (1) the answer: the headline ([`Report::headline`]), the key numbers
//! with their P10–P90 over the draws when there are draws, and every warning of the run in a
//! box; (2) SOH over time, one chart per group: the median over the group's tails with a pack
//! in service and the band from the lowest to the highest ([`ea_fleet::report::SohSample`]),
//! the retirement SOH ([`ea_fleet::timeline::Timeline::eol_soh`]), a grey span over the blocks
//! in which some tail flew a pack past the last flight of its `[[fade]]` block's data
//! ([`ea_fleet::report::SohSample::packs_beyond_data`]) and, where the run left a validity
//! envelope, the warnings that say so; (3) the purchase calendar: orders, deliveries and
//! retirements per quarter under every policy (as the simulator booked them), spares on the
//! shelf and tails grounded per block ([`ea_fleet::timeline`]), the lead time drawn to scale on the time axis; (4) the cost
//! waterfall per km (per flight for a fleet that flies 0 km) and the groups' and routes'
//! costs; (5) the inputs: every table of the fleet file, its SHA-256 and the eaplan version;
//! (6) with a plan B, the two plans side by side ([`ea_fleet::compare`]).
//!
//! Every number that the JSON of `eaplan fleet simulate` also has is written with a
//! `data-key` (its JSON path) and `data-value` (the number, shortest round-trip form) on its
//! element, so a test reads the page back and compares (cli/tests/fleet_report.rs).
//!
//! Colours: the Okabe–Ito palette (distinguishable with the common colour-vision
//! deficiencies), and every series told apart in greyscale too by lightness, dash pattern or
//! hatching; legends sit outside the plot area; every axis says its unit.
//!
//! Rendering is pure (values in, `String` out); [`FleetFile::read`] is the one function that
//! reads a file.

use std::fmt::Write as _;
use std::path::Path;

use ea_fleet::compare::Comparison;
use ea_fleet::report::FleetReport;
use ea_fleet::timeline::Timeline;
use ea_fleet::{Error, FleetSpec};
use ea_sweep::montecarlo::{Draws, McStats, Progress};
use sha2::{Digest, Sha256};

mod chart;
mod html;

/// The eaplan version written into every report.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A fleet file: its name as given, its text and the validated spec.
#[derive(Debug, Clone)]
pub struct FleetFile {
    /// The name shown in the report (the path as given).
    pub name: String,
    /// The file's text (hashed into the report).
    pub text: String,
    /// The validated fleet.
    pub spec: FleetSpec,
}

impl FleetFile {
    /// Reads and validates the fleet file at `path` ([`FleetSpec::from_file`]).
    ///
    /// # Errors
    /// What [`FleetSpec::from_file`] returns.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let spec = FleetSpec::from_file(path)?;
        let text =
            ea_io::read_regular_to_string(path, "fleet file", ea_fleet::spec::MAX_FLEET_BYTES)
                .map_err(|e| Error::Invalid {
                    field: "fleet".into(),
                    message: e.to_string(),
                })?;
        Ok(Self {
            name: path.display().to_string(),
            text,
            spec,
        })
    }

    /// A fleet given as text (`name` is shown as its name).
    ///
    /// # Errors
    /// What [`FleetSpec::from_toml`] returns.
    pub fn from_text(text: &str, name: &str) -> Result<Self, Error> {
        Ok(Self {
            name: name.to_string(),
            text: text.to_string(),
            spec: FleetSpec::from_toml(text, name)?,
        })
    }

    /// SHA-256 of the file's bytes, lower-case hex.
    pub fn sha256(&self) -> String {
        Sha256::digest(self.text.as_bytes())
            .iter()
            .fold(String::with_capacity(64), |mut s, b| {
                let _ = write!(s, "{b:02x}");
                s
            })
    }
}

/// One plan simulated: its file, report, timeline and (with draws) the bands.
#[derive(Debug, Clone)]
pub struct PlanRun {
    /// The fleet file.
    pub file: FleetFile,
    /// The nominal simulation.
    pub report: FleetReport,
    /// Its time series.
    pub timeline: Timeline,
    /// The Monte Carlo bands ([`ea_fleet::montecarlo::simulate_draws`]) when draws were asked.
    pub bands: Option<McStats>,
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Report {
    /// Plan A (the `--fleet` file).
    pub a: PlanRun,
    /// Plan B (`--compare`), with the comparison of the two.
    pub b: Option<(PlanRun, Comparison)>,
    /// The draws, when asked.
    pub draws: Option<Draws>,
}

fn plan_run(
    file: FleetFile,
    draws: Option<&Draws>,
    progress: &dyn Progress,
) -> Result<PlanRun, Error> {
    let report = ea_fleet::simulate(&file.spec)?;
    let timeline = ea_fleet::timeline::timeline(&file.spec, &report)?;
    let bands = match draws {
        Some(d) => Some(ea_fleet::montecarlo::simulate_draws(
            &file.spec, d, progress,
        )?),
        None => None,
    };
    Ok(PlanRun {
        file,
        report,
        timeline,
        bands,
    })
}

/// Simulates plan `a` (and `b`), with the Monte Carlo `draws` when given (for both plans).
///
/// # Errors
/// What [`ea_fleet::simulate`] and [`ea_fleet::montecarlo::simulate_draws`] return, plan A's
/// first.
pub fn run(
    a: FleetFile,
    b: Option<FleetFile>,
    draws: Option<&Draws>,
    progress: &dyn Progress,
) -> Result<Report, Error> {
    let a = plan_run(a, draws, progress)?;
    let b = match b {
        Some(f) => {
            let b = plan_run(f, draws, progress)?;
            let c = ea_fleet::compare::of_reports(&a.report, &b.report);
            Some((b, c))
        }
        None => None,
    };
    Ok(Report {
        a,
        b,
        draws: draws.cloned(),
    })
}

impl Report {
    /// The answer in one sentence (the page's headline; `eaplan fleet report` prints it).
    pub fn headline(&self) -> String {
        html::headline(&self.a)
    }

    /// Every warning of the run, in order: plan A's, then plan B's, each prefixed `plan A: ` /
    /// `plan B: ` when there is a plan B.
    pub fn warnings(&self) -> Vec<String> {
        match &self.b {
            None => self.a.report.warnings.clone(),
            Some((_, c)) => c.warnings.clone(),
        }
    }

    /// The self-contained HTML page (module docs).
    pub fn html(&self) -> String {
        html::page(self)
    }
}

/// Writes the page `html` to `path` with [`write_atomic`], the error worded for the front
/// ends: `invalid out: PATH: cannot write the report (REASON)`, bad input.
///
/// # Errors
/// As [`write_atomic`].
pub fn write_report(path: &Path, html: &str) -> Result<(), Error> {
    write_atomic(path, html.as_bytes()).map_err(|e| Error::Invalid {
        field: "out".into(),
        message: format!(
            "{}: cannot write the report ({e}); the folder must exist and be writable",
            ea_io::clip(&path.display().to_string())
        ),
    })
}

/// Writes `bytes` to `path` atomically: to a temporary file beside it (`.NAME.PID.N.tmp`),
/// flushed to disk, then renamed over `path`. On any failure the temporary file is removed and
/// `path` is left as it was (a failed run leaves no partial report). A symbolic link at `path`
/// is replaced by the file, not written through. (The one function of this crate that writes.)
///
/// # Errors
/// The I/O error (a missing folder, no permission, a full disk).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);

    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("the path names no file"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".{}.{}.tmp",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .and_then(|()| {
            drop(file);
            std::fs::rename(&tmp, path)
        });
    written.inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
