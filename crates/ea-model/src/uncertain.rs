//! Uncertain scenario parameters (issue 12): which parameter of a scenario varies, how, and one
//! draw of the whole scenario.
//!
//! # In a scenario file
//!
//! `[aircraft]`, `[battery]`, `[pack]` and every `[[fade]]` may carry an `uncertainty` table whose keys are
//! the names of that table's numeric parameters and whose values are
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
//! A fitted `[[fade]]` block (`eaplan fade fit --format toml`) carries instead the covariance of
//! its law's parameters, `covariance = [[…]]`, over `alpha` (linear, sqrt) or
//! `alpha, alpha_exp, beta` (sqrt-exp) in that order; the parameters are then drawn jointly
//! normal, `x = x₀ + L z` with `L Lᵀ = Σ` (Cholesky; a covariance that is not symmetric positive
//! semi-definite is refused). A parameter in the covariance may not carry its own distribution.
//!
//! Parameters that may vary: `aircraft.{mass_kg, wing_area_m2, air_density_kg_m3, efficiency,
//! cd0, k}`, `battery.{capacity_ah, voltage_v, eol_soh, one_c_current_a}` (the last only when
//! set), `pack.{cell_resistance_ohm, cutoff_voltage_v}` (each only when the pack gives it: the
//! resistance in `[pack]` or in its cell) and
//! `fade.{alpha, alpha_exp, beta, calendar_per_sqrt_day, resistance_alpha}` (`alpha_exp`,
//! `beta` only for the sqrt-exp law; an absent calendar coefficient has nominal 0;
//! `resistance_alpha` is the `alpha` of the fade's `resistance` law, only when it has one).
//!
//! # One draw
//!
//! Draw `k` under seed `s` takes every number from the one stream
//! [`DrawRng::for_draw`]`(s, k)`, in this fixed order: the aircraft's parameters in the order
//! listed above, then the battery's, then the pack's, then each fade scenario in scenario order (after any
//! selection: selecting fewer scenarios changes the draws of the later ones), its covariance
//! block first, then its own distributions in the order listed. A parameter without a
//! distribution takes no number. Nothing else is random, so a draw depends only on
//! `(spec, seed, k)`: not on threads, chunks or the machine.
//!
//! A drawn value outside a parameter's physical range (a normal can leave it) is refused by the
//! scenario's validation with the draw's number: use a lognormal for positive quantities.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::params::{AircraftSpec, BatterySpec, FadeSpec, LawKind, ScenarioSpec};
use crate::uncertainty::{Distribution, DrawRng};

/// Distributions of a table's parameters, keyed by the parameter's name.
pub type UncertaintyMap = BTreeMap<String, Distribution>;

/// Most parameters in one covariance (the sqrt-exp law has three).
pub const MAX_COVARIANCE_PARAMS: usize = 3;

/// The `uncertainty` table of a `[[fade]]`: per-parameter distributions and, for a fitted
/// block, the covariance of the law's parameters (module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FadeUncertainty {
    /// Distributions by parameter name.
    pub params: UncertaintyMap,
    /// Covariance over the law's parameters (`alpha`; or `alpha, alpha_exp, beta`).
    pub covariance: Option<Vec<Vec<f64>>>,
}

