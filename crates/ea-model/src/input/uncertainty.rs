//! The uncertainty of a scenario: one table of distributions keyed by parameter path, and the
//! plan that draws it.
//!
//! # In a scenario file
//!
//! `[aircraft]`, `[battery]`, `[pack]` and every `[[fade]]` may carry an `uncertainty` table
//! whose keys are the names of that table's numeric parameters and whose values are
//! [`Distribution`]s (long form or shorthand):
//!
//! ```toml
//! [battery]
//! capacity_ah = 80.0
//! uncertainty = { capacity_ah = { normal = 2.0 } }      # sd 2 Ah
//!
//! [[fade]]
//! name = "sqrt"
//! law = "sqrt"
//! alpha = 2.41e-3
//! [fade.uncertainty]
//! alpha = { lognormal = 0.1 }                           # = { lognormal = { sigma = 0.1 } }
//! ```
//!
//! Read, they all go into the scenario's one [`Uncertainty`] table, keyed by the parameter's
//! path: `battery.capacity_ah`, `fade[sqrt].alpha`, `pack.cell_resistance_ohm`,
//! `aircraft.mass_kg`; written, each goes back into its table
//! ([`super::ScenarioSpec`]'s serde form).
//!
//! A fitted `[[fade]]` block (`eaplan fade fit --format toml`) carries instead the covariance of
//! its law's parameters, `covariance = [[…]]` (key `fade[NAME].covariance`), over `alpha`
//! (linear, sqrt) or `alpha, alpha_exp, beta` (sqrt-exp) in that order; the parameters are then
//! drawn jointly normal, `x = x₀ + L z` with `L Lᵀ = Σ` (Cholesky; a covariance that is not
//! symmetric positive semi-definite is refused). A parameter in the covariance may not carry its
//! own distribution.
//!
//! `log_covariance = [[…]]` instead (key `fade[NAME].log_covariance`; a table gives one or the
//! other, not both) is the covariance of the logarithms `ln alpha, …`, over the same parameters
//! in the same order. From a fit's covariance `Σ` of the parameters `θ` it is, by the delta
//! method, `Σ_ij / (θ_i θ_j)`. The parameters are then drawn jointly log-normal,
//! `x = x₀ e^{L z}` with `L Lᵀ` that matrix: the median is `x₀` (the fitted value), and a
//! positive parameter stays positive however wide its spread, where a normal draw with a
//! relative standard error of tens of percent would often turn negative. A zero row and column
//! leave that parameter at `x₀`.
//!
//! Parameters that may vary: `aircraft.{mass_kg, wing_area_m2, air_density_kg_m3, efficiency,
//! cd0, k}`, `battery.{capacity_ah, voltage_v, eol_soh, one_c_current_a}` (the last only when
//! set), `pack.{cell_resistance_ohm, cutoff_voltage_v}` (each only when the pack gives it: the
//! resistance in `[pack]` or in its cell) and
//! `fade[NAME].{alpha, alpha_exp, beta, calendar_per_sqrt_day, resistance_alpha}` (`alpha_exp`,
//! `beta` only for the sqrt-exp law; an absent calendar coefficient has nominal 0;
//! `resistance_alpha` is the `alpha` of the fade's `resistance` law, only when it has one).
//! Entries of a table the scenario does not have (a `[[fade]]` removed by a selection, a
//! `[pack]` taken away) are not drawn, as a table inside a removed table would not be.
//!
//! # One draw
//!
//! Draw `k` under seed `s` takes every number from the one stream
//! [`DrawRng::for_draw`]`(s, k)`, in this fixed order: the aircraft's parameters in the order
//! listed above, then the battery's, then the pack's, then each fade scenario in scenario order
//! (after any selection: selecting fewer scenarios changes the draws of the later ones), its
//! covariance block first, then its own distributions in the order listed. A parameter without
//! a distribution takes no number. Nothing else is random, so a draw depends only on
//! `(spec, seed, k)`: not on threads, chunks or the machine.
//!
//! A drawn value outside a parameter's physical range (a normal can leave it) is refused by the
//! scenario's validation with the draw's number: use a lognormal for positive quantities.

use std::collections::BTreeMap;

use crate::error::ModelError;
use crate::resistance::ResistanceSpec;
use crate::uncertainty::{Distribution, DrawRng};

