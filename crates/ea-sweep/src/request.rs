//! One request: everything a front end (the CLI, the Python binding) hands the library, resolved
//! in one place into a validated scenario, a mission, lifetime options and speeds.
//!
//! The front ends only convert their arguments into a [`Request`] and render the answer; the
//! scenario source (a TOML file, an already-parsed spec, or the built-in defaults), the
//! selection of fade scenarios, the capacity override, the voltage-aware pack and its cell (a
//! cell file or a preset), the mission and the default speed grids are decided here, with one
//! set of error messages. Defaults live in [`defaults`].

use std::path::{Path, PathBuf};

use ea_model::discharge::presets as cell_presets;
use ea_model::lifetime::LifetimeOptions;
use ea_model::mission::{MissionKind, MissionSpec};
use ea_model::pack::PackSpec;
use ea_model::params::{Scenario, ScenarioSpec};

use crate::Error;

/// The built-in defaults of every study, in one place.
pub mod defaults {
    use ea_model::mission::MissionKind;

    /// A speed grid `(start, end, step)`, km/h.
    pub type SpeedGrid = (f64, f64, f64);

    /// Speeds of `eaplan sweep` on the full-discharge mission: the paper's 50–150 km/h.
    pub const SWEEP_FULL_DISCHARGE: SpeedGrid = (50.0, 150.0, 1.0);
    /// Speeds evaluated on the fixed-leg mission (sweep and optimisation): 50–200 km/h.
    pub const FIXED_LEG: SpeedGrid = (50.0, 200.0, 1.0);
    /// Bounds and bracketing step of the full-discharge optimisation: 50–150 km/h.
    pub const OPTIMIZE_FULL_DISCHARGE: SpeedGrid = (50.0, 150.0, 1.0);

    /// Which study a default is for.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Study {
        /// A sweep of lifetimes over speeds.
        Sweep,
        /// An optimisation of the cruise speed.
        Optimize,
    }

    /// The default speed grid of `study` on a mission of `kind`.
    pub fn speeds(study: Study, kind: MissionKind) -> SpeedGrid {
        match (study, kind) {
            (_, MissionKind::FixedLeg | MissionKind::Segments) => FIXED_LEG,
            (Study::Sweep, MissionKind::FullDischarge) => SWEEP_FULL_DISCHARGE,
            (Study::Optimize, MissionKind::FullDischarge) => OPTIMIZE_FULL_DISCHARGE,
        }
    }
}

/// Where the scenario comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ScenarioSource {
    /// The built-in defaults (E-Fan, 80 Ah, the paper's three fade laws).
    #[default]
    Defaults,
    /// A scenario TOML file (a pack's `cell_file` relative to it).
    File(PathBuf),
    /// A spec already parsed; a pack's `cell_file` is relative to the working directory.
    Spec(Box<ScenarioSpec>),
    /// A value with the scenario file's schema (e.g. a Python dict), partial as a file may be
    /// ([`crate::config::from_value`]); a pack's `cell_file` is relative to the working
    /// directory. A TOML value, so that a NaN or an infinity reaches the range checks.
    Value(toml::Value),
}

/// A voltage-aware pack given on the command line: `series`S`parallel`P of `cell`.
#[derive(Debug, Clone, PartialEq)]
pub struct PackRequest {
    /// Cells in series.
    pub series: u32,
    /// Cells in parallel.
    pub parallel: u32,
    /// A cell file from `eaplan discharge fit`, or a built-in cell name.
    pub cell: String,
    /// Cell cutoff voltage, V.
    pub cutoff_voltage_v: Option<f64>,
}

/// The refusal of a cycle cap `v` that no `u64` holds (negative, above 2⁶⁴: a whole number of a
/// front end's own type), in the words of [`LifetimeOptions::with_max_cycles`]'s range.
pub fn bad_max_cycles(v: f64) -> Error {
    use ea_model::error::{Expected, in_range, out_of_range};
    let limit = ea_model::lifetime::MAX_CYCLES_LIMIT as f64;
    let e = if v >= 1.0 {
        in_range("max_cycles", v, "cycles", 1.0, limit).err()
    } else {
        None
    };
    e.unwrap_or_else(|| out_of_range("max_cycles", v, "cycles", Expected::Positive))
        .into()
}

/// What a front end asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The scenario source.
    pub source: ScenarioSource,
    /// Fade scenarios by name, or `all`.
    pub scenarios: Vec<String>,
    /// Pack capacity override, Ah.
    pub capacity_ah: Option<f64>,
    /// A pack replacing the scenario's.
    pub pack: Option<PackRequest>,
    /// Cycle cap of every life.
    pub max_cycles: u64,
    /// The mission flown.
    pub mission: MissionSpec,
    /// When true and the scenario states a `[mission]`, that mission replaces
    /// [`Self::mission`] (a front end sets it false when its user chose a mission).
    pub mission_from_file: bool,
    /// Fly every segment flight of a voltage-aware pack exactly, with no table of flights
    /// ([`ea_model::mission::SegmentsSpec::exact_flights`]; the CLI's `--exact`). Other missions
    /// have no table: every flight is exact already. A grid optimum's draws then also fly every
    /// speed ([`Resolved::exact`]).
    pub exact_flights: bool,
}

