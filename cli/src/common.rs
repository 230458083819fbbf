//! Arguments shared by the commands: the scenario (presets or `--config`), its selection, the
//! mission, and the output format. They only convert flags into the library's
//! [`ea_sweep::request::Request`]; resolution and defaults live there.

use std::path::PathBuf;

use ea_model::lifetime::{DEFAULT_MAX_CYCLES, MAX_CYCLES_LIMIT};
use ea_model::mission::{DodRef, FixedLegSpec, MissionSpec};
use ea_sweep::montecarlo::Silent;
use ea_sweep::request::{PackRequest, Request, Resolved, ScenarioSource};
use ea_sweep::study::{Question, Study};

use crate::error::CliError;
use crate::montecarlo::McArgs;
use crate::output::Format;
use crate::units;

/// Which aircraft, battery and fade scenarios to use.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML) replacing the built-in presets; see `eaplan config --default`.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Battery types to fly (the `[[fade]]` names of the scenario), comma-separated, or `all`.
    /// Built-in: linear, sqrt, sqrt-exp. `--battery` is the same flag; `--scenario` is its
    /// older spelling and keeps working.
    #[arg(
        long,
        visible_alias = "battery",
        value_delimiter = ',',
        default_value = "all",
        value_name = "NAME"
    )]
    pub scenario: Vec<String>,
    /// Pack capacity, e.g. `80Ah` or `80000mAh` (the 1C current follows it unless the scenario
    /// file sets `one_c_current_a`).
    #[arg(long, allow_hyphen_values = true, value_parser = units::capacity_ah, value_name = "CAPACITY")]
    pub capacity: Option<f64>,
    /// Stop a lifetime after this many cycles if end of life is not reached (at most 10^8).
    #[arg(long, default_value_t = DEFAULT_MAX_CYCLES, value_parser = clap::value_parser!(u64).range(1..=MAX_CYCLES_LIMIT), value_name = "N")]
    pub max_cycles: u64,
    /// Voltage-aware pack: cells in series and parallel, e.g. `68s16p` (needs `--cell`). Each
    /// flight then draws constant power and its current follows the pack voltage.
    #[arg(long, value_parser = units::pack_layout, value_name = "SsPp", requires = "cell")]
    pub pack: Option<(u32, u32)>,
    /// Cell model of the pack: a cell file from `eaplan discharge fit`, or a built-in cell
    /// (`electrify-1300`).
    #[arg(long, value_name = "CELL.json|PRESET", requires = "pack")]
    pub cell: Option<String>,
    /// Cell cutoff voltage of the pack, e.g. `2.5V`: a flight may not discharge a cell below it.
    #[arg(long, allow_hyphen_values = true, value_parser = units::voltage_v, value_name = "VOLTAGE", requires = "pack")]
    pub cutoff_voltage: Option<f64>,
    /// Fly every segment flight of a voltage-aware pack exactly, by the quadrature of its march
    /// (default: from the mission's table of flights, within 1e-6 relative in charge, stress
    /// and lowest voltage; every flight that may stop is exact either way). Other missions have
    /// no table: every flight is exact already. With `optimize --draws` on a fixed leg, every
    /// draw also flies every speed (default: only the speeds that can be best; the same answer).
    #[arg(long)]
    pub exact: bool,
}

impl ScenarioArgs {
    /// The library request for these arguments and `mission` (all resolution happens there).
    pub fn request(&self, mission: MissionSpec) -> Request {
        Request {
            source: match &self.config {
                Some(p) => ScenarioSource::File(p.clone()),
                None => ScenarioSource::Defaults,
            },
            scenarios: self.scenario.clone(),
            capacity_ah: self.capacity,
            pack: match (self.pack, &self.cell) {
                (Some((series, parallel)), Some(cell)) => Some(PackRequest {
                    series,
                    parallel,
                    cell: cell.clone(),
                    cutoff_voltage_v: self.cutoff_voltage,
                }),
                _ => None,
            },
            max_cycles: self.max_cycles,
            mission,
            mission_from_file: false,
            exact_flights: self.exact,
        }
    }

    /// The resolved request on the mission of `m`; when `--mission` is not given, a `[mission]`
    /// of the scenario file is flown instead of the default full discharge.
    pub fn resolve_mission(&self, m: &MissionArgs) -> Result<Resolved, CliError> {
        let mut req = self.request(m.spec()?);
        req.mission_from_file = m.mission.is_none();
        Ok(req.resolve()?)
    }
}

/// Asks `question` of `req` (with the draws of `mc`) through the library's one `Study`, and
/// renders its answer as `out` asks; `all` shows the detail tables.
///
/// # Errors
/// What the library refuses or fails with, mapped by its kind; an interrupted run (exit 130).
/// What `lifetime`, `sweep` and `optimize` share: the mission, the scenario, the output and
/// the draws.
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    #[command(flatten)]
    pub mission: MissionArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub mc: McArgs,
}

impl StudyArgs {
    /// Resolves the request, asks `question` of it and renders the answer (`all`: every
    /// table, not only the headline's).
    pub fn ask(&self, question: Question, all: bool) -> Result<String, CliError> {
        let req = self.scenario.resolve_mission(&self.mission)?;
        study(req, question, &self.mc, &self.output, all)
    }
}