use super::tables::{
    AircraftSpec, BatterySpec, COVARIANCE, Covariance, FadeSpec, FadeUncertainty, LOG_COVARIANCE,
    LawKind, PackSpec, UncertaintyMap,
};

/// Most parameters in one covariance (the sqrt-exp law has three).
pub const MAX_COVARIANCE_PARAMS: usize = 3;

/// One entry of the [`Uncertainty`] table.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// How one parameter varies.
    Distribution(Distribution),
    /// The covariance of a fade law's parameters (key `fade[NAME].covariance`) or of their
    /// logarithms (key `fade[NAME].log_covariance`); the key is [`Covariance::key`].
    Covariance(Covariance),
}

/// Every uncertainty of a scenario in one table, keyed by parameter path (`battery.capacity_ah`,
/// `fade[sqrt].alpha`, `fade[sqrt].covariance`, `fade[sqrt].log_covariance`, …; module docs). A table path is `aircraft`,
/// `battery`, `pack` or `fade[NAME]`; a parameter path is the table path, a dot and the
/// parameter.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Uncertainty {
    entries: BTreeMap<String, Entry>,
}

/// The table path of the `[[fade]]` named `name`: `fade[NAME]`.
pub fn fade_table(name: &str) -> String {
    format!("fade[{name}]")
}

/// `(table, parameter)` of a parameter path: the parameter is what follows the last dot.
fn split(path: &str) -> (&str, &str) {
    path.rsplit_once('.').unwrap_or(("", path))
}

impl Uncertainty {
    /// Whether no parameter varies.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Number of entries (distributions and covariances).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Every entry by path, in path order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Entry)> {
        self.entries.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// The entry at `path` (e.g. `fade[sqrt].alpha`).
    pub fn get(&self, path: &str) -> Option<&Entry> {
        self.entries.get(path)
    }

    /// Lets the parameter at `path` vary by `d` (e.g. `("battery.capacity_ah", normal)`),
    /// returning what was there.
    pub fn insert(&mut self, path: impl Into<String>, d: Distribution) -> Option<Entry> {
        self.entries.insert(path.into(), Entry::Distribution(d))
    }

    /// Draws the law parameters of the `[[fade]]` named `fade` jointly with covariance `c`:
    /// normal for a plain matrix or [`Covariance::Normal`], log-normal for
    /// [`Covariance::Log`] (module docs). Replaces the fade's covariance of either kind,
    /// returning it.
    pub fn set_covariance(&mut self, fade: &str, c: impl Into<Covariance>) -> Option<Entry> {
        let c = c.into();
        let table = fade_table(fade);
        let old = [COVARIANCE, LOG_COVARIANCE]
            .iter()
            .filter_map(|k| self.entries.remove(&format!("{table}.{k}")))
            .next_back();
        self.entries
            .insert(format!("{table}.{}", c.key()), Entry::Covariance(c));
        old
    }

    /// Removes the entry at `path`.
    pub fn remove(&mut self, path: &str) -> Option<Entry> {
        self.entries.remove(path)
    }

