//! What a front end asks of a study call beyond its options ([`crate::options`]), assembled
//! once here so that a binding only converts:
//!
//! * [`Answer::returned`] — an answer as the Python wheel returns it (a Monte Carlo report, the
//!   primary table's columns, or the named sections with `warnings`), chosen by the answer's
//!   [`PythonView`] and its bands;
//! * [`StudyOptions::chunk`] — the study of one Monte Carlo chunk of a distributed run
//!   (`eaplan.dask`: `montecarlo_stats`, `montecarlo_warnings`), with its rules (draws required;
//!   the fleet study takes only its file's keywords) worded once;
//! * [`merge_chunks`] — the serialised statistics of chunks read and merged (any order).

use serde_json::Value;

use crate::Error;
use crate::montecarlo::{Draws, McStats};
use crate::options::StudyOptions;
use crate::study::{Answer, Content, PythonView, Study};
use crate::table::Table;

/// An answer as the Python wheel returns it.
#[derive(Debug, Clone, PartialEq)]
pub enum Returned {
    /// A JSON value: with draws, the bands' report (`study`, `draws`, `bands`, `probabilities`)
    /// and `warnings`.
    Value(Value),
    /// The primary table's columns (an empty table when the answer has none).
    Columns(Table),
    /// The sections Python sees under their keys, in order, then `warnings`.
    Sections {
        /// `(key, content)` of each section Python sees.
        sections: Vec<(&'static str, Content)>,
        /// The answer's warnings.
        warnings: Vec<String>,
    },
}

impl Answer {
    /// This answer as the Python wheel returns it (its warnings, also raised as Python
    /// warnings, are [`Answer::warnings`]).
    pub fn returned(self) -> Returned {
        if let Some(b) = &self.bands {
            let mut v = b.stats.report_value();
            v["warnings"] = self.warnings.into();
            return Returned::Value(v);
        }
        match self.python {
            PythonView::Columns => {
                let primary = self.primary;
                let t = self.sections.into_iter().find(|s| s.name == primary);
                Returned::Columns(match t.map(|s| s.content) {
                    Some(Content::Table(t)) => t,
                    _ => Table::default(),
                })
            }
            PythonView::Sections => Returned::Sections {
                sections: (self.sections.into_iter())
                    .filter_map(|s| s.python.map(|k| (k, s.content)))
                    .collect(),
                warnings: self.warnings,
            },
        }
    }
}

/// The keywords the fleet study's Monte Carlo chunk takes (its missions, batteries and
/// capacities are in the fleet file).
pub const FLEET_CHUNK_KEYWORDS: [&str; 5] = ["config", "max_cycles", "draws", "seed", "first_draw"];

impl StudyOptions {
    /// Whether only the [`FLEET_CHUNK_KEYWORDS`] are given.
    fn fleet_keywords_only(&self) -> bool {
        let StudyOptions {
            config: _,
            max_cycles: _,
            draws: _,
            seed: _,
            first_draw: _,
            speed_kmh,
            mission,
            scenario,
            battery,
            capacity_ah,
            exact,
            power_scale,
            objective,
            draw_window_kmh,
            leg_km,
            dod_max,
            dod_ref,
        } = self;
        speed_kmh.is_none()
            && mission.is_none()
            && scenario.is_none()
            && battery.is_none()
            && capacity_ah.is_none()
            && exact.is_none()
            && power_scale.is_none()
            && objective.is_none()
            && draw_window_kmh.is_none()
            && leg_km.is_none()
            && dod_max.is_none()
            && dod_ref.is_none()
    }

    /// The draws of a Monte Carlo chunk (`montecarlo_stats`): required, checked.
    ///
    /// # Errors
    /// No draws, or bad ones ([`Self::draws`]).
    pub fn chunk_draws(&self) -> Result<Draws, Error> {
        self.draws()?
            .ok_or_else(|| Error::invalid("draws", "required"))
    }

