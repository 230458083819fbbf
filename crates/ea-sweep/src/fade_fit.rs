//! `eaplan fade fit` as a library: capacity-fade and resistance-growth laws fitted to the
//! checks of a file ([`fit`], on `ea_fit::fade` and `ea_io::capacity`), their JSON sections
//! ([`FadeFits::json_inputs`], [`FadeFits::json_sections`]), and the fitted `[[fade]]` block
//! as the model's own [`FadeTable`] (a [`FadeSpec`] with its `[fade.uncertainty]`,
//! [`FadeFits::block`]), written by `toml::to_string` ([`FadeBlock::to_toml`]) so that every
//! front end prints the same block and `--config` reads it back.
//!
//! ## The block
//!
//! The chosen capacity law when a scenario can hold it (linear, sqrt, sqrt-exp), else the best
//! of those (the power law has no `[[fade]]` form); α (and α₄) at unit stress with
//! [`FadeFitRequest::stress`]; the resistance law of a resistance fit as its `resistance`; the
//! validity envelope (the flights of the data — both fits' common range — and the given C-rate
//! and DOD ranges); and, for `--draws`, `[fade.uncertainty] log_covariance`, the covariance of
//! the logarithms of the law's parameters:
//!
//! ```text
//! Cov(ln θ_i, ln θ_j) ≈ Σ_ij / (θ_i θ_j)        (first-order delta method)
//! ```
//!
//! from the fit's covariance `Σ` (Q0 left out), so a draw `θ = θ̂ e^{L z}` is a multivariate
//! log-normal with median `θ̂` that keeps every parameter positive (a normal draw of the
//! VAH01 fit gave a negative `alpha_exp` on its second draw; issue 18).
//!
//! A parameter the data do not pin — on a bound of the fit, or with a standard error above
//! [`MAX_RELATIVE_SE`] of its value (beyond it the linearisation behind both the covariance and
//! the delta method fails) — is left at its fitted value: its row and column of
//! `log_covariance` are zero, the others are drawn from their covariance *given* it,
//! `Σ_PP − Σ_PF Σ_FF⁻¹ Σ_FP` (the linearised fit with it held fixed), and the block says so in a
//! comment and a warning.
//!
//! ## Python
//!
//! The front ends call [`fit`] with a [`FadeFitRequest`], print [`FadeFits::warnings`] (and,
//! for the block, [`FadeBlock::warnings`]), and render [`FadeFits::json_sections`] or
//! [`FadeBlock::to_toml`]; errors are [`Error`]s (bad input: [`crate::ErrorKind::BadInput`]).

use std::path::PathBuf;

use ea_fit::DMatrix;
use ea_fit::fade::{
    CapacityLaw, FadeFit, FadeFitOptions, LawFit, LawPrediction, MAX_FLIGHTS, ResistanceFit,
    ResistanceGrowth, ResistanceLawFit, fit_capacity, fit_resistance,
};
use ea_fit::pooled::{
    Covariate, FactorBand, FlightsBand, MAX_POOLED_CHECKS, MAX_POOLED_PACKS, PackPosterior,
    PoolPack, PooledFit, PooledOptions, fit_pooled,
};
use ea_io::capacity::{
    DEFAULT_RESISTANCE_Y, DEFAULT_X, DEFAULT_Y, load_capacity_checks_file,
    load_resistance_checks_file, read_capacity_checks,
};
use ea_model::error::number;
use ea_model::input::{AsWritten, FadeTable};
use ea_model::params::{Envelope, FadeSpec, LawKind};
use ea_model::resistance::ResistanceSpec;
use ea_model::uncertain::{Covariance, FadeUncertainty};
use serde_json::{Map, Value, json};

use crate::Error;

/// Largest standard error of a block parameter, as a fraction of its value, that its draws
/// accept; above it (or on a bound of the fit) the parameter is fixed (module docs).
pub const MAX_RELATIVE_SE: f64 = 0.5;

/// What to fit: the files, their columns and the prediction's threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct FadeFitRequest {
    /// Capacity checks (CSV): flights and capacity columns.
    pub capacity: Option<PathBuf>,
    /// Resistance measurements (CSV): flights and resistance (Ω) columns.
    pub resistance: Option<PathBuf>,
    /// Column of the flight (or cycle) count, both files.
    pub x: String,
    /// Column of the capacity, Ah [default `rpt_capacity_ah`]; with `resistance` alone, the
    /// resistance column.
    pub y: Option<String>,
    /// Column of the resistance, Ω [default: `y` when no capacity file is given, else
    /// `dcir_60pct_30s_ohm`].
    pub resistance_y: Option<String>,
    /// End-of-life threshold on SOH, in `(0, 1)`.
    pub eol_soh: f64,
    /// Per-flight stress of the data: α is reported at unit stress too.
    pub stress: Option<f64>,
    /// C-rate range of the data's flights, 1/h, for the block's envelope.
    pub c_rate: Option<[f64; 2]>,
    /// DOD range of the data's flights, fractions, for the block's envelope.
    pub dod: Option<[f64; 2]>,
    /// How errors name the options: the CLI's flags or Python's keywords.
    pub spelling: Spelling,
}

/// How a request's errors name its options: `--eol` on the command line, `eol_soh` in Python.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Spelling {
    /// The CLI's flags (`--eol`, `--c-rate`, `--capacity`).
    #[default]
    Flags,
    /// Python's keywords (`eol_soh`, `c_rate`, `capacity`).
    Keywords,
}

impl Spelling {
    /// The name of option `key` (the field's name) in this spelling.
    fn name(self, key: &str) -> String {
        match (self, key) {
            (Self::Keywords, "covariate") => "covariates".to_string(),
            (Self::Keywords, k) => k.to_string(),
            (Self::Flags, "eol_soh") => "--eol".to_string(),
            (Self::Flags, k) => format!("--{}", k.replace('_', "-")),
        }
    }
}

impl Default for FadeFitRequest {
    fn default() -> Self {
        Self {
            capacity: None,
            resistance: None,
            x: DEFAULT_X.to_string(),
            y: None,
            resistance_y: None,
            eol_soh: 0.8,
            stress: None,
            c_rate: None,
            dod: None,
            spelling: Spelling::Flags,
        }
    }
}

impl FadeFitRequest {
    /// The capacity column.
    pub fn capacity_y(&self) -> String {
        self.y.clone().unwrap_or_else(|| DEFAULT_Y.to_string())
    }

    /// The resistance column.
    pub fn resistance_y(&self) -> String {
        match (&self.resistance_y, &self.capacity, &self.y) {
            (Some(y), _, _) => y.clone(),
            (None, None, Some(y)) => y.clone(),
            _ => DEFAULT_RESISTANCE_Y.to_string(),
        }
    }

