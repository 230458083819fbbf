//! `eaplan discharge fit | simulate`: Traub's constant-power discharge from constant-current
//! curves.

//!
//! Every error is exit 2 with one line on stderr; fit warnings go to stderr as `warning: …`
//! (in every format), never to stdout.

use std::path::PathBuf;

use ea_model::discharge::{DEFAULT_STEPS_PER_HOUR, MAX_STEPS_PER_HOUR};
use ea_sweep::discharge::{DischargeError, fit_cell, load_cc_curves_file, write_cell_spec};
use ea_sweep::discharge_options::{DischargeFitOptions, DischargeSimulateOptions};
use ea_sweep::fit_options::PathArg;
use ea_sweep::options::{ConfigArg, Number, Text, Whole};
use serde::Serialize;
use serde_json::json;

use crate::error::CliError;
use crate::output::{self, Format};
use crate::units;

/// Arguments of `eaplan discharge`.
pub type Args = super::Group<Command>;

/// The discharge subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Fit a cell (n and F(D) = iⁿV) to constant-current curves; the cell JSON on stdout.
    Fit(FitArgs),
    /// March a constant-power discharge (Traub Eq. 5–7) of a fitted or built-in cell.
    Simulate(SimulateArgs),
}

/// Form of F(D) on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Rational Eq. 4 when sound and good, else monotone.
    Auto,
    /// Traub's rational Eq. 4 (an error when it is not sound on the data).
    Rational,
    /// Monotone interpolant of the collapsed data.
    Monotone,
}

/// Output of `discharge fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FitFormat {
    /// The cell file (JSON) that `simulate --cell` reads.
    Json,
    /// A human summary.
    Table,
}

/// Arguments of `eaplan discharge fit`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("data").required(true).args(["curves", "records"])))]
pub struct FitArgs {
    /// Long-form constant-current data (CSV): current, discharged capacity and voltage columns.
    #[arg(long, value_name = "CURVES.csv")]
    pub curves: Option<PathBuf>,
    /// Any discharge records (CSV): time, current (either sign) and voltage samples, a record
    /// column separating discharges (constant current, constant power, logged missions). Fits
    /// n, a monotone F(D) and the cell's resistance_ohm from current steps.
    #[arg(long, value_name = "RECORDS.csv")]
    pub records: Option<PathBuf>,
    /// Time column of --records, s [default: time_s].
    #[arg(
        long,
        value_name = "NAME",
        default_value = "time_s",
        requires = "records"
    )]
    pub time_col: String,
    /// Current column of --records, A [default: current_a].
    #[arg(
        long,
        value_name = "NAME",
        default_value = "current_a",
        requires = "records"
    )]
    pub current_col: String,
    /// Voltage column of --records, V [default: voltage_v].
    #[arg(
        long,
        value_name = "NAME",
        default_value = "voltage_v",
        requires = "records"
    )]
    pub voltage_col: String,
    /// Record (discharge, mission) id column of --records [default: `record` when the file has
    /// one, else one record]; a column named here must exist.
    #[arg(long, value_name = "NAME", requires = "records")]
    pub record_col: Option<String>,
    /// Capacity of the cell for --records, e.g. `3.09Ah` [default: the deepest discharge].
    #[arg(long, value_parser = units::capacity_ah, value_name = "CAPACITY", requires = "records")]
    pub capacity: Option<f64>,
    /// Fix the collapse exponent n instead of fitting it (needed for a single current).
    #[arg(long, value_name = "VALUE", allow_hyphen_values = true)]
    pub n: Option<f64>,
    /// Form of F(D).
    #[arg(long, value_enum, default_value = "auto")]
    pub model: ModelArg,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    pub format: FitFormat,
}

/// Behaviour of the march on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RateArg {
    /// The per-current curves at the present current, when the cell has them.
    Auto,
    /// Traub's single collapsed curve.
    Plain,
}

