//! Every fleet question as one call and one answer: which engine call answers which options
//! ([`FleetSimulateOptions::run`], [`FleetUpdateOptions::run`], [`FleetOptimizeOptions::run`],
//! [`compare`]) stated once here, and the answer as named sections ([`FleetAnswer`]: figures,
//! row tables, warnings) that a front end renders with one generic function instead of
//! assembling a dict per command (the Python wheel's `fleet_*` functions do: figures → dict
//! items, row tables → numpy columns, warnings → Python warnings and a `"warnings"` key).
//!
//! The sections keep the order and the names of the answers as the wheel has always returned
//! them; a figure that does not exist is `null` (a [`Section::Figures`] `null` is a number
//! that is none: NaN, as in the columns).

use std::path::Path;

use ea_sweep::montecarlo::{Draws, McStats, Progress};
use ea_sweep::table::Table;
use serde::Serialize;
use serde_json::Value;

use crate::document::{update_meta, value};
use crate::montecarlo as mc;
use crate::options::{
    FleetOptimizeCall, FleetOptimizeOptions, FleetSimulateOptions, FleetUpdateOptions,
};
use crate::report::FleetReport;
use crate::{Error, FleetSpec};

/// One section of a [`FleetAnswer`].
#[derive(Debug, Clone, PartialEq)]
pub enum Section {
    /// A value as JSON has it (a number, text, a list or a map; `null`: none).
    Value(Value),
    /// A flat map of figures whose `null` is a number that is none (NaN in a front end with
    /// numbers only: the mean pack life of a fleet whose packs do not retire).
    Figures(Value),
    /// A row table (typed columns named like the CLI's).
    Rows(Table),
    /// The answer's [`FleetAnswer::warnings`], at this place among the sections.
    Warnings,
}

/// The answer of one fleet call: its sections in order, and its warnings (each also to be
/// said, e.g. on stderr or as a Python warning).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FleetAnswer {
    /// The named sections, in order.
    pub sections: Vec<(String, Section)>,
    /// What the answer must say in words (a cap, an extrapolation, a tie, …).
    pub warnings: Vec<String>,
}

impl FleetAnswer {
    fn push(&mut self, name: &str, s: Section) {
        self.sections.push((name.to_string(), s));
    }

    fn value<T: Serialize + ?Sized>(&mut self, name: &str, x: &T) -> Result<(), Error> {
        let v = value(x, name)?;
        self.push(name, Section::Value(v));
        Ok(())
    }

    fn rows<T: Serialize>(&mut self, name: &str, rows: &[T]) -> Result<(), Error> {
        let t = Table::new(rows).map_err(|e| Error::Internal(format!("{name}: {e}")))?;
        self.push(name, Section::Rows(t));
        Ok(())
    }

    /// The sections of a fleet report: `summary`, `cost_split`, `per_year`, `groups`, `routes`,
    /// `packs`, `tails`, and `turnaround` and `bases` when the fleet has them.
    fn report(&mut self, r: &FleetReport) -> Result<(), Error> {
        let summary = value(&r.summary, "summary")?;
        self.push("summary", Section::Figures(summary));
        self.value("cost_split", &r.cost_split)?;
        self.rows("per_year", &r.per_year)?;
        self.rows("groups", &r.groups)?;
        self.rows("routes", &r.routes)?;
        self.rows("packs", &r.packs)?;
        self.rows("tails", &r.tails)?;
        if !r.turnaround.is_empty() {
            self.rows("turnaround", &r.turnaround)?;
        }
        if !r.bases.is_empty() {
            self.rows("bases", &r.bases)?;
        }
        Ok(())
    }

    /// The bands of a Monte Carlo run (`study`, `draws`, `bands`, `probabilities`:
    /// [`McStats::report_value`]), then the warnings.
    fn bands(&mut self, stats: &McStats) {
        let mut v = stats.report_value();
        for k in ["study", "draws", "bands", "probabilities"] {
            self.push(k, Section::Value(v[k].take()));
        }
        self.push("warnings", Section::Warnings);
    }

    /// A spares search's answer and its draws.
    fn spares(&mut self, a: &mc::SparesAnswer, d: &Draws) {
        let items = [
            ("spares", Value::from(a.spares)),
            ("probability", Value::from(a.probability)),
            ("probability_one_fewer", a.probability_one_fewer.into()),
            ("evaluations", Value::from(a.evaluations)),
            ("draws", Value::from(d.count)),
            ("seed", Value::from(d.seed)),
        ];
        for (k, v) in items {
            self.push(k, Section::Value(v));
        }
    }
}

