//! The options of one fit call as values: what a front end's keywords (the Python wheel's
//! `fade_fit` keyword arguments, or any serde map with the same keys) ask, deserialised into
//! [`FadeFitOptions`] and turned by [`FadeFitOptions::call`] into the library's
//! [`FadeFitRequest`] and the pooled fit's cell column and covariates, every default and
//! "applies only to" rule stated once, in the library's one-line wordings (Python's keywords:
//! [`Spelling::Keywords`]).
//!
//! As in [`crate::options`], deserialisation fails only on a value of the wrong *type*
//! (`invalid type: …, expected …`, a front end's `TypeError`); [`FadeFitOptions::call`] refuses
//! a bad value naming the argument, the value and what is accepted.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;
use serde::de::value::SeqAccessDeserializer;
use serde::de::{self, MapAccess, SeqAccess};

use crate::Error;
use crate::charge_fit::ChargeFitRequest;
use crate::fade_fit::{CovariateColumn, FadeFitRequest, Spelling};
use crate::options::{Flag, Number, Text, any_visitor, range_map, strings};

/// A file: a path as text (a front end gives an `os.PathLike` as its path).
#[derive(Debug, Clone, PartialEq)]
pub struct PathArg(pub PathBuf);

any_visitor!(PathArg, "a str or an os.PathLike", {
    fn visit_str<E: de::Error>(self, v: &str) -> Result<PathArg, E> {
        Ok(PathArg(v.into()))
    }
});

/// Numbers as given: one, a sequence, or a tuple (`{"range": [...]}`); their count is checked by
/// the call that reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct Numbers(pub Vec<Number>);

any_visitor!(Numbers, "a number or a sequence of numbers", {
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Numbers, E> {
        Ok(Numbers(vec![Number(v)]))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Numbers, E> {
        self.visit_f64(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Numbers, E> {
        self.visit_f64(v as f64)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Numbers, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(s)).map(Numbers)
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Numbers, A::Error> {
        range_map(map).map(Numbers)
    }
});

impl Numbers {
    /// The pair `(lo, hi)` named `field`.
    ///
    /// # Errors
    /// Not 2 values.
    pub fn pair(&self, field: &str) -> Result<[f64; 2], Error> {
        match self.0[..] {
            [Number(lo), Number(hi)] => Ok([lo, hi]),
            _ => Err(Error::invalid(
                field,
                format!(
                    "expected a pair (lo, hi) of numbers, got {} values",
                    self.0.len()
                ),
            )),
        }
    }
}

/// Column names: a sequence of str (a list or a tuple).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Columns(pub Vec<String>);

any_visitor!(Columns, "a sequence of str", {
    fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Columns, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(s)).map(|v| Columns(strings(v)))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Columns, A::Error> {
        range_map(map).map(|v| Columns(strings(v)))
    }
});

/// The options of one `fade fit` call; `None` when not given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FadeFitOptions {
    /// Capacity checks (CSV).
    pub capacity: Option<PathArg>,
    /// Resistance measurements (CSV).
    pub resistance: Option<PathArg>,
    /// Column of the flight count (default [`FadeFitRequest::default`]'s).
    pub x: Option<Text>,
    /// Column of the capacity, Ah (or of the resistance, Ω, with `resistance` alone).
    pub y: Option<Text>,
    /// Column of the resistance, Ω.
    pub resistance_y: Option<Text>,
    /// End-of-life threshold on SOH, a fraction (default 0.8).
    pub eol_soh: Option<Number>,
    /// Per-flight stress of the data.
    pub stress: Option<Number>,
    /// C-rate range `(lo, hi)` of the data's flights, 1/h.
    pub c_rate: Option<Numbers>,
    /// DOD range `(lo, hi)` of the data's flights, fractions.
    pub dod: Option<Numbers>,
    /// `"json"` (default) or `"toml"` (the fitted `[[fade]]` block).
    pub format: Option<Text>,
    /// The pooled model across the cells of the capacity file.
    pub pooled: Option<Flag>,
    /// The cell column of a pooled fit (default `cell`).
    pub cell_col: Option<Text>,
    /// Per-cell covariate columns of a pooled fit.
    pub covariates: Option<Columns>,
    /// The covariates' reference values (default: the cells' means).
    pub covariate_at: Option<BTreeMap<String, Number>>,
}

/// The pooled fit a `fade fit` call asks.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledFit {
    /// The cell column.
    pub cell_col: String,
    /// The per-cell covariates.
    pub covariates: Vec<CovariateColumn>,
}

/// The fit a `fade fit` call asks.
#[derive(Debug, Clone, PartialEq)]
pub struct FadeFitCall {
    /// The request (its errors in Python's keywords).
    pub request: FadeFitRequest,
    /// The answer as the `[[fade]]` block (`format="toml"`) rather than the JSON document.
    pub toml: bool,
    /// A pooled fit across cells ([`crate::fade_fit::fit_pooled_file_with`]), else `None`
    /// ([`crate::fade_fit::fit`]).
    pub pooled: Option<PooledFit>,
}