impl Serialize for FadeUncertainty {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        for (k, v) in &self.params {
            m.serialize_entry(k, v)?;
        }
        if let Some(c) = &self.covariance {
            m.serialize_entry("covariance", c)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for FadeUncertainty {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FadeUncertainty;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a table of parameter = distribution, and optionally covariance")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<FadeUncertainty, A::Error> {
                let mut out = FadeUncertainty::default();
                while let Some(k) = a.next_key::<String>()? {
                    if k == "covariance" {
                        out.covariance = Some(a.next_value()?);
                    } else {
                        let d = a.next_value::<Distribution>()?;
                        out.params.insert(k, d);
                    }
                }
                Ok(out)
            }
        }
        d.deserialize_map(V)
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

fn pack_slot(p: &mut crate::pack::PackSpec, i: usize) -> Option<&mut f64> {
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
                crate::resistance::ResistanceSpec::Linear { alpha }
                | crate::resistance::ResistanceSpec::Sqrt { alpha }
                | crate::resistance::ResistanceSpec::Power { alpha, .. },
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
    /// Jointly normal parameters of fade `.0` (slots `.1`), lower Cholesky factor `.2`
    /// (row-major, `n × n`).
    Joint(usize, Vec<usize>, Vec<f64>),
}

/// The draws of a scenario spec: the spec without its uncertainty tables and the steps that
/// perturb it (module docs for the order).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSampler {
    base: ScenarioSpec,
    steps: Vec<Step>,
    names: Vec<String>,
}

fn unknown_key(table: &str, key: &str, allowed: &[Param], extra: &str) -> ModelError {
    let list: Vec<&str> = allowed.iter().map(|p| p.0).collect();
    let message = if NOT_NUMBERS.contains(&key) {
        format!(
            "{key} is not a number and cannot carry a distribution (parameters that can: {})",
            list.join(", ")
        )
    } else {
        format!(
            "no parameter {key} may vary in {table}{extra}: expected one of {}",
            list.join(", ")
        )
    };
    ModelError::Invalid {
        field: format!("{table}.uncertainty.{key}"),
        message,
    }
}

/// Steps for the single distributions of one table, in `params` order.
fn singles(
    table: &str,
    map: &UncertaintyMap,
    params: &[Param],
    available: impl Fn(usize) -> Result<(), String>,
    target: impl Fn(usize) -> Target,
    steps: &mut Vec<Step>,
    names: &mut Vec<String>,
) -> Result<(), ModelError> {
    if let Some(k) = map
        .keys()
        .find(|k| !params.iter().any(|p| p.0 == k.as_str()))
    {
        return Err(unknown_key(table, k, params, ""));
    }
    for (i, &(name, unit)) in params.iter().enumerate() {
        let Some(d) = map.get(name) else { continue };
        let field = format!("{table}.uncertainty.{name}");
        available(i).map_err(|message| ModelError::Invalid {
            field: field.clone(),
            message,
        })?;
        steps.push(Step::One(target(i), d.validate(&field, unit)?));
        names.push(format!("{table}.{name}"));
    }
    Ok(())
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

fn law_params(law: LawKind) -> &'static [usize] {
    match law {
        LawKind::SqrtExp => &[0, 1, 2],
        _ => &[0],
    }
}