    /// Checks the options (not the files), naming each as [`Self::spelling`] spells it.
    ///
    /// # Errors
    /// No file, `eol_soh` outside `(0, 1)`, a stress outside `(0, 1000]`, a C-rate or DOD
    /// range that is not `0 ≤ lo ≤ hi` (a DOD at most 1).
    pub fn validate(&self) -> Result<(), Error> {
        let name = |key| self.spelling.name(key);
        if self.capacity.is_none() && self.resistance.is_none() {
            return Err(Error::invalid(
                "request",
                format!(
                    "give a capacity-check file ({}) or a resistance file ({})",
                    name("capacity"),
                    name("resistance")
                ),
            ));
        }
        let eol = self.eol_soh;
        if !(eol.is_finite() && eol > 0.0 && eol < 1.0) {
            return Err(Error::invalid(
                format!("{} {}", name("eol_soh"), number(eol)),
                "expected a fraction of the first capacity in (0, 1), e.g. 0.8",
            ));
        }
        if let Some(s) = self.stress
            && !(s.is_finite() && s > 0.0 && s <= 1e3)
        {
            return Err(Error::invalid(
                format!("{} {}", name("stress"), number(s)),
                "expected a number in (0, 1000]",
            ));
        }
        for (key, r, max) in [
            ("c_rate", self.c_rate, f64::INFINITY),
            ("dod", self.dod, 1.0),
        ] {
            if let Some([lo, hi]) = r
                && !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi && hi <= max)
            {
                return Err(Error::invalid(
                    format!("{} {}..{}", name(key), number(lo), number(hi)),
                    if max.is_finite() {
                        "a depth of discharge is a fraction in [0, 1], LO <= HI"
                    } else {
                        "expected finite LO..HI with 0 <= LO <= HI"
                    },
                ));
            }
        }
        Ok(())
    }
}

/// A fit and the file it was fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted<T> {
    /// The file, as given.
    pub path: String,
    /// The value column.
    pub column: String,
    /// The fit.
    pub fit: T,
}

/// The fits of a [`FadeFitRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct FadeFits {
    /// The request.
    pub request: FadeFitRequest,
    /// The capacity-law fit, when a capacity file was given.
    pub capacity: Option<Fitted<FadeFit>>,
    /// The resistance-law fit, when a resistance file was given.
    pub resistance: Option<Fitted<ResistanceFit>>,
}

/// Reads the files of `req` and fits their laws.
///
/// # Errors
/// The request's options ([`FadeFitRequest::validate`]), a file that cannot be read or holds
/// bad checks (naming the file, line and column), or data no law can be fitted to (naming the
/// file).
pub fn fit(req: &FadeFitRequest) -> Result<FadeFits, Error> {
    req.validate()?;
    // The fit of one file: its column, its data, the fit, an error of the fit naming the file.
    fn fitted<D, T>(
        path: &Option<std::path::PathBuf>,
        column: String,
        load: impl FnOnce(&std::path::Path, &str) -> Result<D, Error>,
        fit: impl FnOnce(&D) -> Result<T, ea_fit::FitError>,
    ) -> Result<Option<Fitted<T>>, Error> {
        let Some(path) = path else { return Ok(None) };
        let name = path.display().to_string();
        let fit = fit(&load(path, &column)?)
            .map_err(|e| Error::Discharge(ea_io::input_err(&name, None, None, e.to_string())))?;
        Ok(Some(Fitted {
            path: name,
            column,
            fit,
        }))
    }
    let options = FadeFitOptions {
        eol_soh: req.eol_soh,
        stress: req.stress,
        ..FadeFitOptions::default()
    };
    let capacity = fitted(
        &req.capacity,
        req.capacity_y(),
        |p, c| Ok(load_capacity_checks_file(p, &req.x, c)?),
        |d| fit_capacity(&d.flights, &d.capacity_ah, &options),
    )?;
    let resistance = fitted(
        &req.resistance,
        req.resistance_y(),
        |p, c| Ok(load_resistance_checks_file(p, &req.x, c)?),
        |d| fit_resistance(&d.flights, &d.resistance_ohm, req.stress),
    )?;
    Ok(FadeFits {
        request: req.clone(),
        capacity,
        resistance,
    })
}

impl FadeFits {
    /// The fits' warnings: the capacity fit's, then the resistance fit's.
    pub fn warnings(&self) -> Vec<String> {
        let c = self.capacity.iter().flat_map(|c| &c.fit.warnings);
        let r = self.resistance.iter().flat_map(|r| &r.fit.warnings);
        c.chain(r).cloned().collect()
    }

    /// The validity envelope: the flights both fits saw, the request's C-rate and DOD ranges.
    pub fn envelope(&self) -> Envelope {
        let c = self.capacity.as_ref().map(|c| c.fit.flights_range);
        let r = self.resistance.as_ref().map(|r| r.fit.flights_range);
        let flights = match (c, r) {
            (Some(c), Some(r)) => Some([c[0].max(r[0]), c[1].min(r[1])]),
            (c, r) => c.or(r),
        };
        Envelope {
            flights,
            c_rate: self.request.c_rate,
            dod: self.request.dod,
        }
    }

    /// The JSON `inputs` of `fade fit`: `x`, `eol_soh`, and per file its path and column, and
    /// the stress when given.
    pub fn json_inputs(&self) -> Value {
        let mut inputs = json!({ "x": self.request.x, "eol_soh": self.request.eol_soh });
        if let Some(c) = &self.capacity {
            inputs["capacity"] = json!(c.path);
            inputs["y"] = json!(c.column);
        }
        if let Some(r) = &self.resistance {
            inputs["resistance"] = json!(r.path);
            inputs["resistance_y"] = json!(r.column);
        }
        if let Some(s) = self.request.stress {
            inputs["stress"] = json!(s);
        }
        inputs
    }

    /// The JSON sections of `fade fit`: with a capacity fit `laws`, `chosen`, `prediction`
    /// (every key always present: the mixture's `flights_p10/p50/p90` with `…_is_lower_bound`,
    /// `band`, `horizon_flights`, `evidence` and `per_law`, each law's own) and `envelope`; with a
    /// resistance fit `resistance`.
    pub fn json_sections(&self) -> Vec<(&'static str, Value)> {
        let mut fields = Vec::new();
        if let Some(c) = &self.capacity {
            let f = &c.fit;
            let p = &f.prediction;
            let pred = json!({
                "eol_soh": p.eol_soh,
                "flights_p10": p.flights_p10,
                "flights_p50": p.flights_p50,
                "flights_p90": p.flights_p90,
                "flights_p10_is_lower_bound": p.lower_bound[0],
                "flights_p50_is_lower_bound": p.lower_bound[1],
                "flights_p90_is_lower_bound": p.lower_bound[2],
                "band": p.band,
                "horizon_flights": MAX_FLIGHTS,
                "evidence": p.evidence.name(),
                "per_law": p.per_law.iter().map(law_prediction_json).collect::<Vec<_>>(),
            });
            fields.push(("laws", Value::Array(f.laws.iter().map(law_json).collect())));
            fields.push(("chosen", json!(f.laws[f.chosen].law.name())));
            fields.push(("prediction", pred));
            let e = self.envelope();
            let mut env = json!({
                "flights_from": f.flights_range[0],
                "flights_to": f.flights_range[1],
                "points": f.points,
                "flights": e.flights,
            });
            if let Some(c) = e.c_rate {
                env["c_rate"] = json!(c);
            }
            if let Some(d) = e.dod {
                env["dod"] = json!(d);
            }
            fields.push(("envelope", env));
        }
        if let Some(r) = &self.resistance {
            let f = &r.fit;
            fields.push((
                "resistance",
                json!({
                    "laws": f.laws.iter().map(resistance_law_json).collect::<Vec<_>>(),
                    "chosen": f.laws[f.chosen].law.name(),
                    "envelope": {
                        "flights_from": f.flights_range[0],
                        "flights_to": f.flights_range[1],
                        "points": f.points,
                    },
                }),
            ));
        }
        fields
    }