/// `true` for `"toml"`, `false` for `"json"` (or none).
///
/// # Errors
/// Another format, named.
pub fn toml_format(format: Option<&str>) -> Result<bool, Error> {
    match format {
        None | Some("json") => Ok(false),
        Some("toml") => Ok(true),
        Some(other) => Err(Error::invalid(
            format!("format \"{other}\""),
            "expected one of json, toml",
        )),
    }
}

impl FadeFitOptions {
    /// The fit this call asks, its arguments checked.
    ///
    /// # Errors
    /// A bad format, a range that is not a pair, covariates or a cell column without `pooled`,
    /// a bad covariate reference, named.
    pub fn call(&self) -> Result<FadeFitCall, Error> {
        let toml = toml_format(self.format.as_ref().map(|t| t.0.as_str()))?;
        let text = |t: &Option<Text>| t.as_ref().map(|t| t.0.clone());
        let pair = |v: &Option<Numbers>, f: &str| v.as_ref().map(|v| v.pair(f)).transpose();
        let defaults = FadeFitRequest::default();
        let request = FadeFitRequest {
            capacity: self.capacity.as_ref().map(|p| p.0.clone()),
            resistance: self.resistance.as_ref().map(|p| p.0.clone()),
            x: text(&self.x).unwrap_or(defaults.x),
            y: text(&self.y),
            resistance_y: text(&self.resistance_y),
            eol_soh: self.eol_soh.map_or(defaults.eol_soh, |n| n.0),
            stress: self.stress.map(|n| n.0),
            c_rate: pair(&self.c_rate, "c_rate")?,
            dod: pair(&self.dod, "dod")?,
            spelling: Spelling::Keywords,
        };
        let pooled = self.pooled.is_some_and(|f| f.0);
        let names = self.covariates.clone().unwrap_or_default().0;
        let at: Vec<(String, f64)> = (self.covariate_at.iter().flatten())
            .map(|(k, v)| (k.clone(), v.0))
            .collect();
        if !pooled && (!names.is_empty() || !at.is_empty()) {
            return Err(Error::invalid(
                "covariates",
                "per-cell covariates are of a pooled fit, give pooled=True too",
            ));
        }
        let covariates = CovariateColumn::from_names(&names, &at, request.spelling)?;
        let cell_col = text(&self.cell_col);
        if !pooled && cell_col.is_some() {
            return Err(Error::invalid(
                "cell_col",
                "it names the cell column of a pooled fit, give pooled=True too",
            ));
        }
        let pooled = pooled.then(|| PooledFit {
            cell_col: cell_col.unwrap_or_else(|| "cell".to_string()),
            covariates,
        });
        Ok(FadeFitCall {
            request,
            toml,
            pooled,
        })
    }
}

/// A fit's JSON document without the CLI's `schema_version` and `command` (what the Python
/// wheel returns): `inputs`, the answer's sections in order, `warnings`.
pub fn fit_document(
    inputs: serde_json::Value,
    sections: Vec<(&str, serde_json::Value)>,
    warnings: &[String],
) -> serde_json::Value {
    let mut doc = serde_json::Map::new();
    doc.insert("inputs".into(), inputs);
    for (k, v) in sections {
        doc.insert(k.into(), v);
    }
    doc.insert("warnings".into(), warnings.into());
    serde_json::Value::Object(doc)
}

/// The options of one `charge fit` call; `None` when not given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargeFitOptions {
    /// Timed CC-CV charges of one cell (CSV).
    pub records: Option<PathArg>,
    /// The cell the records charged (a cell file of `discharge fit`).
    pub cell: Option<PathArg>,
    /// Capacity checks of cells charged at different rates (CSV).
    pub cells: Option<PathArg>,
    /// The charge voltage to which the cell's capacity was measured, V (default 4.2).
    pub full_voltage_v: Option<Number>,
    /// The 1C current of the cell, A (default: its capacity in Ah, per hour).
    pub one_c_a: Option<Number>,
    /// The reference charge rate of the exponent, C (default 1).
    pub c_ref: Option<Number>,
    /// `"json"` (default) or `"toml"` (the scenario-file line).
    pub format: Option<Text>,
}

/// The fit a `charge fit` call asks.
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeFitCall {
    /// The request (its errors in Python's keywords), checked by [`crate::charge_fit::fit`].
    pub request: ChargeFitRequest,
    /// The answer as the scenario-file line (`format="toml"`) rather than the JSON document.
    pub toml: bool,
}