/// Arguments of `eaplan discharge simulate`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["cell", "preset"])))]
pub struct SimulateArgs {
    /// A cell file written by `eaplan discharge fit`.
    #[arg(long, value_name = "cell.json")]
    pub cell: Option<PathBuf>,
    /// A built-in cell: electrify-1300 (Traub 2016).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Constant electric power, e.g. `34W` or `1.2kW`.
    #[arg(long, allow_hyphen_values = true, value_parser = units::power_w, value_name = "POWER")]
    pub power: f64,
    /// Time steps per hour N (Δt = 1/N h), 1 to 360000.
    #[arg(long, default_value_t = DEFAULT_STEPS_PER_HOUR, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_STEPS_PER_HOUR)))]
    pub steps_per_hour: u32,
    /// Stop when the voltage falls to this, e.g. `2.5V`.
    #[arg(long, allow_hyphen_values = true, value_parser = units::voltage_v, value_name = "VOLTAGE")]
    pub cutoff_voltage: Option<f64>,
    /// Rate-aware (per-current curves) or Traub's plain collapse.
    #[arg(long, value_enum, default_value = "auto")]
    pub rate: RateArg,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Also write the discharge curve (voltage and current vs discharged capacity) as SVG.
    #[arg(long, value_name = "FILE.svg", value_parser = crate::figures::svg_path)]
    pub plot: Option<PathBuf>,
}

/// Runs `eaplan discharge …`.
pub fn run(a: &Args) -> Result<String, CliError> {
    match &a.command {
        Command::Fit(f) => fit(f),
        Command::Simulate(s) => run_simulate(s),
    }
}

/// The exit code by the library's error class, the message as the library words it.
fn discharge_err(e: DischargeError) -> CliError {
    ea_sweep::Error::from(e).into()
}

/// Records the library's fit warnings, word for word: printed on stderr, one `warning: …` line
/// each, when the command succeeds.
fn warn_all(warnings: &[String]) {
    for w in warnings {
        output::warn(w.clone());
    }
}

#[derive(Serialize)]
struct FitSummaryRow {
    n: f64,
    n_fitted: bool,
    model: &'static str,
    capacity_mah: f64,
    d_from_mah: f64,
    d_to_mah: f64,
    fit_rms: f64,
    rate_curves: usize,
}

#[derive(Serialize)]
struct CurrentRow {
    current_a: f64,
    capacity_mah: f64,
    collapse_rms_mv: f64,
}

fn fit(a: &FitArgs) -> Result<String, CliError> {
    let Some(curves) = &a.curves else {
        return fit_records(a);
    };
    // The library's options, as Python's `discharge_fit` builds them (the flags are checked).
    let call = DischargeFitOptions {
        curves: Some(PathArg(curves.clone())),
        n: a.n.map(Number),
        model: Some(Text(value_name(a.model))),
    }
    .call()?;
    let data = load_cc_curves_file(&call.curves).map_err(discharge_err)?;
    let spec = fit_cell(&data, &call.options).map_err(discharge_err)?;
    let out = match a.format {
        FitFormat::Json => write_cell_spec(&spec).map_err(discharge_err)?,
        FitFormat::Table => {
            let fit = spec.fit.clone();
            let summary = FitSummaryRow {
                n: spec.n,
                n_fitted: fit.as_ref().is_some_and(|f| f.n_fitted),
                model: spec.curve.model_name(),
                capacity_mah: spec.capacity_mah,
                d_from_mah: spec.d_range_mah[0],
                d_to_mah: spec.d_range_mah[1],
                fit_rms: fit.as_ref().map_or(0.0, |f| f.fit_rms),
                rate_curves: spec.rate_curves.len(),
            };
            let rows: Vec<CurrentRow> = data
                .curves
                .iter()
                .map(|c| CurrentRow {
                    current_a: c.current_a,
                    capacity_mah: c.end_mah(),
                    collapse_rms_mv: fit
                        .as_ref()
                        .and_then(|f| f.collapse_rms_v.iter().find(|r| r.current_a == c.current_a))
                        .map_or(0.0, |r| r.rms_v * 1000.0),
                })
                .collect();
            let mut s = output::table(&[summary])?;
            s.push('\n');
            s.push_str(&output::table(&rows)?);
            s
        }
    };
    // only once the output is complete: a failed run prints its error, not half its warnings
    warn_all(&spec.warnings);
    Ok(out)
}

