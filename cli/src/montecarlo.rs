//! `--draws N --seed S`: the flags, the progress bar and Ctrl-C of Monte Carlo runs, and the
//! rendering of banded rows (the studies' answers with bands, `crate::render`, and the fleet's),
//! from the scenario file's uncertainty tables (see `ea_model::uncertain`).
//!
//! Every reported number gains P10/P50/P90: in JSON a `bands` object per row
//! (`{"cycles": {"p10": …, "p50": …, "p90": …}, …}`) beside the nominal values, and
//! probabilities as `p_…` fields; in CSV the suffixed columns `cycles_p10`, `cycles_p50`,
//! `cycles_p90`; the table leads with the banded answer in words (a sweep's table, one row per
//! scenario × speed, shows each banded number as `nominal [P10–P90]` in its own column). A progress bar is drawn on
//! stderr when it is a terminal and the run lasts over a second; Ctrl-C stops before the next
//! draw (exit 130, one line, nothing written).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ea_sweep::montecarlo::{Draws, McStats, Progress};
use serde_json::{Map, Value, json};

use crate::error::CliError;
use crate::output::{self, Format};

/// The Monte Carlo flags.
#[derive(clap::Args, Debug, Clone)]
pub struct McArgs {
    /// Monte Carlo draws of the scenario's uncertain parameters (its `uncertainty` tables):
    /// every number gains P10/P50/P90 bands. 1 to 10^7.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = draw_count)]
    pub draws: Option<u64>,
    /// Seed of the draws (the same seed gives the same bands on any machine and thread count).
    #[arg(long, value_name = "S", requires = "draws", allow_hyphen_values = true, value_parser = seed)]
    pub seed: Option<u64>,
}

/// `--draws`: a whole number (its range is checked by [`McArgs::draws`], with the count).
fn draw_count(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| {
        format!(
            "expected a whole number of draws from 1 to {}",
            ea_sweep::montecarlo::MAX_DRAWS
        )
    })
}

/// `--seed`: a whole number from 0 to 2^64 − 1.
fn seed(s: &str) -> Result<u64, String> {
    s.parse()
        .map_err(|_| format!("expected a whole number from 0 to {}", u64::MAX))
}

impl McArgs {
    /// The draws asked for, checked (`None` without `--draws`).
    ///
    /// # Errors
    /// `--draws 0` or above the limit (exit 2).
    pub fn draws(&self) -> Result<Option<Draws>, CliError> {
        let Some(n) = self.draws else { return Ok(None) };
        let d = Draws::new(n, self.seed.unwrap_or(0));
        d.validate()?;
        Ok(Some(d))
    }
}

/// Whether a Monte Carlo run is in progress (Ctrl-C then cancels it instead of exiting).
static RUNNING: AtomicBool = AtomicBool::new(false);
/// Set by Ctrl-C during a run.
static CANCELLED: AtomicBool = AtomicBool::new(false);

fn install_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Outside a run, Ctrl-C exits at once as it would without the handler.
        let _ = ctrlc::set_handler(|| {
            if RUNNING.load(Ordering::SeqCst) {
                CANCELLED.store(true, Ordering::SeqCst);
            } else {
                std::process::exit(crate::error::EXIT_INTERRUPTED);
            }
        });
    });
}

/// A progress bar shown once the run has lasted a second, on a terminal only: the draws of a
/// Monte Carlo run ([`with_progress`], which also stops at Ctrl-C), or the days of a long fleet
/// simulation.
pub struct Bar {
    bar: indicatif::ProgressBar,
    start: Instant,
    shown: AtomicBool,
    terminal: bool,
}