impl ScenarioSampler {
    /// Checks every uncertainty table of `spec` and prepares its draws.
    ///
    /// # Errors
    /// One line naming the field: an unknown key, a key that is not a number, a parameter that
    /// is absent (`alpha_exp` of a sqrt law, an unset `one_c_current_a`), a bad distribution
    /// (negative sigma or sd, `lo > hi`, not finite), a covariance of the wrong size, not
    /// symmetric or not positive semi-definite, or a parameter both in the covariance and
    /// with its own distribution.
    pub fn new(spec: &ScenarioSpec) -> Result<Self, ModelError> {
        let mut base = spec.clone();
        let mut steps = Vec::new();
        let mut names = Vec::new();
        if let Some(map) = base.aircraft.uncertainty.take() {
            singles(
                "aircraft",
                &map,
                AIRCRAFT_PARAMS,
                |_| Ok(()),
                Target::Aircraft,
                &mut steps,
                &mut names,
            )?;
        }
        if let Some(map) = base.battery.uncertainty.take() {
            if base.pack.is_some() && map.contains_key("capacity_ah") {
                return Err(ModelError::Invalid {
                    field: "battery.uncertainty.capacity_ah".into(),
                    message: "cannot vary with a [pack]: its capacity is parallel × cell \
                              capacity, not battery.capacity_ah"
                        .into(),
                });
            }
            let has_one_c = base.battery.one_c_current_a.is_some();
            singles(
                "battery",
                &map,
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
                &mut steps,
                &mut names,
            )?;
        }
        if let Some(p) = base.pack.as_mut()
            && let Some(map) = p.uncertainty.take()
        {
            let resistance = p
                .cell_resistance_ohm
                .or(p.cell.as_ref().and_then(|c| c.resistance_ohm))
                .is_some();
            let cutoff = p.cutoff_voltage_v.is_some();
            singles(
                "pack",
                &map,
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
                &mut steps,
                &mut names,
            )?;
        }
        for (fi, f) in base.fade.iter_mut().enumerate() {
            let Some(u) = f.uncertainty.take() else {
                continue;
            };
            let table = format!("fade[{}]", f.name);
            let own = law_params(f.law);
            let law_name = match f.law {
                LawKind::Linear => "linear",
                LawKind::Sqrt => "sqrt",
                LawKind::SqrtExp => "sqrt-exp",
            };
            if let Some(c) = &u.covariance {
                let n = own.len();
                let field = format!("{table}.uncertainty.covariance");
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
                if let Some(k) = over.iter().find(|k| u.params.contains_key(**k)) {
                    return Err(ModelError::Invalid {
                        field: format!("{table}.uncertainty.{k}"),
                        message: "is already drawn from the covariance: give it either a \
                                  distribution or a covariance entry, not both"
                            .into(),
                    });
                }
                for o in &over {
                    names.push(format!("{table}.{o}"));
                }
                steps.push(Step::Joint(fi, own.to_vec(), l));
            }
            singles(
                &table,
                &u.params,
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
                &mut steps,
                &mut names,
            )?;
        }
        Ok(Self { base, steps, names })
    }

    /// Whether no parameter varies (every draw is the nominal scenario).
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The varying parameters, in draw order (`battery.capacity_ah`, `fade[sqrt].alpha`, …).
    pub fn parameters(&self) -> &[String] {
        &self.names
    }

    /// The nominal scenario (every parameter at its nominal value, no uncertainty tables).
    pub fn nominal(&self) -> &ScenarioSpec {
        &self.base
    }

    /// Draw `draw` under `seed`, written into `out` (which is overwritten with the nominal
    /// spec first; reusing it saves the allocations of a fresh clone).
    pub fn draw_into(&self, seed: u64, draw: u64, out: &mut ScenarioSpec) {
        out.clone_from(&self.base);
        self.perturb(seed, draw, out);
    }

    /// Draw `draw` under `seed` (module docs).
    pub fn draw(&self, seed: u64, draw: u64) -> ScenarioSpec {
        let mut out = self.base.clone();
        self.perturb(seed, draw, &mut out);
        out
    }