    /// The entries of the table `table` (`aircraft`, `battery`, `pack`, `fade[NAME]`), by
    /// parameter name.
    pub fn table<'a>(&'a self, table: &str) -> impl Iterator<Item = (&'a str, &'a Entry)> + 'a {
        let prefix = format!("{table}.");
        let len = prefix.len();
        self.entries
            .range(prefix.clone()..)
            .take_while(move |(k, _)| k.starts_with(prefix.as_str()))
            .filter_map(move |(k, v)| {
                let param = &k[len..];
                (!param.contains('.')).then_some((param, v))
            })
    }

    /// Removes every entry of the table `table`.
    pub fn remove_table(&mut self, table: &str) {
        self.entries.retain(|k, _| split(k).0 != table);
    }

    /// Keeps only the entries whose table path satisfies `keep`.
    pub fn retain_tables(&mut self, mut keep: impl FnMut(&str) -> bool) {
        self.entries.retain(|k, _| keep(split(k).0));
    }

    /// Replaces the entries of the table `table` by `map` (the `uncertainty` table of
    /// `[aircraft]`, `[battery]` or `[pack]` as written; `None`: no entries).
    pub fn set_table(&mut self, table: &str, map: Option<UncertaintyMap>) {
        self.remove_table(table);
        for (k, d) in map.into_iter().flatten() {
            self.insert(format!("{table}.{k}"), d);
        }
    }

    /// Replaces the entries of the `[[fade]]` named `fade` by `u` (its `[fade.uncertainty]`
    /// table as written).
    pub fn set_fade_table(&mut self, fade: &str, u: Option<FadeUncertainty>) {
        let table = fade_table(fade);
        self.remove_table(&table);
        let Some(u) = u else { return };
        if let Some(c) = u.covariance {
            self.set_covariance(fade, c);
        }
        self.set_table_keeping(&table, u.params);
    }

    fn set_table_keeping(&mut self, table: &str, map: UncertaintyMap) {
        for (k, d) in map {
            self.insert(format!("{table}.{k}"), d);
        }
    }

    /// The `uncertainty` table of `[aircraft]`, `[battery]` or `[pack]` as written (`None`
    /// when it has no entry). A covariance has no place there and is left out.
    pub fn map_table(&self, table: &str) -> Option<UncertaintyMap> {
        let map: UncertaintyMap = self
            .table(table)
            .filter_map(|(k, e)| match e {
                Entry::Distribution(d) => Some((k.to_string(), *d)),
                Entry::Covariance(_) => None,
            })
            .collect();
        (!map.is_empty()).then_some(map)
    }

    /// The `[fade.uncertainty]` table of the `[[fade]]` named `fade` as written (`None` when it
    /// has no entry).
    pub fn fade_uncertainty(&self, fade: &str) -> Option<FadeUncertainty> {
        let table = fade_table(fade);
        let mut u = FadeUncertainty::default();
        for (k, e) in self.table(&table) {
            match e {
                Entry::Distribution(d) => {
                    u.params.insert(k.to_string(), *d);
                }
                Entry::Covariance(c) if k == c.key() => u.covariance = Some(c.clone()),
                Entry::Covariance(_) => {}
            }
        }
        (!u.params.is_empty() || u.covariance.is_some()).then_some(u)
    }
}

/// A parameter's name and unit.
type Param = (&'static str, &'static str);

/// The parameters of `[aircraft]` that may vary, in draw order.
pub const AIRCRAFT_PARAMS: &[Param] = &[
    ("mass_kg", "kg"),
    ("wing_area_m2", "m²"),
    ("air_density_kg_m3", "kg/m³"),
    ("efficiency", ""),
    ("cd0", ""),
    ("k", ""),
];
/// The parameters of `[battery]` that may vary, in draw order.
pub const BATTERY_PARAMS: &[Param] = &[
    ("capacity_ah", "Ah"),
    ("voltage_v", "V"),
    ("eol_soh", ""),
    ("one_c_current_a", "A"),
];
/// The parameters of `[pack]` that may vary, in draw order.
pub const PACK_PARAMS: &[Param] = &[("cell_resistance_ohm", "ohm"), ("cutoff_voltage_v", "V")];
/// The parameters of `[[fade]]` that may vary, in draw order.
pub const FADE_PARAMS: &[Param] = &[
    ("alpha", ""),
    ("alpha_exp", ""),
    ("beta", "cycles"),
    ("calendar_per_sqrt_day", "1/√day"),
    ("resistance_alpha", ""),
];
/// Keys of each table that are not numbers (they can never carry a distribution).
const NOT_NUMBERS: &[&str] = &["name", "law", "cell", "cell_file", "uncertainty"];

fn aircraft_slot(a: &mut AircraftSpec, i: usize) -> &mut f64 {
    match i {
        0 => &mut a.mass_kg,
        1 => &mut a.wing_area_m2,
        2 => &mut a.air_density_kg_m3,
        3 => &mut a.efficiency,
        4 => &mut a.cd0,
        _ => &mut a.k,
    }
}

fn battery_slot(b: &mut BatterySpec, i: usize) -> Option<&mut f64> {
    match i {
        0 => Some(&mut b.capacity_ah),
        1 => Some(&mut b.voltage_v),
        2 => Some(&mut b.eol_soh),
        _ => b.one_c_current_a.as_mut(),
    }
}

fn pack_slot(p: &mut PackSpec, i: usize) -> Option<&mut f64> {
    match i {
        0 => {
            // Nominally the cell's own resistance when the pack gives none.
            if p.cell_resistance_ohm.is_none() {
                p.cell_resistance_ohm = p.cell.as_ref().and_then(|c| c.resistance_ohm);
            }
            p.cell_resistance_ohm.as_mut()
        }
        _ => p.cutoff_voltage_v.as_mut(),
    }
}