    /// The fitted `[[fade]]` block (module docs).
    ///
    /// # Errors
    /// No capacity law a scenario can hold could be fitted, or a fitted value is not finite.
    pub fn block(&self) -> Result<FadeBlock, Error> {
        let mut b = FadeBlock::default();
        let stress = self.request.stress;
        if let Some(c) = &self.capacity {
            let f = &c.fit;
            let pick = expressible_pick(f).ok_or_else(|| {
                Error::invalid(
                    "fade fit",
                    "no capacity law a scenario file can hold (linear, sqrt, sqrt-exp) could be fitted",
                )
            })?;
            b.comments.push(format!(
                "eaplan fade fit --capacity {}: {} capacity checks, flights {} to {}",
                c.path, f.points, f.flights_range[0], f.flights_range[1]
            ));
            let chosen = &f.laws[f.chosen];
            if chosen.law == CapacityLaw::Power {
                b.comments.push(
                    "the chosen law (power) has no scenario form yet: the best of linear/sqrt/sqrt-exp follows"
                        .into(),
                );
            }
            b.comments.push(match stress {
                Some(st) => format!("alpha at unit stress (the data's stress {st} divided out)"),
                None => {
                    "alpha at the data's own stress (give --stress to report it at unit stress)"
                        .into()
                }
            });
            b.comments.push(format!(
                "Q0 = {:.6} Ah, RMSE {:.3} mAh; valid for flights {} to {}",
                pick.params[0],
                pick.rmse_ah * 1000.0,
                f.flights_range[0],
                f.flights_range[1]
            ));
            if self.request.c_rate.is_none() || self.request.dod.is_none() {
                b.comments.push(
                    "give --c-rate LO..HI and --dod LO..HI to record the data's C-rate and DOD ranges too"
                        .into(),
                );
            }
            let scale = |i: usize| match (stress, i) {
                (Some(st), 1 | 2) => 1.0 / st,
                _ => 1.0,
            };
            let (law, idx): (LawKind, &[usize]) = match pick.law {
                CapacityLaw::Linear => (LawKind::Linear, &[1]),
                CapacityLaw::Sqrt => (LawKind::Sqrt, &[1]),
                _ => (LawKind::SqrtExp, &[1, 2, 3]),
            };
            let at = |i: usize| pick.params[i] * scale(i);
            let uncertainty = log_covariance(pick, idx, &scale, &mut b);
            let spec = FadeSpec {
                alpha_exp: (law == LawKind::SqrtExp).then(|| at(2)),
                beta: (law == LawKind::SqrtExp).then(|| at(3)),
                envelope: Some(self.envelope()),
                ..FadeSpec::new(format!("fitted-{}", pick.law.name()), law, at(1))
            };
            b.spec = Some(AsWritten { spec, uncertainty });
        }
        if let Some(r) = &self.resistance {
            let f = &r.fit;
            let l = &f.laws[f.chosen];
            b.comments.push(format!(
                "eaplan fade fit --resistance {}: {} measurements, flights {} to {}; law {} (lowest BIC of {})",
                r.path,
                f.points,
                f.flights_range[0],
                f.flights_range[1],
                l.law.name(),
                f.laws.len()
            ));
            b.comments.push(format!(
                "R0 = {:.6e} ohm (the cell's resistance_ohm), RMSE {:.3e} ohm; alpha {}",
                l.params[0],
                l.rmse_ohm,
                match stress {
                    Some(st) => format!("at unit stress (the data's stress {st} divided out)"),
                    None => "at the data's own stress".to_string(),
                }
            ));
            let alpha = stress.map_or(l.params[1], |st| l.params[1] / st);
            // The power law's exponent is not a stress-scaled coefficient: it transfers as is.
            let res = match l.law {
                ResistanceGrowth::Linear => ResistanceSpec::Linear { alpha },
                ResistanceGrowth::Sqrt => ResistanceSpec::Sqrt { alpha },
                ResistanceGrowth::Power => ResistanceSpec::Power {
                    alpha,
                    z: l.params[2],
                },
            };
            match b.spec.as_mut() {
                Some(spec) => spec.resistance = Some(res),
                None => b.resistance = Some(res),
            }
        }
        let finite = |v: f64| v.is_finite();
        let all_finite = b.spec.as_ref().is_none_or(|s| {
            finite(s.alpha)
                && s.alpha_exp.is_none_or(finite)
                && s.beta.is_none_or(finite)
                && s.uncertainty.as_ref().is_none_or(|u| {
                    u.covariance
                        .as_ref()
                        .is_none_or(|c| c.matrix().iter().flatten().all(|v| v.is_finite()))
                })
        });
        let res_finite = b
            .spec
            .as_ref()
            .and_then(|s| s.resistance)
            .or(b.resistance)
            .is_none_or(|r| match r {
                ResistanceSpec::Linear { alpha } | ResistanceSpec::Sqrt { alpha } => finite(alpha),
                ResistanceSpec::Power { alpha, z } => finite(alpha) && finite(z),
            });
        if !(all_finite && res_finite) {
            return Err(Error::invalid(
                "fade fit",
                "a fitted parameter is not finite: the data cannot support the block",
            ));
        }
        Ok(b)
    }
}

/// The law a scenario file can hold: the chosen one, or the best (determined first, then
/// lowest BIC) other when the chosen law (the power law) has no `[[fade]]` form.
fn expressible_pick(f: &FadeFit) -> Option<&LawFit> {
    let expressible = |l: &LawFit| l.law != CapacityLaw::Power;
    let chosen = &f.laws[f.chosen];
    if expressible(chosen) {
        return Some(chosen);
    }
    f.laws.iter().filter(|l| expressible(l)).min_by(|x, y| {
        (x.std_errors.is_none())
            .cmp(&y.std_errors.is_none())
            .then(x.bic.total_cmp(&y.bic))
    })
}