/// A flag's value as clap names it (`auto`, `plain`, …).
fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
}

fn run_simulate(a: &SimulateArgs) -> Result<String, CliError> {
    // The library's options, as Python's `discharge_simulate` builds them (clap has checked
    // the values and that one of --cell and --preset is given).
    let call = DischargeSimulateOptions {
        power_w: Some(Number(a.power)),
        cell: a.cell.clone().map(ConfigArg::File),
        preset: a.preset.clone().map(Text),
        steps_per_hour: Some(Whole::Int(a.steps_per_hour.into())),
        cutoff_voltage_v: a.cutoff_voltage.map(Number),
        rate: Some(Text(value_name(a.rate))),
    }
    .call()?;
    let (spec, source) = call.cell.load()?;
    let cell = spec.validate()?;
    let sim = ea_sweep::discharge::simulate_cell(&cell, call.power_w, &call.march)?;
    for w in &sim.warnings {
        output::warn(w.clone());
    }
    let (summary, rows) = (sim.summary, sim.rows);
    let plot = match &a.plot {
        Some(path) => Some((
            crate::figures::render(&crate::figures::discharge_figure(&rows, a.power))?,
            path.as_path(),
        )),
        None => None,
    };
    let out = match a.format {
        Format::Table => {
            let mut out = output::table(&[summary])?;
            out.push('\n');
            out.push_str(&output::table(&rows)?);
            out
        }
        Format::Csv => output::csv(&rows)?,
        Format::Json => {
            let mut inputs = json!({
                "cell": source,
                "n": spec.n,
                "model": spec.curve.model_name(),
                "power_w": a.power,
                "steps_per_hour": a.steps_per_hour,
                "rate": if a.rate == RateArg::Plain { "plain" } else { "auto" },
            });
            if let Some(v) = a.cutoff_voltage {
                inputs["cutoff_voltage_v"] = json!(v);
            }
            output::json_document(
                "discharge simulate",
                inputs,
                vec![
                    ("summary", output::to_value(&summary, "summary")?),
                    ("results", output::to_value(&rows, "results")?),
                ],
            )?
        }
    };
    crate::figures::finish(Ok(out), plot)
}

/// `discharge fit --records`: see [`ea_sweep::record_fit`].
fn fit_records(a: &FitArgs) -> Result<String, CliError> {
    let Some(path) = &a.records else {
        return Err(CliError::usage("give --curves or --records"));
    };
    if a.model != ModelArg::Auto && a.model != ModelArg::Monotone {
        return Err(CliError::usage(
            "--records fits a monotone F(D): --model rational applies only to --curves",
        ));
    }
    let cols = ea_io::records::RecordColumns {
        time: a.time_col.clone(),
        current: a.current_col.clone(),
        voltage: a.voltage_col.clone(),
        record: a.record_col.clone(),
    };
    let records = ea_io::records::load_records_file(path, &cols).map_err(discharge_err)?;
    let spec = ea_sweep::record_fit::fit_records(
        &records,
        &path.display().to_string(),
        &ea_sweep::record_fit::RecordFitOptions {
            n: a.n,
            capacity_mah: a.capacity.map(|ah| ah * 1000.0),
        },
    )
    .map_err(discharge_err)?;
    let out = match a.format {
        FitFormat::Json => write_cell_spec(&spec).map_err(discharge_err)?,
        FitFormat::Table => format!(
            "records {}: n = {:.4}, capacity {:.1} mAh, resistance {}, {} knots\n",
            records.len(),
            spec.n,
            spec.capacity_mah,
            spec.resistance_ohm
                .map_or("not measured (no current step)".to_string(), |r| format!(
                    "{:.5} ohm",
                    r
                )),
            match &spec.curve {
                ea_model::discharge::CurveSpec::Monotone { d_mah, .. } => d_mah.len(),
                ea_model::discharge::CurveSpec::Rational { .. } => 0,
            }
        ),
    };
    // only once the output is complete, as for --curves
    warn_all(&spec.warnings);
    Ok(out)
}