fn fade_slot(f: &mut FadeSpec, i: usize) -> Option<&mut f64> {
    match i {
        0 => Some(&mut f.alpha),
        1 => f.alpha_exp.as_mut(),
        2 => f.beta.as_mut(),
        3 => Some(f.calendar_per_sqrt_day.get_or_insert(0.0)),
        _ => match f.resistance.as_mut() {
            Some(
                ResistanceSpec::Linear { alpha }
                | ResistanceSpec::Sqrt { alpha }
                | ResistanceSpec::Power { alpha, .. },
            ) => Some(alpha),
            None => None,
        },
    }
}

/// Where a drawn value goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Aircraft(usize),
    Battery(usize),
    Pack(usize),
    Fade(usize, usize),
}

/// One step of a draw.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    One(Target, Distribution),
    /// Jointly normal (or, with `.3`, jointly log-normal) parameters of fade `.0` (slots `.1`),
    /// lower Cholesky factor `.2` (row-major, `n × n`).
    Joint(usize, Vec<usize>, Vec<f64>, bool),
}

/// The tables of a scenario that a draw perturbs.
pub struct Parts<'a> {
    /// `[aircraft]`.
    pub aircraft: &'a mut AircraftSpec,
    /// `[battery]`.
    pub battery: &'a mut BatterySpec,
    /// `[pack]`, if any.
    pub pack: Option<&'a mut PackSpec>,
    /// The `[[fade]]` tables, in scenario order.
    pub fades: &'a mut [FadeSpec],
}

/// The checked steps of a draw (module docs for the order) and the names of the parameters
/// they vary.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    steps: Vec<Step>,
    names: Vec<String>,
}

fn unknown_key(table: &str, key: &str, allowed: &[Param]) -> ModelError {
    let list: Vec<&str> = allowed.iter().map(|p| p.0).collect();
    let message = if NOT_NUMBERS.contains(&key) {
        format!(
            "{key} is not a number and cannot carry a distribution (parameters that can: {})",
            list.join(", ")
        )
    } else {
        format!(
            "no parameter {key} may vary in {table}: expected one of {}",
            list.join(", ")
        )
    };
    ModelError::Invalid {
        field: format!("{table}.uncertainty.{key}"),
        message,
    }
}

fn law_params(law: LawKind) -> &'static [usize] {
    match law {
        LawKind::SqrtExp => &[0, 1, 2],
        _ => &[0],
    }
}

impl Plan {
    /// Checks every entry of `u` against the tables of a scenario (`[battery]`, `[pack]`, the
    /// `[[fade]]`s in order) and orders the draws.
    ///
    /// # Errors
    /// One line naming the field as written (`battery.uncertainty.capacity`): a path that is
    /// not a table of a scenario, an unknown key, a key that is not a number, a parameter that
    /// is absent (`alpha_exp` of a sqrt law, an unset `one_c_current_a`), a bad distribution
    /// (negative sigma or sd, `lo > hi`, not finite), a covariance of the wrong size, not
    /// symmetric or not positive semi-definite, or a parameter both in the covariance and
    /// with its own distribution.
    pub fn new(
        u: &Uncertainty,
        battery: &BatterySpec,
        pack: Option<&PackSpec>,
        fades: &[FadeSpec],
    ) -> Result<Self, ModelError> {
        let mut plan = Plan::default();
        if let Some((path, _)) = u.iter().find(|(k, _)| {
            let t = split(k).0;
            !(["aircraft", "battery", "pack"].contains(&t)
                || (t.starts_with("fade[") && t.ends_with(']')))
        }) {
            return Err(ModelError::Invalid {
                field: path.to_string(),
                message: "is not a parameter of a scenario table: expected aircraft.KEY, \
                          battery.KEY, pack.KEY or fade[NAME].KEY"
                    .into(),
            });
        }
        plan.singles(u, "aircraft", AIRCRAFT_PARAMS, |_| Ok(()), Target::Aircraft)?;
        if pack.is_some() && u.get("battery.capacity_ah").is_some() {
            return Err(ModelError::Invalid {
                field: "battery.uncertainty.capacity_ah".into(),
                message: "cannot vary with a [pack]: its capacity is parallel × cell \
                          capacity, not battery.capacity_ah"
                    .into(),
            });
        }
        let has_one_c = battery.one_c_current_a.is_some();
        plan.singles(
            u,
            "battery",
            BATTERY_PARAMS,
            |i| {
                if i == 3 && !has_one_c {
                    Err(
                        "has no nominal value: set battery.one_c_current_a to let it vary \
                         (by default it follows capacity_ah)"
                            .into(),
                    )
                } else {
                    Ok(())
                }
            },
            Target::Battery,
        )?;
        if let Some(p) = pack {
            let resistance = p
                .cell_resistance_ohm
                .or(p.cell.as_ref().and_then(|c| c.resistance_ohm))
                .is_some();
            let cutoff = p.cutoff_voltage_v.is_some();
            plan.singles(
                u,
                "pack",
                PACK_PARAMS,
                |i| match i {
                    0 if !resistance => Err("has no nominal value: set pack.cell_resistance_ohm \
                                             (or the cell's resistance_ohm) to let it vary"
                        .into()),
                    1 if !cutoff => Err("has no nominal value: set pack.cutoff_voltage_v to let \
                                         it vary"
                        .into()),
                    _ => Ok(()),
                },
                Target::Pack,
            )?;
        }
        for (fi, f) in fades.iter().enumerate() {
            plan.fade(u, fi, f)?;
        }
        Ok(plan)
    }