impl Bar {
    /// A hidden bar over `len` units, drawn by `template` once it shows.
    pub fn new(len: u64, template: &str) -> Self {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(len),
            indicatif::ProgressDrawTarget::hidden(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        Self {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
            terminal: std::io::stderr().is_terminal(),
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for Bar {
    fn advance(&self, units: u64) {
        self.bar.inc(units);
        if self.terminal
            && !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() > Duration::from_secs(1)
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }
    fn cancelled(&self) -> bool {
        CANCELLED.load(Ordering::SeqCst)
    }
}

/// Runs `f` with a progress bar over `draws` and Ctrl-C cancellation.
///
/// # Errors
/// What `f` returns; an interrupted run is exit 130.
pub fn with_progress<T>(
    draws: &Draws,
    f: impl FnOnce(&dyn Progress) -> Result<T, ea_sweep::Error>,
) -> Result<T, CliError> {
    install_handler();
    CANCELLED.store(false, Ordering::SeqCst);
    RUNNING.store(true, Ordering::SeqCst);
    let p = Bar::new(
        draws.count,
        "{bar:40} {pos}/{len} draws, {elapsed} elapsed, about {eta} left",
    );
    let r = f(&p);
    RUNNING.store(false, Ordering::SeqCst);
    drop(p);
    Ok(r?)
}

/// A banded answer: nominal rows (and the name of each one's stats row), the
/// statistics, and the lead sentence of the table.
pub struct Banded<'a> {
    /// The command (`lifetime`, `optimize`).
    pub command: &'a str,
    /// The JSON `inputs`.
    pub inputs: Value,
    /// Nominal rows, one per stats row, in order.
    pub rows: Vec<Map<String, Value>>,
    /// The stats row name of each nominal row, in order.
    pub row_names: Vec<String>,
    /// Table output: each banded number in its nominal cell as `nominal [P10–P90]` (one column
    /// per number, for wide tables such as a sweep) instead of `_p10/_p50/_p90` columns.
    pub compact_table: bool,
    /// The statistics.
    pub stats: &'a McStats,
    /// The draws.
    pub draws: Draws,
    /// The answer in words (table output).
    pub answer: String,
}

/// Rows with one header: the union of their columns in first-seen order, empty where a row has
/// none.
fn uniform(rows: Vec<Map<String, Value>>) -> Vec<Map<String, Value>> {
    let mut cols: Vec<String> = Vec::new();
    for r in &rows {
        for k in r.keys() {
            if !cols.contains(k) {
                cols.push(k.clone());
            }
        }
    }
    rows.into_iter()
        .map(|r| {
            cols.iter()
                .map(|c| (c.clone(), r.get(c).cloned().unwrap_or(Value::from(""))))
                .collect()
        })
        .collect()
}

/// `p_best` on row `sqrt` for event `best:sqrt`; `p_infeasible` on the first row for
/// `infeasible`.
fn event_column(name: &str) -> (String, Option<&str>) {
    match name.split_once(':') {
        Some((what, row)) => (format!("p_{what}"), Some(row)),
        None => (format!("p_{name}"), None),
    }
}

fn bands_json(b: Option<ea_model::uncertainty::Bands>) -> Value {
    match b {
        Some(b) => json!({"p10": b.p10, "p50": b.p50, "p90": b.p90}),
        // No finite value on any draw (every draw infeasible): the text says so.
        None => Value::from("no finite value on any draw"),
    }
}

/// The stats row names of nominal rows: the string field `key` of each.
pub fn names_by(rows: &[Map<String, Value>], key: &str) -> Vec<String> {
    rows.iter()
        .map(|r| match r.get(key) {
            Some(Value::String(s)) => s.clone(),
            _ => String::new(),
        })
        .collect()
}

impl Banded<'_> {
    /// Probabilities `p_…` of a row.
    fn probabilities(&self, row_name: &str, first: bool) -> Vec<(String, f64)> {
        // From the counts, not `McStats::report` (which computes every quantile): a sweep has
        // hundreds of rows.
        self.stats
            .layout
            .events
            .iter()
            .filter_map(|name| {
                let (col, on) = event_column(name);
                let here = match on {
                    Some(r) => r == row_name,
                    None => first,
                };
                here.then(|| (col, self.stats.probability(name).unwrap_or(0.0)))
            })
            .collect()
    }

    /// The rows with their bands: `bands` objects (JSON) or suffixed columns (CSV, table).
    fn rows(&self, suffixed: bool) -> Vec<Map<String, Value>> {
        let report = self.stats.report();
        let mut out = Vec::with_capacity(self.rows.len());
        for (i, row) in self.rows.iter().enumerate() {
            let name = self.row_names.get(i).cloned().unwrap_or_default();
            let mut m = row.clone();
            let bands = report.rows.iter().find(|r| r.row == name);
            if suffixed {
                for (metric, b) in bands.map(|r| r.bands.as_slice()).unwrap_or(&[]) {
                    for (q, v) in [
                        ("p10", b.map(|b| b.p10)),
                        ("p50", b.map(|b| b.p50)),
                        ("p90", b.map(|b| b.p90)),
                    ] {
                        m.insert(
                            format!("{metric}_{q}"),
                            v.map_or(Value::from(""), Value::from),
                        );
                    }
                }
            } else {
                let mut o = Map::new();
                for (metric, b) in bands.map(|r| r.bands.as_slice()).unwrap_or(&[]) {
                    o.insert(metric.clone(), bands_json(*b));
                }
                m.insert("bands".into(), Value::Object(o));
            }
            for (col, p) in self.probabilities(&name, i == 0) {
                m.insert(col, Value::from(p));
            }
            out.push(m);
        }
        if suffixed {
            out = uniform(out);
        }
        out
    }

    /// One row per banded number: `row, metric, nominal, p10, p50, p90`.
    fn long_rows(&self) -> Vec<Map<String, Value>> {
        let report = self.stats.report();
        let mut out = Vec::new();
        for (i, row) in self.rows.iter().enumerate() {
            let name = self.row_names.get(i).cloned().unwrap_or_default();
            let Some(r) = report.rows.iter().find(|r| r.row == name) else {
                continue;
            };
            for (metric, b) in &r.bands {
                let nominal = row
                    .get(metric)
                    .and_then(Value::as_f64)
                    .map_or(Value::from(""), |x| Value::from(spoken(x)));
                let q = |f: fn(&ea_model::uncertainty::Bands) -> f64| {
                    b.as_ref()
                        .map_or(Value::from("-"), |b| Value::from(spoken(f(b))))
                };
                out.push(
                    [
                        ("row", Value::from(name.clone())),
                        ("metric", Value::from(metric.clone())),
                        ("nominal", nominal),
                        ("p10", q(|b| b.p10)),
                        ("p50", q(|b| b.p50)),
                        ("p90", q(|b| b.p90)),
                    ]
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect(),
                );
            }
        }
        out
    }

    /// One row per event that happened on some draw: `row, event, probability` (percent).
    fn odds_rows(&self) -> Vec<Map<String, Value>> {
        let mut out = Vec::new();
        for (i, _) in self.rows.iter().enumerate() {
            let name = self.row_names.get(i).cloned().unwrap_or_default();
            for (col, p) in self.probabilities(&name, i == 0) {
                if p > 0.0 {
                    out.push(
                        [
                            ("row", Value::from(name.clone())),
                            (
                                "event",
                                Value::from(col.trim_start_matches("p_").to_string()),
                            ),
                            ("probability", Value::from(pct(Some(p)))),
                        ]
                        .into_iter()
                        .map(|(k, v)| (k.to_string(), v))
                        .collect(),
                    );
                }
            }
        }
        out
    }

    /// The table rows of [`Self::compact_table`]: `nominal [P10–P90]` cells, and the `p_…`
    /// columns that are not zero on every row (as percentages).
    fn compact_rows(&self) -> Vec<Map<String, Value>> {
        let report = self.stats.report();
        let mut out: Vec<Map<String, Value>> = Vec::with_capacity(self.rows.len());
        let mut probabilities: Vec<Vec<(String, f64)>> = Vec::with_capacity(self.rows.len());
        for (i, row) in self.rows.iter().enumerate() {
            let name = self.row_names.get(i).cloned().unwrap_or_default();
            let bands = report
                .rows
                .iter()
                .find(|r| r.row == name)
                .map(|r| r.bands.as_slice())
                .unwrap_or(&[]);
            let mut m = Map::new();
            for (k, v) in row {
                let cell = match bands.iter().find(|(metric, _)| metric == k) {
                    Some((_, b)) => {
                        let nominal = v.as_f64().map_or_else(|| v.to_string(), spoken);
                        Value::from(match b {
                            Some(b) => format!("{nominal} [{}–{}]", spoken(b.p10), spoken(b.p90)),
                            None => format!("{nominal} [no value on any draw]"),
                        })
                    }
                    None => v.clone(),
                };
                m.insert(k.clone(), cell);
            }
            out.push(m);
            probabilities.push(self.probabilities(&name, i == 0));
        }
        let shown: Vec<String> = probabilities
            .iter()
            .flatten()
            .filter(|(_, p)| *p > 0.0)
            .map(|(c, _)| c.clone())
            .fold(Vec::new(), |mut acc, c| {
                if !acc.contains(&c) {
                    acc.push(c);
                }
                acc
            });
        for (m, ps) in out.iter_mut().zip(&probabilities) {
            for c in &shown {
                let p = ps.iter().find(|(k, _)| k == c).map(|(_, p)| *p);
                m.insert(c.clone(), Value::from(pct(p)));
            }
        }
        out
    }

    /// Renders in `format`.
    ///
    /// # Errors
    /// A value that cannot be rendered (a bug).
    pub fn render(&self, format: Format) -> Result<String, CliError> {
        let rows = |s| -> Vec<Value> { self.rows(s).into_iter().map(Value::Object).collect() };
        match format {
            Format::Table => {
                let mut s = self.answer.clone();
                s.push_str(&format!(
                    "\n{} draws (seed {}) of {}; {}.\n\n",
                    self.draws.count,
                    self.draws.seed,
                    self.stats.layout.parameters.join(", "),
                    if self.compact_table {
                        "each banded number is shown as nominal [P10–P90]"
                    } else {
                        "the bands of each number below its row (CSV: _p10/_p50/_p90 columns)"
                    }
                ));
                if self.compact_table {
                    s.push_str(&output::table(&self.compact_rows())?);
                } else {
                    // The nominal rows, then one line per banded number: a table a person can
                    // read (the _p10/_p50/_p90 columns of every number side by side are for CSV).
                    s.push_str(&output::table(&uniform(self.rows.clone()))?);
                    s.push_str("\nBands over the draws (P10, P50, P90 beside the nominal value)\n");
                    s.push_str(&output::table(&self.long_rows())?);
                    let odds = self.odds_rows();
                    if !odds.is_empty() {
                        s.push_str("\nProbabilities over the draws\n");
                        s.push_str(&output::table(&odds)?);
                    }
                }
                Ok(s)
            }
            Format::Csv => output::csv(&rows(true)),
            Format::Json => output::json_document(
                self.command,
                self.inputs.clone(),
                vec![
                    (
                        "montecarlo",
                        json!({
                            "draws": self.draws.count,
                            "seed": self.draws.seed,
                            "parameters": self.stats.layout.parameters,
                            "quantile_rel_error": ea_sweep::montecarlo::REL_ERROR,
                        }),
                    ),
                    ("results", Value::Array(rows(false))),
                ],
            ),
        }
    }
}

fn spoken(x: f64) -> String {
    ea_sweep::words::spoken(x)
}

fn pct(p: Option<f64>) -> String {
    ea_sweep::words::percent(p.unwrap_or(0.0))
}