/// The `[fade.uncertainty]` of the block (module docs): the log-space covariance of the law's
/// parameters `idx` (scaled by `scale`), the unpinned ones fixed; comments and warnings into
/// `b`. `None` without a covariance or with nothing pinned.
fn log_covariance(
    pick: &LawFit,
    idx: &[usize],
    scale: &dyn Fn(usize) -> f64,
    b: &mut FadeBlock,
) -> Option<FadeUncertainty> {
    let names = pick.law.param_names();
    let block = format!("fade[fitted-{}]", pick.law.name());
    let Some(cov) = &pick.covariance else {
        b.comments.push(
            "no [fade.uncertainty]: the fit has no parameter covariance (the data do not determine every parameter)"
                .into(),
        );
        b.warnings.push(format!(
            "{block}: the fit has no parameter covariance, so the block carries no [fade.uncertainty]: --draws cannot vary it"
        ));
        return None;
    };
    let k = idx.len();
    let theta: Vec<f64> = idx.iter().map(|&i| pick.params[i] * scale(i)).collect();
    let sigma = DMatrix::from_fn(k, k, |a, c| {
        cov[(idx[a], idx[c])] * scale(idx[a]) * scale(idx[c])
    });
    // Fixed: the parameters on a bound; then, one at a time, the one whose standard error
    // given the fixed ones is the largest fraction of its value, while above MAX_RELATIVE_SE.
    let mut fixed: Vec<Option<String>> = (0..k)
        .map(|a| {
            if pick.on_bound[idx[a]] {
                Some("sits on a bound of the fit".to_string())
            } else if theta[a] <= 0.0 {
                Some("is 0 (on its bound)".to_string())
            } else {
                None
            }
        })
        .collect();
    let cond = loop {
        let p: Vec<usize> = (0..k).filter(|&a| fixed[a].is_none()).collect();
        let f: Vec<usize> = (0..k).filter(|&a| fixed[a].is_some()).collect();
        let cond = conditional(&sigma, &p, &f);
        let worst = p
            .iter()
            .enumerate()
            .map(|(r, &a)| (a, cond[(r, r)].max(0.0).sqrt() / theta[a]))
            .filter(|&(_, rel)| rel > MAX_RELATIVE_SE)
            .max_by(|x, y| x.1.total_cmp(&y.1));
        match worst {
            Some((a, rel)) => {
                fixed[a] = Some(format!(
                    "has a standard error of {:.0} % of its value{} (above {:.0} %)",
                    100.0 * rel,
                    if f.is_empty() {
                        ""
                    } else {
                        " given the fixed ones"
                    },
                    100.0 * MAX_RELATIVE_SE
                ));
            }
            None => break (p, cond),
        }
    };
    for (a, why) in fixed.iter().enumerate() {
        let Some(why) = why else { continue };
        let name = names[idx[a]];
        let value = number(theta[a]);
        b.comments.push(format!(
            "{name} = {value} is fixed in the draws: it {why}, the data do not pin it; the other parameters are drawn given it"
        ));
        b.warnings.push(format!(
            "{block}: {name} = {value} {why}: the data do not pin it, so the block's draws (--draws) hold it fixed and draw the others given it"
        ));
    }
    let (p, cond) = cond;
    if p.is_empty() {
        b.comments
            .push("no [fade.uncertainty]: the data pin none of the law's parameters".into());
        return None;
    }
    let mut log = vec![vec![0.0; k]; k];
    for (r, &a) in p.iter().enumerate() {
        for (c, &d) in p.iter().enumerate() {
            log[a][d] = cond[(r, c)] / (theta[a] * theta[d]);
        }
        log[a][a] = log[a][a].max(0.0);
    }
    let over: Vec<&str> = idx.iter().map(|&i| names[i]).collect();
    b.comments.push(format!(
        "[fade.uncertainty] log_covariance: the fit's covariance of ln {} (delta method, Cov(ln a, ln b) = Cov(a, b)/(a b)): draws are jointly log-normal, median the fitted values, always positive",
        over.join(", ln ")
    ));
    Some(FadeUncertainty {
        params: Default::default(),
        covariance: Some(Covariance::Log(log)),
    })
}

/// The covariance of the parameters `p` given the parameters `f` held at their values:
/// `Σ_PP − Σ_PF Σ_FF⁺ Σ_FP` (the linearised fit with `f` fixed), symmetric.
fn conditional(sigma: &DMatrix<f64>, p: &[usize], f: &[usize]) -> DMatrix<f64> {
    let sub = |rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |r, c| sigma[(rows[r], cols[c])])
    };
    let mut cond = sub(p, p);
    if !f.is_empty() && !p.is_empty() {
        let spf = sub(p, f);
        let sff = sub(f, f);
        let inv = sff
            .clone()
            .pseudo_inverse(1e-12 * sff.abs().max())
            .unwrap_or_else(|_| DMatrix::zeros(f.len(), f.len()));
        cond -= &spf * inv * spf.transpose();
    }
    (&cond + cond.transpose()) * 0.5
}

/// A fitted `[[fade]]` block: the spec, or (a resistance fit alone) the `resistance` line for a
/// block; the comments written above it; what the user should know about it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FadeBlock {
    /// The block, when a capacity law was fitted: the spec and its `[fade.uncertainty]`.
    pub spec: Option<FadeTable>,
    /// The resistance law when no capacity law was fitted (a line for a block).
    pub resistance: Option<ResistanceSpec>,
    /// Comment lines (without `# `), written above the block.
    pub comments: Vec<String>,
    /// Warnings about the block (parameters held fixed in its draws).
    pub warnings: Vec<String>,
}

/// The document a block is serialised in: `[[fade]]` of one spec.
#[derive(serde::Serialize)]
struct Document<'a> {
    fade: [&'a FadeTable; 1],
}

impl FadeBlock {
    /// The block as TOML for a scenario file: the comments, then the spec written by
    /// `toml::to_string` (or `resistance = { … }`, a line for a block).
    pub fn to_toml(&self) -> String {
        let mut s: String = self
            .comments
            .iter()
            .map(|c| format!("# {}\n", c.replace('\n', " ")))
            .collect();
        if let Some(spec) = &self.spec {
            // Serialising plain structs of numbers and strings cannot fail.
            match toml::to_string(&Document { fade: [spec] }) {
                Ok(t) => s.push_str(&t),
                Err(e) => s.push_str(&format!("# serialisation failed: {e}\n")),
            }
        } else if let Some(r) = &self.resistance {
            s.push_str("# a line of a [[fade]] block:\n");
            let mut v = String::new();
            match serde::Serialize::serialize(r, toml::ser::ValueSerializer::new(&mut v)) {
                Ok(v) => s.push_str(&format!("resistance = {v}\n")),
                Err(e) => s.push_str(&format!("# serialisation failed: {e}\n")),
            }
        }
        s
    }
}

/// A pooled fit across the cells of one file (`eaplan fade fit --pooled --cell-col NAME`,
/// `ea_fit::pooled`): the file, its columns and the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledFits {
    /// The request (its capacity file, columns, threshold and stress).
    pub request: FadeFitRequest,
    /// The cell column.
    pub cell_col: String,
    /// The file, as given.
    pub path: String,
    /// The capacity column.
    pub column: String,
    /// The fit.
    pub fit: PooledFit,
    /// The covariate columns (empty without), as given.
    pub covariates: Vec<CovariateColumn>,
}

/// A per-cell covariate of a pooled fit (`--covariate COLUMN`, `--covariate-at COLUMN=VALUE`):
/// a column of the capacity file, one value for all of a cell's rows.
#[derive(Debug, Clone, PartialEq)]
pub struct CovariateColumn {
    /// The column.
    pub column: String,
    /// The value the population is stated at (`None`: the cells' mean).
    pub reference: Option<f64>,
}