/// Asks `question` of `req`, with the draws of `mc`, and renders the answer.
pub fn study(
    req: Resolved,
    question: Question,
    mc: &McArgs,
    out: &OutputArgs,
    all: bool,
) -> Result<String, CliError> {
    let draws = mc.draws()?;
    let mut study = Study::new(req, question, draws)?;
    if out.plot.is_some() {
        study = study.with_figure()?;
    }
    let answer = match draws {
        Some(d) => crate::montecarlo::with_progress(&d, |p| study.run(p))?,
        None => study.run(&Silent)?,
    };
    crate::render::answer(&answer, out.format, all, out.plot.as_deref())
}

/// The mission flown every cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MissionKindArg {
    /// Fly to full discharge at constant speed (Section 4, Figs. 2–5).
    FullDischarge,
    /// A fixed leg per flight within a DOD limit, the UAM-like mission (Fig. 6); needs --leg.
    #[value(alias = "fixed-leg")]
    Uam,
}

/// Parses `--dod-ref`: `design` or `first-flight`, with a one-line error naming both.
fn dod_ref(s: &str) -> Result<DodRef, String> {
    s.parse::<DodRef>()
        .map_err(|_| "expected design or first-flight".to_string())
}

/// Which mission, and the fixed-leg parameters of `--mission uam`: the same flags on every
/// study command.
#[derive(clap::Args, Debug, Clone)]
pub struct MissionArgs {
    /// Mission flown every cycle (`uam` is also called `fixed-leg`) [default: the scenario
    /// file's `[mission]`, else full-discharge].
    #[arg(long, value_enum)]
    pub mission: Option<MissionKindArg>,
    /// Length of every flight of --mission uam, e.g. `50km`, `27nmi` or `50000m`.
    #[arg(long, value_parser = units::length_km, allow_hyphen_values = true, value_name = "DISTANCE")]
    pub leg: Option<f64>,
    /// Largest depth of discharge a flight of --mission uam may need, e.g. `50%` or `0.5`
    /// [default: 50%].
    #[arg(long, value_parser = units::fraction, allow_hyphen_values = true, value_name = "DOD")]
    pub dod_max: Option<f64>,
    /// Reading of the paper's undefined DOD_initial in the fade-stress factor DOD_now/DOD_ref of
    /// --mission uam: `design` (DOD_ref = --dod-max; reproduces Fig. 6) or `first-flight`
    /// (DOD_ref = DOD of the pack's first flight) [default: design].
    #[arg(long, value_parser = dod_ref, value_name = "design|first-flight")]
    pub dod_ref: Option<DodRef>,
}

impl MissionArgs {
    /// The mission value. Fixed-leg options given with another mission, or a missing `--leg`,
    /// are usage errors; the values are validated before any work.
    pub fn spec(&self) -> Result<MissionSpec, CliError> {
        match self.mission.unwrap_or(MissionKindArg::FullDischarge) {
            MissionKindArg::FullDischarge => {
                for (flag, given) in [
                    ("--leg", self.leg.is_some()),
                    ("--dod-max", self.dod_max.is_some()),
                    ("--dod-ref", self.dod_ref.is_some()),
                ] {
                    if given {
                        return Err(CliError::usage(format!(
                            "{flag} applies only to --mission uam (the full-discharge mission \
                             flies every cycle to an empty pack)"
                        )));
                    }
                }
                Ok(MissionSpec::full_discharge())
            }
            MissionKindArg::Uam => {
                let Some(leg_km) = self.leg else {
                    return Err(CliError::usage(
                        "--mission uam needs the leg length, e.g. --leg 50km",
                    ));
                };
                let d = FixedLegSpec::default();
                // Validated once, with the whole request (`Request::resolve`).
                Ok(MissionSpec::FixedLeg(FixedLegSpec {
                    leg_km,
                    dod_max: self.dod_max.unwrap_or(d.dod_max),
                    dod_ref: self.dod_ref.unwrap_or(d.dod_ref),
                    charge: None,
                }))
            }
        }
    }
}

/// Output format selection.
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Output format: a table for people, csv or json for programs.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Also write the paper's figure for this command as an SVG file.
    #[arg(long, value_name = "FILE.svg", value_parser = crate::figures::svg_path)]
    pub plot: Option<PathBuf>,
}

/// Parses a dimensionless range `START..END[:STEP]` (default step 0.1), e.g. `0.8..1.2:0.05`:
/// finite positive numbers, `START <= END`.
pub fn scale_range(s: &str) -> Result<(f64, f64, f64), String> {
    let (range, step) = match s.split_once(':') {
        Some((r, st)) => (
            r,
            st.trim()
                .parse::<f64>()
                .map_err(|_| format!("step {st:?} is not a number"))?,
        ),
        None => (s, 0.1),
    };
    let (a, b) = range
        .split_once("..")
        .ok_or_else(|| "expected START..END[:STEP], e.g. 0.8..1.2:0.05".to_string())?;
    let parse = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("{t:?} is not a number"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    for (name, v) in [("start", a), ("end", b), ("step", step)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v}: expected a finite number > 0"));
        }
    }
    if a > b {
        return Err(format!("start {a} is above end {b}"));
    }
    Ok((a, b, step))
}