impl FleetSimulateOptions {
    /// `fleet simulate`: the fleet's report, or with draws its bands (no warnings: the draws
    /// keep none).
    ///
    /// # Errors
    /// A bad option, and as [`crate::simulate_with_progress`] / [`mc::simulate_draws`].
    pub fn run(&self, spec: &FleetSpec, progress: &dyn Progress) -> Result<FleetAnswer, Error> {
        let mut a = FleetAnswer::default();
        if let Some(d) = self.draws()? {
            a.bands(&mc::simulate_draws(spec, &d, progress)?);
            return Ok(a);
        }
        let r = crate::simulate_with_progress(spec, progress)?;
        a.report(&r)?;
        a.push("warnings", Section::Warnings);
        a.warnings = r.warnings;
        Ok(a)
    }
}

impl FleetUpdateOptions {
    /// `fleet update`: the checks of the file `checks` learned, and the replan's report with
    /// `retirement`, `rotations`, `rotations_note` and `update`; with draws the bands of the
    /// learned fleet and the same sections.
    ///
    /// # Errors
    /// A bad option or checks file, and as [`crate::update::update`] /
    /// [`mc::simulate_draws_learned`].
    pub fn run(
        &self,
        spec: &FleetSpec,
        checks: &Path,
        progress: &dyn Progress,
    ) -> Result<FleetAnswer, Error> {
        let draws = self.draws()?;
        let checks = ea_io::load_fleet_checks_file(checks)?;
        let opts = self.update_options()?;
        let u = crate::update::update(spec, &checks, &opts)?;
        let mut a = FleetAnswer {
            warnings: [&u.warnings[..], &u.report.warnings[..]].concat(),
            ..FleetAnswer::default()
        };
        let meta = Section::Value(update_meta(&u, opts.noise_soh));
        let learned = |a: &mut FleetAnswer| -> Result<(), Error> {
            a.rows("retirement", &u.tails)?;
            a.rows("rotations", &u.rotations)?;
            a.value("rotations_note", &u.rotations_note)
        };
        if let Some(d) = draws {
            a.bands(&mc::simulate_draws_learned(spec, &d, progress, &u)?);
            a.push("update", meta);
            learned(&mut a)?;
        } else {
            a.report(&u.report)?;
            learned(&mut a)?;
            a.push("update", meta);
            a.push("warnings", Section::Warnings);
        }
        Ok(a)
    }
}

impl FleetOptimizeOptions {
    /// `fleet optimize`: the one search [`Self::call`] names, answered.
    ///
    /// # Errors
    /// Options that do not go together or a bad value ([`Self::call`]), and as the search.
    pub fn run(&self, spec: &FleetSpec, progress: &dyn Progress) -> Result<FleetAnswer, Error> {
        let mut a = FleetAnswer::default();
        match self.call()? {
            FleetOptimizeCall::ChargeRates(opts) => {
                let t = crate::charge_rates::charge_rates(spec, &opts)?;
                a.rows("rows", &t.rows)?;
                a.value("best", &t.best)?;
                a.value("objective", t.objective)?;
                a.value("absent", &t.absent)?;
                a.value("evaluations", &t.evaluations)?;
                a.warnings = t.warnings;
            }
            FleetOptimizeCall::SparesByPolicy {
                policies,
                target,
                service,
                draws,
            } => {
                let c = mc::spares_by_policy(spec, &policies, target, service, &draws, progress)?;
                a.value("policy", c.policy)?;
                a.spares(&c.spares, &draws);
                a.rows("policies", &c.policies)?;
                a.warnings = c.warnings;
            }
            FleetOptimizeCall::SparesFor { target, draws } => {
                a.spares(&mc::spares_for(spec, target, &draws, progress)?, &draws);
            }
            FleetOptimizeCall::SparesForService {
                service,
                confidence,
                draws,
            } => {
                let s = mc::spares_for_service(spec, service, confidence, &draws, progress)?;
                a.spares(&s, &draws);
            }
            FleetOptimizeCall::Optimize(opts) => {
                let r = crate::optimize(spec, &opts)?;
                a.rows("routes", &r.routes)?;
                a.rows("groups", &r.groups)?;
                if let Some(sp) = &r.spares {
                    a.value("spares", sp)?;
                }
                a.value("file_cost_per_km_usd", &r.file_cost_per_km_usd)?;
                a.value("best_cost_per_km_usd", &r.best_cost_per_km_usd)?;
                a.value("saving_usd_per_km", &r.saving_usd_per_km)?;
                a.value("evaluations", &r.evaluations)?;
                a.warnings = r.warnings;
            }
        }
        a.push("warnings", Section::Warnings);
        Ok(a)
    }
}