impl CovariateColumn {
    /// The covariate columns `names` (`--covariate`, `covariates=`), each stated at its value in
    /// `at` (`--covariate-at`, `covariate_at=`; names matched without regard to case, the last
    /// one given for a name wins; none: the cells' mean). Both front ends build them here, so
    /// they refuse the same things in the same words.
    ///
    /// # Errors
    /// A name in `at` that is not one of `names`, or a value that is not finite, naming the
    /// option as `spelling` spells it.
    pub fn from_names(
        names: &[String],
        at: &[(String, f64)],
        spelling: Spelling,
    ) -> Result<Vec<Self>, Error> {
        let at_name = spelling.name("covariate_at");
        if let Some((n, _)) = at
            .iter()
            .find(|(n, _)| !names.iter().any(|c| c.eq_ignore_ascii_case(n)))
        {
            return Err(Error::invalid(
                at_name,
                format!(
                    "{n} is not one of {} ({})",
                    spelling.name("covariate"),
                    if names.is_empty() {
                        "none given".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
            ));
        }
        if let Some((n, v)) = at.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(
                at_name,
                format!("{n} = {v}: expected a finite number"),
            ));
        }
        Ok(names
            .iter()
            .map(|c| Self {
                column: c.clone(),
                reference: at
                    .iter()
                    .rev()
                    .find(|(n, _)| n.eq_ignore_ascii_case(c))
                    .map(|p| p.1),
            })
            .collect())
    }
}

/// Reads the capacity checks of several cells from `req.capacity` (a cell column `cell_col`,
/// each cell's checks read and checked as a one-cell file is, its lines numbered as in the
/// file) and fits the pooled model of `ea_fit::pooled`.
///
/// # Errors
/// The request's options; no capacity file, or a resistance file (not pooled); a file that
/// cannot be read, a missing column, bad checks (naming the file, line and column); fewer than
/// 2 cells, a cell with fewer than 3 checks, more than [`MAX_POOLED_PACKS`] cells or
/// [`MAX_POOLED_CHECKS`] checks (naming the file).
pub fn fit_pooled_file(req: &FadeFitRequest, cell_col: &str) -> Result<PooledFits, Error> {
    fit_pooled_file_with(req, cell_col, &[])
}

/// [`fit_pooled_file`] with per-cell covariates (`ea_fit::pooled`, "Covariates"): each column's
/// value must be the same on every row of a cell, a finite number, and not the same for every
/// cell.
///
/// # Errors
/// Those of [`fit_pooled_file`]; a covariate column missing, a cell's value empty, not a
/// number, not finite or varying within the cell (naming the file, line and column), a column
/// constant across the cells, given twice, or collinear with another, too few cells for the
/// slopes, a reference value that is not finite.
pub fn fit_pooled_file_with(
    req: &FadeFitRequest,
    cell_col: &str,
    covariates: &[CovariateColumn],
) -> Result<PooledFits, Error> {
    req.validate()?;
    let flag = |key| req.spelling.name(key);
    let Some(path) = &req.capacity else {
        return Err(Error::invalid(
            flag("pooled"),
            format!(
                "a pooled fit needs a capacity-check file ({})",
                flag("capacity")
            ),
        ));
    };
    if req.resistance.is_some() {
        return Err(Error::invalid(
            flag("resistance"),
            format!(
                "a pooled fit fits capacity checks only: drop {} or {}",
                flag("resistance"),
                flag("pooled")
            ),
        ));
    }
    let name = path.display().to_string();
    let column = req.capacity_y();
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut ea_io::open_regular(path, "capacity-check file", ea_io::MAX_CELL_BYTES)?,
        &mut text,
    )
    .map_err(|e| Error::invalid(&name, format!("cannot read the capacity-check file: {e}")))?;
    let packs = pooled_cells(&text, &name, (&req.x, &column), cell_col, &flag("cell_col"))?;
    let mut covs = Vec::with_capacity(covariates.len());
    for c in covariates {
        covs.push(Covariate {
            name: c.column.clone(),
            values: cell_covariate(&text, &name, cell_col, &c.column, &flag("covariate"))?,
            reference: c.reference,
        });
    }
    let options = PooledOptions {
        eol_soh: req.eol_soh,
        covariates: covs,
        ..PooledOptions::default()
    };
    let fit = fit_pooled(&packs, &options)
        .map_err(|e| Error::Discharge(ea_io::input_err(&name, None, None, e.to_string())))?;
    Ok(PooledFits {
        request: req.clone(),
        cell_col: cell_col.to_string(),
        path: name,
        column,
        fit,
        covariates: covariates.to_vec(),
    })
}

/// Per cell (in order of first appearance), the value of column `column` on its rows: one
/// number, the same on every row of the cell.
fn cell_covariate(
    text: &str,
    source: &str,
    cell_col: &str,
    column: &str,
    flag: &str,
) -> Result<Vec<f64>, Error> {
    let (header, records) = ea_io::csv_rows(text, source, "a pooled fit", MAX_POOLED_CHECKS)
        .map_err(Error::Discharge)?;
    let find = |c: &str| header.iter().position(|h| *h == c.to_ascii_lowercase());
    let fail = |line: Option<u64>, m: String| {
        Err(Error::Discharge(ea_io::input_err(
            source,
            line,
            Some(column),
            m,
        )))
    };
    let (Some(ci), Some(vi)) = (find(cell_col), find(column)) else {
        return fail(
            Some(1),
            format!(
                "no column \"{}\" ({flag}); found {}",
                ea_io::clip(column),
                ea_io::clip(&header.join(", "))
            ),
        );
    };
    let mut cells: Vec<(String, f64, u64)> = Vec::new();
    for (line, rec) in &records {
        let cell = rec.get(ci).unwrap_or("");
        let raw = rec.get(vi).unwrap_or("").trim();
        let v = match raw.parse::<f64>() {
            _ if raw.is_empty() => {
                return fail(
                    Some(*line),
                    format!(
                        "empty cell: the covariate {flag} {} needs a value on every row of cell {}",
                        ea_io::clip(column),
                        ea_io::clip(cell)
                    ),
                );
            }
            Err(_) => {
                return fail(
                    Some(*line),
                    format!("\"{}\" is not a number", ea_io::clip(raw)),
                );
            }
            Ok(v) if !v.is_finite() => {
                return fail(
                    Some(*line),
                    format!("{} is not a finite number", ea_io::clip(raw)),
                );
            }
            Ok(v) => v,
        };
        match cells.iter().find(|(c, _, _)| c == cell) {
            Some((_, first, at)) if *first != v => {
                return fail(
                    Some(*line),
                    format!(
                        "{v} differs from cell {}'s {first} on line {at}: a covariate is one value per cell",
                        ea_io::clip(cell),
                    ),
                );
            }
            Some(_) => {}
            None => cells.push((cell.to_string(), v, *line)),
        }
    }
    Ok(cells.into_iter().map(|(_, v, _)| v).collect())
}