    /// The steps of the `[[fade]]` number `fi`: its covariance, then its own distributions.
    fn fade(&mut self, u: &Uncertainty, fi: usize, f: &FadeSpec) -> Result<(), ModelError> {
        let table = fade_table(&f.name);
        let own = law_params(f.law);
        let law_name = f.law.as_str();
        let covariance = u.table(&table).find_map(|(k, e)| match e {
            Entry::Covariance(c) if k == c.key() => Some(c),
            _ => None,
        });
        if let Some(cov) = covariance {
            let c = cov.matrix();
            let n = own.len();
            let field = format!("{table}.uncertainty.{}", cov.key());
            let over: Vec<&str> = own.iter().map(|&i| FADE_PARAMS[i].0).collect();
            if c.len() != n || c.iter().any(|r| r.len() != n) {
                return Err(ModelError::Invalid {
                    field,
                    message: format!(
                        "must be a {n}×{n} matrix over {} (the parameters of the {law_name} \
                         law), got {} rows",
                        over.join(", "),
                        c.len()
                    ),
                });
            }
            let flat: Vec<f64> = c.iter().flatten().copied().collect();
            if let Some(bad) = flat.iter().find(|x| !x.is_finite()) {
                return Err(ModelError::Invalid {
                    field,
                    message: format!("has a non-finite entry {bad}"),
                });
            }
            let l = cholesky_psd(&flat, n).map_err(|m| ModelError::Invalid {
                field: field.clone(),
                message: format!("(over {}) {m}", over.join(", ")),
            })?;
            if let Some(k) = over
                .iter()
                .find(|k| matches!(u.get(&format!("{table}.{k}")), Some(Entry::Distribution(_))))
            {
                return Err(ModelError::Invalid {
                    field: format!("{table}.uncertainty.{k}"),
                    message: "is already drawn from the covariance: give it either a \
                              distribution or a covariance entry, not both"
                        .into(),
                });
            }
            for o in &over {
                self.names.push(format!("{table}.{o}"));
            }
            self.steps
                .push(Step::Joint(fi, own.to_vec(), l, cov.is_log()));
        }
        self.singles(
            u,
            &table,
            FADE_PARAMS,
            |i| {
                if (i == 1 || i == 2) && f.law != LawKind::SqrtExp {
                    Err(format!(
                        "the {law_name} law has no {}: only sqrt-exp does",
                        FADE_PARAMS[i].0
                    ))
                } else if i == 4 && f.resistance.is_none() {
                    Err(
                        "has no nominal value: the fade gives no resistance = { law, alpha }"
                            .into(),
                    )
                } else {
                    Ok(())
                }
            },
            |i| Target::Fade(fi, i),
        )
    }