    /// The study of a Monte Carlo chunk of `study` (`lifetime`, `sweep`, `optimize` or `fleet`)
    /// with the draws `d`, resolved and checked: `None` for the fleet study, whose front end
    /// reads the fleet file (`config`).
    ///
    /// # Errors
    /// A fleet chunk given another keyword than [`FLEET_CHUNK_KEYWORDS`], or what
    /// [`Self::call`], [`crate::request::Request::resolve`] and [`Study::new`] refuse.
    pub fn chunk(&self, study: &str, d: Draws) -> Result<Option<Study>, Error> {
        if study == "fleet" {
            if !self.fleet_keywords_only() {
                return Err(Error::Usage(
                    "the fleet study takes only config (a fleet file, dict or None for the \
                     built-in example): its missions, batteries and capacities are in the fleet \
                     file"
                        .into(),
                ));
            }
            return Ok(None);
        }
        let c = self.call(study)?;
        Ok(Some(Study::new(c.request.resolve()?, c.question, Some(d))?))
    }
}

/// The serialised statistics `parts` of chunks of one run (the output of `montecarlo_stats`),
/// read and merged: the same whatever their order.
///
/// # Errors
/// No parts, a part that is not such statistics, or parts of different runs.
pub fn merge_chunks(parts: &[String]) -> Result<McStats, Error> {
    let mut it = parts.iter();
    let first = it
        .next()
        .ok_or_else(|| Error::invalid("parts", "nothing to merge"))?;
    let mut acc = McStats::from_json("parts", first)?;
    let rest: Vec<McStats> = it
        .map(|p| McStats::from_json("parts", p))
        .collect::<Result<_, _>>()?;
    for p in &rest {
        acc.merge(p)?;
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::Silent;

    fn opts(v: serde_json::Value) -> StudyOptions {
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn a_chunk_needs_draws_and_a_fleet_chunk_only_its_keywords() {
        let e = opts(serde_json::json!({})).chunk_draws().unwrap_err();
        assert_eq!(e.to_string(), "invalid draws: required");
        let d = Draws::new(2, 0);
        let o = opts(serde_json::json!({"draws": 2, "config": "fleet.toml", "seed": 3}));
        assert!(o.chunk("fleet", d).unwrap().is_none());
        let e = opts(serde_json::json!({"speed_kmh": 100}))
            .chunk("fleet", d)
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("the fleet study takes only config (a fleet file"),
            "{e}"
        );
        assert!(
            opts(serde_json::json!({"speed_kmh": 100}))
                .chunk("lifetime", d)
                .unwrap()
                .is_some()
        );
    }

    #[test]
    fn chunks_merge_in_any_order_and_nothing_is_refused() {
        let config = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/evtol-vtc6/scenario.toml"
        );
        let o = opts(serde_json::json!({ "config": config }));
        let s = o.chunk("lifetime", Draws::new(4, 1)).unwrap().unwrap();
        let n = s.nominal().unwrap();
        let part = |first| {
            let d = Draws {
                count: 2,
                seed: 1,
                first,
            };
            serde_json::to_string(&s.stats(&n, &d, &Silent).unwrap()).unwrap()
        };
        let (a, b) = (part(0), part(2));
        let ab = merge_chunks(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(ab, merge_chunks(&[b, a]).unwrap());
        assert_eq!(ab.draws, 4);
        let e = merge_chunks(&[]).unwrap_err();
        assert_eq!(e.to_string(), "invalid parts: nothing to merge");
        let e = merge_chunks(&["{".into()]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("invalid parts: not the output of montecarlo_stats")
        );
    }

    #[test]
    fn an_answer_is_returned_as_its_python_view_says() {
        let o = opts(serde_json::json!({"speed_kmh": 100}));
        let c = o.call("lifetime").unwrap();
        let a = Study::new(c.request.resolve().unwrap(), c.question, None)
            .unwrap()
            .run(&Silent)
            .unwrap();
        assert_eq!(a.python, PythonView::Columns);
        let rows = a.primary_table().unwrap().len();
        let Returned::Columns(t) = a.returned() else {
            panic!("not columns")
        };
        assert_eq!(t.len(), rows);
        let o = opts(serde_json::json!({"mission": {"kind": "fixed-leg", "leg_km": 50}}));
        let c = o.call("optimize").unwrap();
        let a = Study::new(c.request.resolve().unwrap(), c.question, None)
            .unwrap()
            .run(&Silent)
            .unwrap();
        let warnings = a.warnings.clone();
        let Returned::Sections {
            sections,
            warnings: w,
        } = a.returned()
        else {
            panic!("not sections")
        };
        assert_eq!(w, warnings);
        assert!(sections.iter().any(|(k, _)| *k == "best"), "{sections:?}");
    }
}