impl Default for Request {
    fn default() -> Self {
        Self {
            source: ScenarioSource::Defaults,
            scenarios: vec!["all".into()],
            capacity_ah: None,
            pack: None,
            max_cycles: ea_model::lifetime::DEFAULT_MAX_CYCLES,
            mission: MissionSpec::full_discharge(),
            mission_from_file: true,
            exact_flights: false,
        }
    }
}

/// A resolved request.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The scenario spec as it will be flown (selection, capacity and pack applied): what the
    /// JSON output echoes as its inputs.
    pub spec: ScenarioSpec,
    /// The validated scenario.
    pub scenario: Scenario,
    /// The mission.
    pub mission: MissionSpec,
    /// Lifetime options.
    pub options: LifetimeOptions,
    /// What a partial scenario file left out and the built-in defaults filled in (empty for
    /// the defaults themselves, a complete file or a spec).
    pub defaults_used: Vec<String>,
    /// The reference paths ([`Request::exact_flights`], `--exact`): a segments mission's
    /// flights by the quadrature, and every speed of every draw of a grid optimum flown
    /// ([`crate::grid_draws`]; the default skips speeds that provably cannot be best, with the
    /// same answer).
    pub exact: bool,
}

impl Resolved {
    /// The speeds of `study`: the given grid, or the default one for this mission.
    ///
    /// # Errors
    /// An invalid grid (see [`crate::sweep::speed_grid`]).
    pub fn speeds(
        &self,
        study: defaults::Study,
        grid: Option<defaults::SpeedGrid>,
    ) -> Result<Vec<f64>, Error> {
        let (a, b, c) = grid.unwrap_or_else(|| defaults::speeds(study, self.mission.kind()));
        crate::sweep::speed_grid(a, b, c)
    }

    /// The mission kind.
    pub fn kind(&self) -> MissionKind {
        self.mission.kind()
    }
}

/// Checks that `path` names a regular file ([`ea_io::check_regular_file`]), as the input
/// `what` (`config`, `cell`), with the path shortened in the message.
///
/// # Errors
/// The path is missing, a directory, or not a regular file.
pub fn check_regular_file(what: &str, path: &Path) -> Result<(), Error> {
    ea_io::check_regular_file(path, "file")
        .map(drop)
        .map_err(|e| {
            let shown = shorten(&path.display().to_string());
            let reason = match &e {
                ea_io::Error::Open { message, .. } => message.clone(),
                e => e.to_string(),
            };
            Error::invalid(what, format!("cannot read {shown}: {reason}"))
        })
}

pub use crate::words::{shorten, shorten_message};

impl Request {
    /// Resolves the request: reads the scenario (file, spec or defaults), selects the fade
    /// scenarios, applies the pack (loading its cell file or preset) and the capacity, and
    /// validates everything, including the mission and the cycle cap.
    ///
    /// # Errors
    /// Every problem as bad input ([`crate::ErrorKind::BadInput`]), naming the file, field or
    /// flag.
    pub fn resolve(&self) -> Result<Resolved, Error> {
        let mut defaults_used = Vec::new();
        let mut spec = match &self.source {
            ScenarioSource::Defaults => ScenarioSpec::default(),
            ScenarioSource::File(path) => {
                check_regular_file("config", path)?;
                let (spec, used) = crate::config::load_file_reporting(path)?;
                defaults_used = used;
                spec
            }
            ScenarioSource::Spec(s) => {
                let mut s = (**s).clone();
                crate::config::resolve_cell_file(&mut s, None)?;
                s
            }
            ScenarioSource::Value(v) => {
                let (spec, used) = crate::config::from_value(v.clone(), "config")?;
                defaults_used = used;
                spec
            }
        };
        spec.select_fades(&self.scenarios)?;
        if let Some(p) = &self.pack {
            let cell_path = Path::new(&p.cell);
            let cell = if cell_path.exists() {
                check_regular_file("cell", cell_path)?;
                crate::discharge::load_cell_file(cell_path)?
            } else {
                cell_presets::cell(&p.cell).map_err(|_| {
                    Error::invalid(
                        "cell",
                        format!(
                            "{}: no such cell file, and not a built-in cell (expected a file or \
                             one of {})",
                            shorten(&p.cell),
                            cell_presets::CELLS.join(", ")
                        ),
                    )
                })?
            };
            let mut pack = PackSpec::with_cell(p.series, p.parallel, cell);
            pack.cutoff_voltage_v = p.cutoff_voltage_v;
            spec.pack = Some(pack);
        }
        if let Some(c) = self.capacity_ah {
            spec.set_capacity_ah(c)?;
        }
        let mut mission = match (&spec.mission, self.mission_from_file) {
            (Some(m), true) => m.clone(),
            _ => self.mission.clone(),
        };
        if self.exact_flights
            && let MissionSpec::Segments(s) = &mut mission
        {
            s.exact_flights = true;
        }
        // A fade law's charge term reads the flown mission's charge rate from the spec, as
        // every draw of it does (ea_model::charge, "Charge stress"): the spec carries the
        // mission flown whenever a charge is involved.
        if mission.charge().is_some() || spec.mission.as_ref().is_some_and(|m| m.charge().is_some())
        {
            spec.mission = Some(mission.clone());
        }
        let scenario = spec.validate()?;
        mission.validate()?;
        crate::study::check_resistance(&scenario, &mission)?;
        let options = LifetimeOptions::with_max_cycles(self.max_cycles)?;
        Ok(Resolved {
            spec,
            scenario,
            mission,
            options,
            defaults_used,
            exact: self.exact_flights,
        })
    }
}