/// `fleet compare`: `headline` and `per_year` of plan B against plan A, then the warnings.
///
/// # Errors
/// As [`crate::compare::compare`].
pub fn compare(a: &FleetSpec, b: &FleetSpec) -> Result<FleetAnswer, Error> {
    let c = crate::compare::compare(a, b)?;
    let mut ans = FleetAnswer::default();
    ans.rows("headline", &c.headline)?;
    ans.rows("per_year", &c.per_year)?;
    ans.push("warnings", Section::Warnings);
    ans.warnings = c.warnings;
    Ok(ans)
}

#[cfg(test)]
mod tests {
    use super::*;

    use ea_sweep::montecarlo::Silent as Quiet;

    fn example() -> FleetSpec {
        FleetSpec::from_toml(crate::EXAMPLE_TOML, "fleet init").unwrap()
    }

    fn names(a: &FleetAnswer) -> Vec<&str> {
        a.sections.iter().map(|(k, _)| k.as_str()).collect()
    }

    #[test]
    fn a_simulation_answers_the_sections_of_the_cli_document_in_order() {
        let spec = example();
        let a = FleetSimulateOptions::default().run(&spec, &Quiet).unwrap();
        let doc = crate::document::simulate(&spec, &crate::simulate(&spec).unwrap()).unwrap();
        let mut cli: Vec<&str> = doc.sections.iter().map(|(k, _)| *k).collect();
        cli.push("warnings");
        assert_eq!(names(&a), cli);
        let Section::Figures(s) = &a.sections[0].1 else {
            panic!("summary is not figures")
        };
        assert!(s["packs_bought"].as_u64().is_some_and(|p| p > 0), "{s}");
        let Section::Rows(t) = &a.sections[6].1 else {
            panic!("tails is not rows")
        };
        assert_eq!(Some(t.len() as u64), s["tails"].as_u64());
    }

    #[test]
    fn draws_answer_bands_and_refuse_a_bad_count_in_the_library_words() {
        let o = FleetSimulateOptions {
            draws: Some(ea_sweep::options::Whole::Int(2)),
            seed: Some(ea_sweep::options::Whole::Int(3)),
        };
        let a = o.run(&example(), &Quiet).unwrap();
        assert_eq!(
            names(&a),
            ["study", "draws", "bands", "probabilities", "warnings"]
        );
        let bad = FleetSimulateOptions {
            draws: Some(ea_sweep::options::Whole::Int(0)),
            seed: None,
        };
        let e = bad.run(&example(), &Quiet).unwrap_err().to_string();
        assert!(e.contains("draws"), "{e}");
    }

    #[test]
    fn a_spares_search_says_none_below_zero_spares_as_null() {
        let o: FleetOptimizeOptions = toml::from_str("spares_for = 0.5\ndraws = 2").unwrap();
        let a = o.run(&example(), &Quiet).unwrap();
        assert_eq!(
            names(&a),
            [
                "spares",
                "probability",
                "probability_one_fewer",
                "evaluations",
                "draws",
                "seed",
                "warnings"
            ]
        );
        let Section::Value(Value::Number(d)) = &a.sections[4].1 else {
            panic!("draws is not a number")
        };
        assert_eq!(d.as_u64(), Some(2));
    }

    #[test]
    fn a_fleet_from_a_value_is_the_fleet_of_its_file_and_names_a_bad_key() {
        let v: toml::Value = toml::from_str(crate::EXAMPLE_TOML).unwrap();
        let a = FleetSpec::from_value(v.clone(), "config").unwrap();
        let summary = |s: &FleetSpec| crate::simulate(s).unwrap().summary;
        assert_eq!(summary(&a), summary(&example()));
        let mut bad = v;
        bad["fleet"]["years"] = toml::Value::String("ten".into());
        let e = FleetSpec::from_value(bad, "config")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("invalid config.fleet.years"), "{e}");
    }

    #[test]
    fn a_whole_day_is_asked_of_today_day() {
        let o = FleetUpdateOptions {
            today_day: Some(ea_sweep::options::Whole::Float(2.5)),
            ..FleetUpdateOptions::default()
        };
        assert_eq!(
            o.update_options().unwrap_err().to_string(),
            "invalid today: day 2.5: expected a whole fleet day, 1 or more"
        );
        let o = FleetUpdateOptions::default().update_options().unwrap();
        assert_eq!(o.noise_soh, crate::update::DEFAULT_NOISE_SOH);
    }
}