    /// Steps for the single distributions of one table, in `params` order.
    fn singles(
        &mut self,
        u: &Uncertainty,
        table: &str,
        params: &[Param],
        available: impl Fn(usize) -> Result<(), String>,
        target: impl Fn(usize) -> Target,
    ) -> Result<(), ModelError> {
        let covariance = |k: &str, e: &Entry| matches!(e, Entry::Covariance(c) if k == c.key());
        if let Some((k, _)) = u
            .table(table)
            .find(|&(k, e)| !covariance(k, e) && !params.iter().any(|p| p.0 == k))
        {
            return Err(unknown_key(table, k, params));
        }
        for (i, &(name, unit)) in params.iter().enumerate() {
            let Some(Entry::Distribution(d)) = u.get(&format!("{table}.{name}")) else {
                continue;
            };
            let field = format!("{table}.uncertainty.{name}");
            available(i).map_err(|message| ModelError::Invalid {
                field: field.clone(),
                message,
            })?;
            self.steps
                .push(Step::One(target(i), d.validate(&field, unit)?));
            self.names.push(format!("{table}.{name}"));
        }
        Ok(())
    }

    /// Whether no parameter varies.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The varying parameters, in draw order (`battery.capacity_ah`, `fade[sqrt].alpha`, …).
    pub fn parameters(&self) -> &[String] {
        &self.names
    }

    /// Perturbs `parts`, the nominal tables, into draw `draw` under `seed`.
    pub fn perturb(&self, seed: u64, draw: u64, parts: Parts<'_>) {
        let Parts {
            aircraft,
            battery,
            mut pack,
            fades,
        } = parts;
        let mut rng = DrawRng::for_draw(seed, draw);
        for step in &self.steps {
            match step {
                Step::One(t, d) => {
                    let slot = match *t {
                        Target::Aircraft(i) => Some(aircraft_slot(aircraft, i)),
                        Target::Battery(i) => battery_slot(battery, i),
                        Target::Pack(i) => pack.as_deref_mut().and_then(|p| pack_slot(p, i)),
                        Target::Fade(f, i) => fade_slot(&mut fades[f], i),
                    };
                    if let Some(x) = slot {
                        *x = d.sample(*x, &mut rng);
                    }
                }
                Step::Joint(f, slots, l, log) => {
                    let n = slots.len();
                    let mut z = [0.0; MAX_COVARIANCE_PARAMS];
                    for zi in z.iter_mut().take(n) {
                        *zi = rng.standard_normal();
                    }
                    let fade = &mut fades[*f];
                    for (r, &slot) in slots.iter().enumerate() {
                        let dx: f64 = (0..=r).map(|c| l[r * n + c] * z[c]).sum();
                        if let Some(x) = fade_slot(fade, slot) {
                            if *log {
                                *x *= dx.exp();
                            } else {
                                *x += dx;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The lower Cholesky factor of a symmetric positive semi-definite `n × n` matrix (row-major),
/// with zero columns where a variance is zero. Relative tolerance `1e-10` on each pivot.
///
/// # Errors
/// A message when the matrix is not symmetric or not positive semi-definite.
pub fn cholesky_psd(a: &[f64], n: usize) -> Result<Vec<f64>, String> {
    const TOL: f64 = 1e-10;
    for i in 0..n {
        for j in 0..i {
            let (x, y) = (a[i * n + j], a[j * n + i]);
            if (x - y).abs()
                > TOL
                    * (a[i * n + i].abs() * a[j * n + j].abs())
                        .sqrt()
                        .max(x.abs())
            {
                return Err(format!(
                    "is not symmetric: entry [{i}][{j}] = {x:e} but [{j}][{i}] = {y:e}"
                ));
            }
        }
    }
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let d = a[j * n + j] - (0..j).map(|k| l[j * n + k] * l[j * n + k]).sum::<f64>();
        let scale = a[j * n + j].abs();
        if d < -TOL * scale || a[j * n + j] < 0.0 {
            return Err(format!(
                "is not positive semi-definite (pivot {j} is {d:e} < 0): a variance cannot be \
                 negative"
            ));
        }
        if d <= TOL * scale {
            // Zero variance left in this direction: the rest of the column must vanish too.
            for i in j + 1..n {
                let r = a[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
                if r.abs() > TOL.sqrt() * (a[i * n + i].abs() * scale).sqrt().max(f64::MIN_POSITIVE)
                {
                    return Err(format!(
                        "is not positive semi-definite (parameter {j} has no variance left but \
                         covaries with parameter {i})"
                    ));
                }
            }
            continue;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        for i in j + 1..n {
            let r = a[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
            l[i * n + j] = r / ljj;
        }
    }
    Ok(l)
}