impl ChargeFitOptions {
    /// The fit this call asks, its format checked (the files and values are checked by the
    /// fit, naming the keyword).
    ///
    /// # Errors
    /// A bad format, named.
    pub fn call(&self) -> Result<ChargeFitCall, Error> {
        let toml = toml_format(self.format.as_ref().map(|t| t.0.as_str()))?;
        let path = |p: &Option<PathArg>| p.as_ref().map(|p| p.0.clone());
        let d = ChargeFitRequest::default();
        let request = ChargeFitRequest {
            records: path(&self.records),
            cell: path(&self.cell),
            cells: path(&self.cells),
            full_voltage_v: self.full_voltage_v.map_or(d.full_voltage_v, |n| n.0),
            one_c_a: self.one_c_a.map(|n| n.0),
            c_ref: self.c_ref.map_or(d.c_ref, |n| n.0),
            spelling: Spelling::Keywords,
        };
        Ok(ChargeFitCall { request, toml })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(json: &str) -> Result<FadeFitOptions, serde_json::Error> {
        serde_json::from_str(json)
    }

    #[test]
    fn defaults_are_the_requests() {
        let c = opts(r#"{"capacity": "a.csv"}"#).unwrap().call().unwrap();
        let d = FadeFitRequest::default();
        assert_eq!(c.request.capacity, Some(PathBuf::from("a.csv")));
        assert_eq!((c.request.x, c.request.eol_soh), (d.x, d.eol_soh));
        assert_eq!(c.request.spelling, Spelling::Keywords);
        assert!(!c.toml && c.pooled.is_none());
    }

    #[test]
    fn ranges_are_pairs_from_a_list_or_a_tuple() {
        let c = opts(r#"{"c_rate": [1, 2], "dod": {"range": [0.2, 0.8]}}"#)
            .unwrap()
            .call()
            .unwrap();
        assert_eq!(c.request.c_rate, Some([1.0, 2.0]));
        assert_eq!(c.request.dod, Some([0.2, 0.8]));
        let e = opts(r#"{"c_rate": {"range": [1, 2, 3]}}"#)
            .unwrap()
            .call()
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid c_rate: expected a pair (lo, hi) of numbers, got 3 values"
        );
        let e = opts(r#"{"dod": 0.5}"#).unwrap().call().unwrap_err();
        assert!(e.to_string().contains("got 1 values"), "{e}");
    }

    #[test]
    fn format_and_pooled_rules_are_refused_in_words() {
        let e = opts(r#"{"format": "csv"}"#).unwrap().call().unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid format \"csv\": expected one of json, toml"
        );
        assert!(opts(r#"{"format": "toml"}"#).unwrap().call().unwrap().toml);
        let e = opts(r#"{"covariates": ["load_a"]}"#)
            .unwrap()
            .call()
            .unwrap_err();
        assert!(e.to_string().ends_with("give pooled=True too"), "{e}");
        let e = opts(r#"{"cell_col": "pack"}"#).unwrap().call().unwrap_err();
        assert!(e.to_string().starts_with("invalid cell_col: "), "{e}");
        let e = opts(r#"{"pooled": true, "covariates": ["a"], "covariate_at": {"b": 1}}"#)
            .unwrap()
            .call()
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("covariate_at: b is not one of covariates"),
            "{e}"
        );
        let c = opts(r#"{"pooled": true, "covariates": ["a"], "covariate_at": {"a": 14}}"#)
            .unwrap()
            .call()
            .unwrap();
        let p = c.pooled.unwrap();
        assert_eq!(p.cell_col, "cell");
        assert_eq!(p.covariates.len(), 1);
    }

    #[test]
    fn wrong_types_and_unknown_keys_fail_to_deserialise() {
        let e = opts(r#"{"capacity": 3}"#).unwrap_err().to_string();
        assert!(e.contains("expected a str or an os.PathLike"), "{e}");
        let e = opts(r#"{"pooled": 1}"#).unwrap_err().to_string();
        assert!(e.contains("expected a bool"), "{e}");
        let e = opts(r#"{"eol": 0.8}"#).unwrap_err().to_string();
        assert!(e.starts_with("unknown field `eol`"), "{e}");
    }

    #[test]
    fn a_charge_call_reads_keywords_with_the_requests_defaults() {
        let c: ChargeFitOptions =
            serde_json::from_str(r#"{"cells": "c.csv", "format": "toml"}"#).unwrap();
        let c = c.call().unwrap();
        let d = ChargeFitRequest::default();
        assert!(c.toml);
        assert_eq!(c.request.cells, Some(PathBuf::from("c.csv")));
        assert_eq!(
            (c.request.full_voltage_v, c.request.c_ref),
            (d.full_voltage_v, d.c_ref)
        );
        assert_eq!(c.request.spelling, Spelling::Keywords);
        let e: ChargeFitOptions = serde_json::from_str(r#"{"format": "csv"}"#).unwrap();
        assert_eq!(
            e.call().unwrap_err().to_string(),
            "invalid format \"csv\": expected one of json, toml"
        );
        let e = serde_json::from_str::<ChargeFitOptions>(r#"{"cells": 1}"#).unwrap_err();
        assert!(
            e.to_string().contains("expected a str or an os.PathLike"),
            "{e}"
        );
    }
}