    /// Perturbs `out`, a copy of the nominal spec, into draw `draw`.
    fn perturb(&self, seed: u64, draw: u64, out: &mut ScenarioSpec) {
        let mut rng = DrawRng::for_draw(seed, draw);
        for step in &self.steps {
            match step {
                Step::One(t, d) => {
                    let slot = match *t {
                        Target::Aircraft(i) => Some(aircraft_slot(&mut out.aircraft, i)),
                        Target::Battery(i) => battery_slot(&mut out.battery, i),
                        Target::Pack(i) => out.pack.as_mut().and_then(|p| pack_slot(p, i)),
                        Target::Fade(f, i) => fade_slot(&mut out.fade[f], i),
                    };
                    if let Some(x) = slot {
                        *x = d.sample(*x, &mut rng);
                    }
                }
                Step::Joint(f, slots, l) => {
                    let n = slots.len();
                    let mut z = [0.0; MAX_COVARIANCE_PARAMS];
                    for zi in z.iter_mut().take(n) {
                        *zi = rng.standard_normal();
                    }
                    let fade = &mut out.fade[*f];
                    for (r, &slot) in slots.iter().enumerate() {
                        let dx: f64 = (0..=r).map(|c| l[r * n + c] * z[c]).sum();
                        if let Some(x) = fade_slot(fade, slot) {
                            *x += dx;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec_with(text: &str) -> Result<ScenarioSpec, String> {
        let s: ScenarioSpec = toml::from_str(text).map_err(|e| e.to_string())?;
        s.validate().map_err(|e| e.to_string())?;
        Ok(s)
    }

    fn base(extra_battery: &str, fade: &str) -> String {
        format!(
            "[aircraft]\nmass_kg = 600.0\nwing_area_m2 = 10.0\nair_density_kg_m3 = 1.1\n\
             efficiency = 0.68\ncd0 = 0.025\nk = 0.039\n\n[battery]\ncapacity_ah = 80.0\n\
             voltage_v = 250.0\neol_soh = 0.8\n{extra_battery}\n{fade}"
        )
    }

    const SQRT: &str = "[[fade]]\nname = \"sqrt\"\nlaw = \"sqrt\"\nalpha = 2.41e-3\n";
    const SQRT_EXP: &str = "[[fade]]\nname = \"se\"\nlaw = \"sqrt-exp\"\nalpha = 2e-3\n\
                            alpha_exp = 3.1e-5\nbeta = 1000.0\n";

    #[test]
    fn the_issue_form_reads_and_draws() {
        let s = spec_with(&base(
            "uncertainty = { capacity_ah = { normal = { sd = 2.0 } } }",
            &format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\n"),
        ))
        .unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &["battery.capacity_ah".to_string(), "fade[sqrt].alpha".into()]
        );
        let a = sm.draw(1, 5);
        assert_eq!(a, sm.draw(1, 5));
        assert_ne!(a, sm.draw(1, 6));
        assert!(a.battery.uncertainty.is_none() && a.fade[0].uncertainty.is_none());
        // By hand: the capacity takes the first normal of the stream, alpha the second.
        let mut r = DrawRng::for_draw(1, 5);
        let cap = 80.0 + 2.0 * r.standard_normal();
        let alpha = 2.41e-3 * (0.1 * r.standard_normal()).exp();
        assert_eq!(a.battery.capacity_ah, cap);
        assert_eq!(a.fade[0].alpha, alpha);
        assert_eq!(a.aircraft, sm.nominal().aircraft);
        // A spec without uncertainty is its own nominal and draws nothing.
        let plain = ScenarioSpec::default();
        let sm = ScenarioSampler::new(&plain).unwrap();
        assert!(sm.is_empty());
        assert_eq!(sm.draw(3, 9), plain);
    }

    #[test]
    fn the_resistance_alpha_draws_after_the_covariance() {
        // A fitted block: the capacity law's covariance first, then the resistance law's alpha.
        let fade = format!(
            "{SQRT}resistance = {{ law = \"linear\", alpha = 1.8e-4 }}\n[fade.uncertainty]\n\
             resistance_alpha = {{ normal = 1e-5 }}\ncovariance = [[4e-10]]\n"
        );
        let s: ScenarioSpec = toml::from_str(&base("", &fade)).unwrap(); // not validated: no pack
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &[
                "fade[sqrt].alpha".to_string(),
                "fade[sqrt].resistance_alpha".into()
            ]
        );
        let a = sm.draw(7, 3);
        let mut r = DrawRng::for_draw(7, 3);
        let alpha = 2.41e-3 + 2e-5 * r.standard_normal();
        let ra = 1.8e-4 + 1e-5 * r.standard_normal();
        assert_eq!(a.fade[0].alpha, alpha);
        assert_eq!(
            a.fade[0].resistance,
            Some(crate::resistance::ResistanceSpec::Linear { alpha: ra })
        );
    }

    #[test]
    fn pack_parameters_draw_after_the_battery_and_before_the_fades() {
        let pack = "[pack]\nseries = 1\nparallel = 1\ncell_preset = \"electrify-1300\"\n\
                    cutoff_voltage_v = 10.0\ncell_resistance_ohm = 0.02\n\
                    uncertainty = { cell_resistance_ohm = { lognormal = 0.2 }, \
                    cutoff_voltage_v = { uniform = [9.8, 10.2] } }\n";
        let text = format!(
            "{}\n{pack}",
            base(
                "uncertainty = { voltage_v = { normal = 1.0 } }",
                &format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\n"),
            )
        );
        let s: ScenarioSpec = toml::from_str(&text).unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &[
                "battery.voltage_v".to_string(),
                "pack.cell_resistance_ohm".into(),
                "pack.cutoff_voltage_v".into(),
                "fade[sqrt].alpha".into()
            ]
        );
        let a = sm.draw(4, 2);
        let mut r = DrawRng::for_draw(4, 2);
        let v = 250.0 + r.standard_normal();
        let res = 0.02 * (0.2 * r.standard_normal()).exp();
        let pack = a.pack.as_ref().unwrap();
        assert_eq!(a.battery.voltage_v, v);
        assert_eq!(pack.cell_resistance_ohm, Some(res));
        let cut = pack.cutoff_voltage_v.unwrap();
        assert!((9.8..=10.2).contains(&cut) && cut != 10.0, "{cut}");
        assert!(pack.uncertainty.is_none());
        assert_ne!(a.fade[0].alpha, 2.41e-3);
    }

    #[test]
    fn pack_parameters_without_a_nominal_value_are_refused() {
        for (key, want) in [
            ("cell_resistance_ohm", "set pack.cell_resistance_ohm"),
            ("cutoff_voltage_v", "set pack.cutoff_voltage_v"),
            ("series", "no parameter series may vary in pack"),
        ] {
            let text = format!(
                "{}\n[pack]\nseries = 1\nparallel = 1\ncell_preset = \"electrify-1300\"\n\
                 uncertainty = {{ {key} = {{ lognormal = 0.2 }} }}\n",
                base("", SQRT)
            );
            let s: ScenarioSpec = toml::from_str(&text).unwrap();
            let e = ScenarioSampler::new(&s).unwrap_err().to_string();
            assert!(e.contains(&format!("pack.uncertainty.{key}")), "{e}");
            assert!(e.contains(want), "{e}");
        }
    }

    #[test]
    fn round_trips_through_toml() {
        let s = spec_with(&base(
            "uncertainty = { voltage_v = { uniform = [240, 260] } }",
            &format!(
                "{SQRT_EXP}[fade.uncertainty]\ncalendar_per_sqrt_day = {{ normal = 1e-4 }}\n\
                 covariance = [[1e-8, 0, 0], [0, 1e-12, 0], [0, 0, 100.0]]\n"
            ),
        ))
        .unwrap();
        let text = toml::to_string(&s).unwrap();
        let back: ScenarioSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn bad_input_names_the_field() {
        for (battery, fade, says) in [
            (
                "uncertainty = { capacity = { normal = 1 } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.capacity: no parameter capacity may vary in battery",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nname = {{ normal = 1 }}\n"),
                "invalid fade[sqrt].uncertainty.name: name is not a number",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = -0.1 }}\n"),
                "invalid fade[sqrt].uncertainty.alpha.sigma = -0.1",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nbeta = {{ lognormal = 0.1 }}\n"),
                "invalid fade[sqrt].uncertainty.beta: the sqrt law has no beta",
            ),
            (
                "uncertainty = { eol_soh = { uniform = [0.85, 0.75] } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.eol_soh.hi = 0.75: expected a finite number >= lo",
            ),
            (
                "uncertainty = { one_c_current_a = { normal = 1 } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.one_c_current_a: has no nominal value",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nresistance_alpha = {{ normal = 1e-5 }}\n"),
                "invalid fade[sqrt].uncertainty.resistance_alpha: has no nominal value",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\ncovariance = [[-1e-8]]\n"),
                "invalid fade[sqrt].uncertainty.covariance: (over alpha) is not positive \
                 semi-definite",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\ncovariance = [[1e-8, 0]]\n"),
                "must be a 1×1 matrix over alpha",
            ),
            (
                "",
                format!(
                    "{SQRT_EXP}[fade.uncertainty]\ncovariance = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n"
                ),
                "is not positive semi-definite",
            ),
            (
                "",
                format!(
                    "{SQRT_EXP}[fade.uncertainty]\ncovariance = [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]\n"
                ),
                "is not symmetric",
            ),
            (
                "",
                format!(
                    "{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\ncovariance = [[1e-8]]\n"
                ),
                "invalid fade[sqrt].uncertainty.alpha: is already drawn from the covariance",
            ),
        ] {
            let e = spec_with(&base(battery, &fade)).unwrap_err();
            assert!(e.contains(says), "expected {says:?} in {e:?}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn capacity_cannot_vary_under_a_pack() {
        let s = ScenarioSpec {
            pack: Some(crate::pack::PackSpec::with_cell(
                2,
                2,
                crate::discharge::presets::cell("electrify-1300").unwrap(),
            )),
            battery: BatterySpec {
                uncertainty: Some(
                    [("capacity_ah".to_string(), Distribution::Normal { sd: 1.0 })].into(),
                ),
                ..ScenarioSpec::default().battery
            },
            ..ScenarioSpec::default()
        };
        let e = ScenarioSampler::new(&s).unwrap_err().to_string();
        assert!(
            e.contains("battery.uncertainty.capacity_ah: cannot vary with a [pack]"),
            "{e}"
        );
    }

    #[test]
    fn cholesky_reproduces_the_covariance_and_accepts_semi_definite() {
        let a = [4.0, 2.0, 0.4, 2.0, 2.0, 0.2, 0.4, 0.2, 0.05];
        let l = cholesky_psd(&a, 3).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l[i * 3 + k] * l[j * 3 + k]).sum();
                assert!((llt - a[i * 3 + j]).abs() < 1e-12, "{i}{j}");
            }
        }
        // Rank one (perfectly correlated) and a zero variance are semi-definite.
        assert!(cholesky_psd(&[1.0, 1.0, 1.0, 1.0], 2).is_ok());
        assert!(cholesky_psd(&[0.0, 0.0, 0.0, 1.0], 2).is_ok());
        assert!(cholesky_psd(&[0.0, 0.5, 0.5, 1.0], 2).is_err());
    }

    #[test]
    fn joint_draws_have_the_covariance() {
        // alpha and alpha_exp correlated at 0.8; the sample covariance within 5 %.
        let (sa, sb, rho) = (1e-4, 2e-6, 0.8);
        let cov = format!(
            "covariance = [[{}, {}, 0.0], [{}, {}, 0.0], [0.0, 0.0, 0.0]]\n",
            sa * sa,
            rho * sa * sb,
            rho * sa * sb,
            sb * sb
        );
        let s = spec_with(&base("", &format!("{SQRT_EXP}[fade.uncertainty]\n{cov}"))).unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        let n = 40_000;
        let (mut ma, mut mb, mut caa, mut cbb, mut cab) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut out = s.clone();
        for k in 0..n {
            sm.draw_into(11, k, &mut out);
            let (a, b) = (
                out.fade[0].alpha - 2e-3,
                out.fade[0].alpha_exp.unwrap() - 3.1e-5,
            );
            assert_eq!(out.fade[0].beta, Some(1000.0));
            ma += a;
            mb += b;
            caa += a * a;
            cbb += b * b;
            cab += a * b;
        }
        let nf = n as f64;
        assert!((ma / nf).abs() < 4.0 * sa / nf.sqrt());
        assert!((mb / nf).abs() < 4.0 * sb / nf.sqrt());
        assert!((caa / nf / (sa * sa) - 1.0).abs() < 0.05);
        assert!((cbb / nf / (sb * sb) - 1.0).abs() < 0.05);
        assert!((cab / nf / (sa * sb) - rho).abs() < 0.02);
    }
}