/// The cells of a pooled capacity-check file, in order of first appearance: each cell's
/// checks read by `ea_io::capacity::read_capacity_checks` from the file with the other cells'
/// rows blanked (so every error names the file's own line).
fn pooled_cells(
    text: &str,
    source: &str,
    (x, y): (&str, &str),
    cell_col: &str,
    flag: &str,
) -> Result<Vec<PoolPack>, Error> {
    let (header, records) = ea_io::csv_rows(text, source, "a pooled fit", MAX_POOLED_CHECKS)
        .map_err(Error::Discharge)?;
    let want = cell_col.to_ascii_lowercase();
    let ci = header.iter().position(|h| *h == want).ok_or_else(|| {
        Error::Discharge(ea_io::input_err(
            source,
            Some(1),
            None,
            format!(
                "no column \"{}\" ({flag}); found {}",
                ea_io::clip(cell_col),
                ea_io::clip(&header.join(", "))
            ),
        ))
    })?;
    // the data lines of each cell (1-based line numbers of the file)
    let mut cells: Vec<(String, Vec<usize>)> = Vec::new();
    for (line, rec) in &records {
        let line = *line as usize;
        let cell = rec.get(ci).unwrap_or("").to_string();
        match cells.iter().position(|(c, _)| *c == cell) {
            Some(k) => cells[k].1.push(line),
            None if cells.len() == MAX_POOLED_PACKS => {
                return Err(Error::Discharge(ea_io::input_err(
                    source,
                    Some(line as u64),
                    Some(cell_col),
                    format!("more than {MAX_POOLED_PACKS} cells: the most a pooled fit takes"),
                )));
            }
            None => cells.push((cell, vec![line])),
        }
    }
    let lines: Vec<&str> = text.split('\n').collect();
    let mut owner = vec![usize::MAX; lines.len() + 1];
    for (k, (_, ls)) in cells.iter().enumerate() {
        for &l in ls {
            if l >= 1 && l <= lines.len() {
                owner[l] = k;
            }
        }
    }
    cells
        .iter()
        .enumerate()
        .map(|(k, (cell, _))| {
            let own: String = lines
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    let o = owner[i + 1];
                    if o == usize::MAX || o == k { *l } else { "" }
                })
                .collect::<Vec<_>>()
                .join("\n");
            let d = read_capacity_checks(own.as_bytes(), source, x, y)?;
            Ok(PoolPack {
                name: cell.clone(),
                flights: d.flights,
                capacity_ah: d.capacity_ah,
            })
        })
        .collect()
}

/// Four significant digits for a comment.
fn fmt4(v: f64) -> String {
    format!("{}", format!("{v:.4e}").parse::<f64>().unwrap_or(v))
}

/// A flights band in JSON, every key present.
fn flights_band_json(b: &FlightsBand) -> Value {
    json!({
        "eol_soh": b.eol_soh,
        "flights_p10": b.flights[0],
        "flights_p50": b.flights[1],
        "flights_p90": b.flights[2],
        "flights_p10_is_lower_bound": b.lower_bound[0],
        "flights_p50_is_lower_bound": b.lower_bound[1],
        "flights_p90_is_lower_bound": b.lower_bound[2],
        "horizon_flights": MAX_FLIGHTS,
    })
}

fn factor_json(f: &FactorBand) -> Value {
    json!({ "mean": f.mean, "p10": f.p10, "p50": f.p50, "p90": f.p90 })
}

fn posterior_json(p: &PackPosterior, names: &[String]) -> Value {
    let mut v = json!({
        "cell": p.name,
        "checks": p.checks,
        "q0_ah": p.q0_ah,
        "factor": factor_json(&p.factor),
        "prediction": flights_band_json(&p.prediction),
    });
    if !names.is_empty() {
        v["covariates"] = covariate_values_json(names, &p.covariates);
    }
    v
}

/// `{column: value}` of a pack's covariates.
fn covariate_values_json(names: &[String], values: &[f64]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.clone(), json!(v)))
            .collect(),
    )
}

impl PooledFits {
    /// The fit's warnings.
    pub fn warnings(&self) -> Vec<String> {
        self.fit.warnings.clone()
    }

    /// The JSON `inputs`: `capacity`, `x`, `y`, `cell_col`, `eol_soh`, `pooled`, and the stress
    /// when given.
    pub fn json_inputs(&self) -> Value {
        let mut inputs = json!({
            "capacity": self.path,
            "x": self.request.x,
            "y": self.column,
            "cell_col": self.cell_col,
            "eol_soh": self.request.eol_soh,
            "pooled": true,
        });
        if let Some(s) = self.request.stress {
            inputs["stress"] = json!(s);
        }
        if !self.covariates.is_empty() {
            inputs["covariates"] = json!(
                self.covariates
                    .iter()
                    .map(|c| c.column.clone())
                    .collect::<Vec<_>>()
            );
        }
        inputs
    }

    /// The JSON sections: `laws` (each law's population: `law, params, shape_stderr, mu, mu_se,
    /// sigma, sigma_se` (`null` with `sigma_on_bound: true`, and a warning), `noise_ah, bic,
    /// weight`), `chosen`, `population` (the prior of a new pack: `alpha_spread` = σ of the
    /// chosen law, `factor`, `prediction`), `packs` (per cell: `cell, checks, q0_ah, factor,
    /// prediction`) and `envelope`. With covariates, each law adds `covariates` (per column its
    /// `slope` of `ln alpha` per unit, `slope_se`, `reference`, `mean`), `population` and each
    /// pack `covariates` (`{column: value}`, the population's at the reference), and `mu`,
    /// `params`, the population's prior are at the reference values.
    pub fn json_sections(&self) -> Vec<(&'static str, Value)> {
        let f = &self.fit;
        let cov_names = f.covariate_names();
        let laws: Vec<Value> = f
            .laws
            .iter()
            .map(|l| {
                let names = l.law.param_names();
                let shape = l.shape_se.as_ref().map_or_else(Map::new, |se| {
                    params_map(&names[names.len() - se.len()..], se)
                });
                let mut v = json!({
                    "law": l.law.name(),
                    "params": Value::Object(params_map(names, &l.params)),
                    "shape_stderr": Value::Object(shape),
                    "mu": l.mu,
                    "mu_se": l.mu_se,
                    "sigma": l.sigma,
                    "sigma_se": l.sigma_se,
                    "sigma_on_bound": l.sigma_se.is_none(),
                    "noise_ah": l.noise_ah,
                    "bic": l.bic,
                    "weight": l.weight,
                });
                if !l.covariates.is_empty() {
                    v["covariates"] = Value::Array(
                        l.covariates
                            .iter()
                            .map(|c| {
                                json!({
                                    "name": c.name,
                                    "slope": c.slope,
                                    "slope_se": c.slope_se,
                                    "reference": c.reference,
                                    "mean": c.mean,
                                })
                            })
                            .collect(),
                    );
                }
                v
            })
            .collect();
        let chosen = &f.laws[f.chosen];
        let mut population = json!({
            "law": chosen.law.name(),
            "alpha_spread": chosen.sigma,
            "alpha_spread_se": chosen.sigma_se,
            "factor": factor_json(&f.prior.factor),
            "prediction": flights_band_json(&f.prior.prediction),
        });
        if !cov_names.is_empty() {
            population["covariates"] = covariate_values_json(&cov_names, &f.prior.covariates);
        }
        vec![
            ("laws", Value::Array(laws)),
            ("chosen", json!(chosen.law.name())),
            ("population", population),
            (
                "packs",
                Value::Array(
                    f.packs
                        .iter()
                        .map(|p| posterior_json(p, &cov_names))
                        .collect(),
                ),
            ),
            (
                "envelope",
                json!({
                    "flights_from": f.flights_range[0],
                    "flights_to": f.flights_range[1],
                    "points": f.checks,
                    "cells": f.packs.len(),
                }),
            ),
        ]
    }

    /// The population's `[[fade]]` block: the chosen law when a scenario can hold it (else the
    /// best other by BIC), at the typical pack (`α = e^μ`, at unit stress with a stress), and
    /// `[fade.uncertainty] log_covariance` the population's spread of a new pack's log-rate,
    /// `σ² + se(μ)²` (on `alpha`, and on `alpha_exp` fully correlated with it, `beta` fixed).
    ///
    /// # Errors
    /// No law a scenario can hold was fitted, or a value is not finite.
    pub fn block(&self) -> Result<FadeBlock, Error> {
        let f = &self.fit;
        let pick = f
            .laws
            .iter()
            .filter(|l| l.law != CapacityLaw::Power)
            .min_by(|a, b| a.bic.total_cmp(&b.bic))
            .ok_or_else(|| {
                Error::invalid(
                    "fade fit --pooled",
                    "no capacity law a scenario file can hold (linear, sqrt, sqrt-exp) could be fitted",
                )
            })?;
        let mut b = FadeBlock::default();
        b.comments.push(format!(
            "eaplan fade fit --pooled --capacity {} --cell-col {}: {} cells, {} capacity checks, flights {} to {}",
            self.path,
            self.cell_col,
            f.packs.len(),
            f.checks,
            f.flights_range[0],
            f.flights_range[1]
        ));
        if f.laws[f.chosen].law == CapacityLaw::Power {
            b.comments.push(
                "the chosen law (power) has no scenario form yet: the best of linear/sqrt/sqrt-exp follows"
                    .into(),
            );
        }
        let v = pick.sigma * pick.sigma + pick.mu_se * pick.mu_se;
        b.comments.push(format!(
            "the population's typical pack (alpha = e^mu); pack-to-pack spread of ln alpha sigma = {}{}, se(mu) = {}: a fleet's [[group]] alpha_spread = {}, and in a fleet file log_covariance = [[{}]] (se(mu)^2: the law's own uncertainty, drawn once per draw for every pack; as written, sigma^2 + se(mu)^2, it is one new pack's)",
            fmt4(pick.sigma),
            pick.sigma_se
                .map_or_else(|| " (on its bound)".to_string(), |s| format!(" (se {})", fmt4(s))),
            fmt4(pick.mu_se),
            fmt4(pick.sigma),
            fmt4(pick.mu_se * pick.mu_se)
        ));
        if !pick.covariates.is_empty() {
            b.comments.push(format!(
                "covariates of ln alpha (slope per unit, se): {}; this block is the population at {} (a pack at other values: alpha x e^(slope (x - reference)); sigma is the spread the covariates leave)",
                pick.covariates
                    .iter()
                    .map(|c| format!(
                        "{} {} ({})",
                        c.name,
                        fmt4(c.slope),
                        c.slope_se.map_or_else(|| "no se".to_string(), fmt4)
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                pick.covariates
                    .iter()
                    .map(|c| format!("{} = {}", c.name, fmt4(c.reference)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let stress = self.request.stress;
        b.comments.push(match stress {
            Some(st) => format!("alpha at unit stress (the data's stress {st} divided out)"),
            None => {
                "alpha at the data's own stress (give --stress to report it at unit stress)".into()
            }
        });
        let scale = stress.map_or(1.0, |s| 1.0 / s);
        let p = &pick.params;
        let (law, log) = match pick.law {
            CapacityLaw::Linear => (LawKind::Linear, vec![vec![v]]),
            CapacityLaw::Sqrt => (LawKind::Sqrt, vec![vec![v]]),
            _ => (
                LawKind::SqrtExp,
                vec![vec![v, v, 0.0], vec![v, v, 0.0], vec![0.0, 0.0, 0.0]],
            ),
        };
        b.comments.push(
            "[fade.uncertainty] log_covariance: sigma^2 + se(mu)^2, the spread of a new pack's ln alpha (alpha and alpha_exp scale together, beta is shared): --draws draws new packs of this population"
                .into(),
        );
        let spec = FadeSpec {
            alpha_exp: (law == LawKind::SqrtExp).then(|| p[2] * scale),
            beta: (law == LawKind::SqrtExp).then(|| p[3]),
            envelope: Some(Envelope {
                flights: Some(f.flights_range),
                c_rate: self.request.c_rate,
                dod: self.request.dod,
            }),
            ..FadeSpec::new(format!("pooled-{}", pick.law.name()), law, p[1] * scale)
        };
        let finite = spec.alpha.is_finite()
            && spec.alpha_exp.is_none_or(f64::is_finite)
            && spec.beta.is_none_or(f64::is_finite)
            && v.is_finite();
        if !finite {
            return Err(Error::invalid(
                "fade fit --pooled",
                "a fitted parameter is not finite: the data cannot support the block",
            ));
        }
        b.spec = Some(AsWritten {
            spec,
            uncertainty: Some(FadeUncertainty {
                params: Default::default(),
                covariance: Some(Covariance::Log(log)),
            }),
        });
        Ok(b)
    }
}

/// One law's prediction in JSON, every key present: `law, weight, flights_at_optimum`, its
/// `flights_p10/p50/p90` over its draws (the optimum's value without a band), the lower-bound
/// flags (beyond the horizon, given as the horizon) and `band`.
fn law_prediction_json(p: &LawPrediction) -> Value {
    let opt = p.flights_at_optimum;
    let q = p.percentiles.unwrap_or([opt; 3]);
    let v = |x: Option<f64>| x.unwrap_or(MAX_FLIGHTS);
    json!({
        "law": p.law.name(),
        "weight": p.weight,
        "flights_at_optimum": v(opt),
        "flights_at_optimum_is_lower_bound": opt.is_none(),
        "flights_p10": v(q[0]),
        "flights_p50": v(q[1]),
        "flights_p90": v(q[2]),
        "flights_p10_is_lower_bound": q[0].is_none(),
        "flights_p50_is_lower_bound": q[1].is_none(),
        "flights_p90_is_lower_bound": q[2].is_none(),
        "band": p.percentiles.is_some(),
    })
}

fn params_map(names: &[&str], values: &[f64]) -> Map<String, Value> {
    names
        .iter()
        .zip(values)
        .map(|(k, v)| ((*k).to_string(), json!(v)))
        .collect()
}

/// The keys every law has in JSON: `law, params, stderr, rmse, aic, bic, rank` (`stderr`
/// empty when the fit determines no standard errors).
fn law_keys(
    law: &str,
    names: &[&str],
    params: &[f64],
    std_errors: Option<&[f64]>,
    [rmse, aic, bic]: [f64; 3],
    rank: usize,
) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("law".into(), json!(law));
    m.insert("params".into(), Value::Object(params_map(names, params)));
    let stderr = std_errors.map_or_else(Map::new, |s| params_map(names, s));
    m.insert("stderr".into(), Value::Object(stderr));
    m.insert("rmse".into(), json!(rmse));
    m.insert("aic".into(), json!(aic));
    m.insert("bic".into(), json!(bic));
    m.insert("rank".into(), json!(rank));
    m
}

/// One capacity law in JSON: [`law_keys`] (RMSE in Ah), and `params_unit_stress` with a stress.
fn law_json(l: &LawFit) -> Value {
    let names = l.law.param_names();
    let se = l.std_errors.as_deref();
    let stats = [l.rmse_ah, l.aic, l.bic];
    let mut m = law_keys(l.law.name(), names, &l.params, se, stats, l.rank);
    if !l.unit_stress_alphas.is_empty() {
        let u: Map<String, Value> = l
            .unit_stress_alphas
            .iter()
            .map(|(k, v)| ((*k).to_string(), json!(v)))
            .collect();
        m.insert("params_unit_stress".into(), Value::Object(u));
    }
    Value::Object(m)
}

/// One resistance law in JSON: [`law_keys`] (RMSE in Ω), and `params_unit_stress` with a
/// stress.
fn resistance_law_json(l: &ResistanceLawFit) -> Value {
    let names = l.law.param_names();
    let se = l.std_errors.as_deref();
    let stats = [l.rmse_ohm, l.aic, l.bic];
    let mut m = law_keys(l.law.name(), names, &l.params, se, stats, l.rank);
    if let Some(u) = l.alpha_unit_stress {
        m.insert("params_unit_stress".into(), json!({ "alpha": u }));
    }
    Value::Object(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_conditional_covariance_is_the_schur_complement() {
        let s = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 2.0, 1.0, 2.0, 0.5, 2.0, 0.5, 3.0]);
        let c = conditional(&s, &[0, 1], &[2]);
        // Σ_PP − Σ_PF Σ_FF⁻¹ Σ_FP with Σ_FF = 3
        let want = [4.0 - 4.0 / 3.0, 1.0 - 1.0 / 3.0, 2.0 - 0.25 / 3.0];
        assert!((c[(0, 0)] - want[0]).abs() < 1e-12);
        assert!((c[(0, 1)] - want[1]).abs() < 1e-12 && c[(0, 1)] == c[(1, 0)]);
        assert!((c[(1, 1)] - want[2]).abs() < 1e-12);
        assert_eq!(conditional(&s, &[0], &[]), DMatrix::from_element(1, 1, 4.0));
    }

    /// The fits of synthetic checks `Q = 3 (1 − 0.002 √n)` (±2 mAh) through a temporary file.
    fn sqrt_fits(stress: Option<f64>) -> FadeFits {
        let dir = std::env::temp_dir().join(format!("ea-sweep-fadefit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("c{}.csv", stress.unwrap_or(1.0)));
        let mut t = String::from("n,q\n");
        for k in 0..=20 {
            let n = 50.0 * f64::from(k);
            let e = f64::from((k * 7919 + 13) % 101) / 50.0 - 1.0;
            t.push_str(&format!(
                "{n},{}\n",
                3.0 * (1.0 - 0.002 * n.sqrt()) + 0.002 * e
            ));
        }
        std::fs::write(&path, t).unwrap();
        let fits = fit(&FadeFitRequest {
            capacity: Some(path.clone()),
            x: "n".into(),
            y: Some("q".into()),
            stress,
            ..FadeFitRequest::default()
        })
        .unwrap();
        std::fs::remove_file(path).ok();
        fits
    }

    #[test]
    fn the_block_draws_the_log_of_alpha_with_the_delta_method() {
        for stress in [None, Some(2.0)] {
            let fits = sqrt_fits(stress);
            let c = fits.capacity.as_ref().unwrap();
            let l = &c.fit.laws[c.fit.chosen];
            assert_eq!(l.law, CapacityLaw::Sqrt);
            let b = fits.block().unwrap();
            let spec = b.spec.as_ref().unwrap();
            let s = stress.unwrap_or(1.0);
            assert_eq!(spec.alpha, l.params[1] / s);
            let Some(Covariance::Log(m)) = spec.uncertainty.as_ref().unwrap().covariance.clone()
            else {
                panic!("{spec:?}")
            };
            // Var(ln α) = Var(α)/α², whatever the stress
            let rel = l.std_errors.as_ref().unwrap()[1] / l.params[1];
            assert!((m[0][0] / (rel * rel) - 1.0).abs() < 1e-12, "{m:?}");
            assert!(b.warnings.is_empty(), "{:?}", b.warnings);
            // the TOML reads back to the same spec and [fade.uncertainty]
            let text = b.to_toml();
            assert!(text.contains("log_covariance = [["), "{text}");
            let back = crate::config::parse_toml(&text, "block.toml").unwrap();
            assert_eq!(&back.fade[0], &spec.spec, "{text}");
            assert_eq!(
                back.uncertainty.fade_uncertainty(&spec.name),
                spec.uncertainty,
                "{text}"
            );
        }
    }

    #[test]
    fn bad_options_are_refused_naming_the_flag() {
        let base = FadeFitRequest {
            capacity: Some("c.csv".into()),
            ..FadeFitRequest::default()
        };
        for (r, want) in [
            (
                FadeFitRequest {
                    eol_soh: 1.5,
                    ..base.clone()
                },
                "invalid --eol 1.5: expected a fraction of the first capacity in (0, 1)",
            ),
            (
                FadeFitRequest {
                    stress: Some(0.0),
                    ..base.clone()
                },
                "invalid --stress 0: expected a number in (0, 1000]",
            ),
            (
                FadeFitRequest {
                    dod: Some([0.5, 1.2]),
                    ..base.clone()
                },
                "invalid --dod 0.5..1.2: a depth of discharge is a fraction in [0, 1]",
            ),
            (
                FadeFitRequest {
                    capacity: None,
                    ..base.clone()
                },
                "give a capacity-check file (--capacity) or a resistance file (--resistance)",
            ),
        ] {
            let e = fit(&r).unwrap_err();
            assert_eq!(e.kind(), crate::ErrorKind::BadInput);
            assert!(e.to_string().contains(want), "{e}");
        }
        // Python's keywords, in Python's spelling
        for (r, want) in [
            (
                FadeFitRequest {
                    eol_soh: 1.5,
                    spelling: Spelling::Keywords,
                    ..base.clone()
                },
                "invalid eol_soh 1.5: expected",
            ),
            (
                FadeFitRequest {
                    c_rate: Some([2.0, 1.0]),
                    spelling: Spelling::Keywords,
                    ..base.clone()
                },
                "invalid c_rate 2..1: expected",
            ),
        ] {
            let e = fit(&r).unwrap_err().to_string();
            assert!(e.contains(want) && !e.contains("--"), "{e}");
        }
    }
}
