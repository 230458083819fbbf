//! `eaplan fade fit`: capacity-fade laws fitted to capacity checks (issue 11 §3).
//!
//! Reads a CSV of capacity checks (flights or cycles, capacity in Ah; columns by `--x`/`--y`),
//! fits the linear, √n, √n + exponential-knee and power (`n^z`) laws with `ea_fit::fade`, and
//! prints for each its parameters with standard errors, RMSE, AIC and BIC, the chosen law
//! (lowest BIC) and the flights to `--eol` with a P10–P90 band from the parameter covariance.
//! `--format toml` prints a `[[fade]]` block for a scenario file. `--resistance FILE.csv` fits
//! the resistance-growth laws (`linear`, `sqrt`, `power`: `R0 (1 + α g(n))`, `g = n, √n, n^z`) to resistance measurements
//! versus flights the same way (columns `--x`/`--resistance-y`, or `--y` when no capacity file
//! is given), and the TOML gains the block's `resistance = { law, alpha(, z) }` line. Warnings go to
//! stderr (and into the JSON `warnings`), never to stdout; every error is exit 2 with one line.

use std::path::PathBuf;

use ea_fit::fade::{
    CapacityLaw, FadeFit, FadeFitOptions, LawFit, ResistanceFit, ResistanceGrowth,
    ResistanceLawFit, fit_capacity, fit_resistance,
};
use ea_io::capacity::{
    DEFAULT_RESISTANCE_Y, DEFAULT_X, DEFAULT_Y, load_capacity_checks_file,
    load_resistance_checks_file,
};
use serde::Serialize;
use serde_json::{Map, Value, json};

use crate::error::CliError;
use crate::output;

/// Arguments of `eaplan fade`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

/// The fade subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Fit capacity-fade laws to capacity checks versus flights; predict flights to end of life.
    Fit(FitArgs),
}

/// Output of `fade fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FadeFormat {
    /// A human summary.
    Table,
    /// JSON: `laws`, `chosen`, `prediction`, `envelope`, `warnings`.
    Json,
    /// A `[[fade]]` block of the chosen law for a scenario file (`--config`).
    Toml,
}

/// Arguments of `eaplan fade fit`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("data").required(true).multiple(true).args(["capacity", "resistance"])))]
pub struct FitArgs {
    /// Capacity checks (CSV): one row per check, flights and capacity columns.
    #[arg(long, value_name = "FILE.csv")]
    pub capacity: Option<PathBuf>,
    /// Resistance measurements (CSV), e.g. DCIR pulses: flights and resistance (Ω) columns.
    #[arg(long, value_name = "FILE.csv")]
    pub resistance: Option<PathBuf>,
    /// Column of the flight (or cycle) count before each check (both files).
    #[arg(long, default_value = DEFAULT_X, value_name = "COLUMN")]
    pub x: String,
    /// Column of the measured capacity, Ah [default: rpt_capacity_ah]; with `--resistance`
    /// alone, the resistance column, Ω.
    #[arg(long, value_name = "COLUMN")]
    pub y: Option<String>,
    /// Column of the measured resistance, Ω, in the `--resistance` file
    /// [default: `--y` when no capacity file is given, else dcir_60pct_30s_ohm].
    #[arg(long, value_name = "COLUMN")]
    pub resistance_y: Option<String>,
    /// End-of-life threshold on SOH = Q/Q0, a fraction in (0, 1).
    #[arg(
        long,
        default_value_t = 0.8,
        allow_hyphen_values = true,
        value_name = "SOH"
    )]
    pub eol: f64,
    /// Per-flight stress of the data (C-rate factor × DOD ratio): α is also reported at unit
    /// stress, so the law transfers to other missions.
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    pub stress: Option<f64>,
    /// C-rate range of the flights behind the data, `LO..HI` (1/h), recorded in the block's
    /// validity envelope: studies flown outside it warn.
    #[arg(long, value_parser = range_arg, value_name = "LO..HI")]
    pub c_rate: Option<[f64; 2]>,
    /// Depth-of-discharge range of the flights behind the data, `LO..HI` (fractions in
    /// [0, 1]), recorded in the block's validity envelope.
    #[arg(long, value_parser = range_arg, value_name = "LO..HI")]
    pub dod: Option<[f64; 2]>,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: FadeFormat,
}

/// Parses `LO..HI`: two finite numbers, `0 <= LO <= HI`.
fn range_arg(s: &str) -> Result<[f64; 2], String> {
    let (lo, hi) = s
        .split_once("..")
        .ok_or_else(|| format!("{s:?}: expected LO..HI, e.g. 0.5..2"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("{t:?} in {s:?} is not a number: expected LO..HI, e.g. 0.5..2"))
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
        return Err(format!("{s:?}: expected finite LO..HI with 0 <= LO <= HI"));
    }
    Ok([lo, hi])
}

/// The validity envelope of the block: the flights both fits saw, and the given C-rate and
/// DOD ranges.
fn envelope(
    f: Option<&FadeFit>,
    r: Option<&ResistanceFit>,
    a: &FitArgs,
) -> ea_model::params::Envelope {
    let flights = match (f.map(|f| f.flights_range), r.map(|r| r.flights_range)) {
        (Some(c), Some(r)) => Some([c[0].max(r[0]), c[1].min(r[1])]),
        (c, r) => c.or(r),
    };
    ea_model::params::Envelope {
        flights,
        c_rate: a.c_rate,
        dod: a.dod,
    }
}

fn range_toml(v: [f64; 2]) -> String {
    format!("[{:?}, {:?}]", v[0], v[1])
}

/// Runs `eaplan fade …`.
pub fn run(a: &Args) -> Result<String, CliError> {
    match &a.command {
        Command::Fit(f) => fit(f),
    }
}

fn params_map(l: &LawFit, values: &[f64]) -> Map<String, Value> {
    l.law
        .param_names()
        .iter()
        .zip(values)
        .map(|(k, v)| ((*k).to_string(), json!(v)))
        .collect()
}

fn law_json(l: &LawFit) -> Value {
    let mut m = Map::new();
    m.insert("law".into(), json!(l.law.name()));
    m.insert("params".into(), Value::Object(params_map(l, &l.params)));
    m.insert(
        "stderr".into(),
        Value::Object(
            l.std_errors
                .as_deref()
                .map_or_else(Map::new, |s| params_map(l, s)),
        ),
    );
    m.insert("rmse".into(), json!(l.rmse_ah));
    m.insert("aic".into(), json!(l.aic));
    m.insert("bic".into(), json!(l.bic));
    m.insert("rank".into(), json!(l.rank));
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

#[derive(Serialize)]
struct LawRow {
    law: &'static str,
    chosen: &'static str,
    params: String,
    stderr: String,
    rmse_mah: f64,
    aic: f64,
    bic: f64,
}

fn fmt_params(l: &LawFit, v: &[f64]) -> String {
    l.law
        .param_names()
        .iter()
        .zip(v)
        .map(|(k, x)| format!("{k}={x:.5e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn flights(v: Option<f64>) -> String {
    v.map_or_else(
        || format!("beyond {:e}", ea_fit::fade::MAX_FLIGHTS),
        |n| format!("{n:.0}"),
    )
}

/// The `[[fade]]` block: the chosen law when a scenario can hold it (linear, sqrt, sqrt-exp),
/// else the best of those; then the resistance line when a resistance fit was made.
fn toml_block(
    f: Option<(&FadeFit, &std::path::Path)>,
    r: Option<(&ResistanceFit, &std::path::Path)>,
    a: &FitArgs,
) -> Result<String, CliError> {
    let mut s = String::new();
    if let Some((f, path)) = f {
        s.push_str(&capacity_toml(f, path, a)?);
        let e = envelope(Some(f), r.map(|(r, _)| r), a);
        let mut parts = Vec::new();
        for (k, v) in [("flights", e.flights), ("c_rate", e.c_rate), ("dod", e.dod)] {
            if let Some(v) = v {
                parts.push(format!("{k} = {}", range_toml(v)));
            }
        }
        s.push_str(&format!("envelope = {{ {} }}\n", parts.join(", ")));
        if a.c_rate.is_none() || a.dod.is_none() {
            s.push_str(
                "# give --c-rate LO..HI and --dod LO..HI to record the data's C-rate and DOD ranges too\n",
            );
        }
    }
    if let Some((r, path)) = r {
        let l = &r.laws[r.chosen];
        let alpha = a.stress.map_or(l.params[1], |st| l.params[1] / st);
        s.push_str(&format!(
            "# eaplan fade fit --resistance {}: {} measurements, flights {} to {}; law {} (lowest BIC of {})\n",
            path.display(),
            r.points,
            r.flights_range[0],
            r.flights_range[1],
            l.law.name(),
            r.laws.len()
        ));
        s.push_str(&format!(
            "# R0 = {:.6e} ohm (the cell's resistance_ohm), RMSE {:.3e} ohm; alpha {}\n",
            l.params[0],
            l.rmse_ohm,
            match a.stress {
                Some(st) => format!("at unit stress (the data's stress {st} divided out)"),
                None => "at the data's own stress".to_string(),
            }
        ));
        if f.is_none() {
            s.push_str("# a line of a [[fade]] block:\n");
        }
        // The power law's exponent is not a stress-scaled coefficient: it transfers as is.
        let z = match l.law {
            ResistanceGrowth::Power => format!(", z = {:?}", l.params[2]),
            _ => String::new(),
        };
        s.push_str(&format!(
            "resistance = {{ law = \"{}\", alpha = {:?}{z} }}\n",
            l.law.name(),
            alpha
        ));
    }
    if let Some((f, _)) = f {
        s.push_str(&covariance_toml(f, a));
    }
    if s.contains("NaN") || s.contains("inf") {
        return Err(CliError::internal("a fitted parameter is not finite"));
    }
    Ok(s)
}

/// The `[fade.uncertainty]` sub-table of a capacity fit: the covariance of the scenario's
/// parameters (Q0 left out), alphas at the same scale as the block, for Monte Carlo draws
/// (`--draws`). Written last: a sub-table ends the `[[fade]]` block's own keys.
fn covariance_toml(f: &FadeFit, a: &FitArgs) -> String {
    let Some(pick) = expressible_pick(f) else {
        return String::new();
    };
    let mut s = String::new();
    if let Some(cov) = &pick.covariance {
        // The covariance of the scenario's parameters (Q0 left out), alphas at the same scale
        // as above, for Monte Carlo draws (`--draws`).
        let idx: &[usize] = if pick.law == CapacityLaw::SqrtExp {
            &[1, 2, 3]
        } else {
            &[1]
        };
        let scale = |i: usize| match a.stress {
            Some(st) if i == 1 || i == 2 => 1.0 / st,
            _ => 1.0,
        };
        let rows: Vec<String> = idx
            .iter()
            .map(|&i| {
                let r: Vec<String> = idx
                    .iter()
                    .map(|&j| format!("{:?}", cov[(i, j)] * scale(i) * scale(j)))
                    .collect();
                format!("[{}]", r.join(", "))
            })
            .collect();
        let over: Vec<&str> = idx.iter().map(|&i| pick.law.param_names()[i]).collect();
        s.push_str(&format!(
            "[fade.uncertainty]\n# the fit's covariance over {}: draws are jointly normal\n\
             covariance = [{}]\n",
            over.join(", "),
            rows.join(", ")
        ));
    }
    s
}

/// The law a scenario file can hold: the chosen one, or the best full-rank other when the
/// chosen law (the power law) has no `[[fade]]` form.
fn expressible_pick(f: &FadeFit) -> Option<&LawFit> {
    let expressible = |l: &LawFit| l.law != CapacityLaw::Power;
    let chosen = &f.laws[f.chosen];
    if expressible(chosen) {
        Some(chosen)
    } else {
        f.laws.iter().filter(|l| expressible(l)).min_by(|x, y| {
            (x.std_errors.is_none(), x.bic)
                .partial_cmp(&(y.std_errors.is_none(), y.bic))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    }
}

fn capacity_toml(f: &FadeFit, path: &std::path::Path, a: &FitArgs) -> Result<String, CliError> {
    let pick = expressible_pick(f)
        .ok_or_else(|| CliError::usage("no law a scenario file can hold could be fitted"))?;
    let alpha_at = |i: usize| -> f64 {
        match a.stress {
            Some(s) => pick.params[i] / s,
            None => pick.params[i],
        }
    };
    let mut s = format!(
        "# eaplan fade fit --capacity {}: {} capacity checks, flights {} to {}\n",
        path.display(),
        f.points,
        f.flights_range[0],
        f.flights_range[1]
    );
    let chosen = &f.laws[f.chosen];
    if chosen.law == CapacityLaw::Power {
        s.push_str(&format!(
            "# the chosen law ({}) has no scenario form yet: the best of linear/sqrt/sqrt-exp follows\n",
            chosen.law.name()
        ));
    }
    s.push_str(
        match a.stress {
            Some(st) => format!("# alpha at unit stress (the data's stress {st} divided out)\n"),
            None => {
                "# alpha at the data's own stress (give --stress to report it at unit stress)\n"
                    .to_string()
            }
        }
        .as_str(),
    );
    s.push_str(&format!(
        "# Q0 = {:.6} Ah, RMSE {:.3} mAh; valid for flights {} to {}\n",
        pick.params[0],
        pick.rmse_ah * 1000.0,
        f.flights_range[0],
        f.flights_range[1]
    ));
    s.push_str("[[fade]]\n");
    s.push_str(&format!("name = \"fitted-{}\"\n", pick.law.name()));
    s.push_str(&format!("law = \"{}\"\n", pick.law.name()));
    s.push_str(&format!("alpha = {:?}\n", alpha_at(1)));
    if pick.law == CapacityLaw::SqrtExp {
        s.push_str(&format!("alpha_exp = {:?}\n", alpha_at(2)));
        s.push_str(&format!("beta = {:?}\n", pick.params[3]));
    }
    if s.contains("NaN") || s.contains("inf") {
        return Err(CliError::internal("a fitted parameter is not finite"));
    }
    Ok(s)
}

fn resistance_law_json(l: &ResistanceLawFit) -> Value {
    let names = l.law.param_names();
    let map = |v: &[f64]| -> Map<String, Value> {
        names
            .iter()
            .zip(v)
            .map(|(k, v)| ((*k).to_string(), json!(v)))
            .collect()
    };
    let mut m = Map::new();
    m.insert("law".into(), json!(l.law.name()));
    m.insert("params".into(), Value::Object(map(&l.params)));
    m.insert(
        "stderr".into(),
        Value::Object(l.std_errors.as_deref().map_or_else(Map::new, map)),
    );
    m.insert("rmse".into(), json!(l.rmse_ohm));
    m.insert("aic".into(), json!(l.aic));
    m.insert("bic".into(), json!(l.bic));
    m.insert("rank".into(), json!(l.rank));
    if let Some(u) = l.alpha_unit_stress {
        m.insert("params_unit_stress".into(), json!({ "alpha": u }));
    }
    Value::Object(m)
}

#[derive(Serialize)]
struct ResistanceRow {
    law: &'static str,
    chosen: &'static str,
    r0_ohm: f64,
    /// In scientific notation: a power law's α is many decades below a linear law's.
    alpha: String,
    /// The power law's exponent (empty for the others).
    z: String,
    stderr: String,
    rmse_mohm: f64,
    aic: f64,
    bic: f64,
}

fn resistance_table(r: &ResistanceFit) -> Result<String, CliError> {
    let l = &r.laws[r.chosen];
    let rows: Vec<ResistanceRow> = r
        .laws
        .iter()
        .enumerate()
        .map(|(k, l)| ResistanceRow {
            law: l.law.name(),
            chosen: if k == r.chosen { "*" } else { "" },
            r0_ohm: l.params[0],
            alpha: format!("{:.4e}", l.params[1]),
            z: l.params
                .get(2)
                .map_or_else(String::new, |z| format!("{z:.3}")),
            stderr: l.std_errors.as_deref().map_or_else(
                || "undetermined".into(),
                |s| {
                    let names = l.law.param_names();
                    names
                        .iter()
                        .zip(s)
                        .map(|(n, v)| format!("{n}={v:.3e}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                },
            ),
            rmse_mohm: l.rmse_ohm * 1000.0,
            aic: l.aic,
            bic: l.bic,
        })
        .collect();
    let mut s = format!(
        "Resistance law {} (lowest BIC of {} laws, {} measurements over flights {} to {}): R0 {:.4e} ohm, x{:.3} after {} flights.\n\n",
        l.law.name(),
        r.laws.len(),
        r.points,
        r.flights_range[0],
        r.flights_range[1],
        l.params[0],
        l.law.factor(&l.params, r.flights_range[1]),
        r.flights_range[1]
    );
    s.push_str(&output::table(&rows)?);
    Ok(s)
}

fn validate_options(a: &FitArgs) -> Result<(), CliError> {
    if !(a.eol.is_finite() && a.eol > 0.0 && a.eol < 1.0) {
        return Err(CliError::usage(format!(
            "invalid --eol {}: expected a fraction of the first capacity in (0, 1), e.g. 0.8",
            ea_model::error::number(a.eol)
        )));
    }
    if let Some(s) = a.stress
        && !(s.is_finite() && s > 0.0 && s <= 1e3)
    {
        return Err(CliError::usage(format!(
            "invalid --stress {}: expected a number in (0, 1000]",
            ea_model::error::number(s)
        )));
    }
    if let Some([lo, hi]) = a.dod
        && hi > 1.0
    {
        return Err(CliError::usage(format!(
            "invalid --dod {}..{}: a depth of discharge is a fraction in [0, 1]",
            ea_model::error::number(lo),
            ea_model::error::number(hi)
        )));
    }
    Ok(())
}

fn fit(a: &FitArgs) -> Result<String, CliError> {
    validate_options(a)?;
    let cap_y = a.y.clone().unwrap_or_else(|| DEFAULT_Y.to_string());
    let res_y = match (&a.resistance_y, &a.capacity, &a.y) {
        (Some(y), _, _) => y.clone(),
        (None, None, Some(y)) => y.clone(),
        _ => DEFAULT_RESISTANCE_Y.to_string(),
    };
    let cap = match &a.capacity {
        Some(path) => {
            let data = load_capacity_checks_file(path, &a.x, &cap_y)
                .map_err(|e| CliError::usage(e.to_string()))?;
            let options = FadeFitOptions {
                eol_soh: a.eol,
                stress: a.stress,
                ..FadeFitOptions::default()
            };
            let f = fit_capacity(&data.flights, &data.capacity_ah, &options)
                .map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
            Some((f, path.as_path()))
        }
        None => None,
    };
    let res = match &a.resistance {
        Some(path) => {
            let data = load_resistance_checks_file(path, &a.x, &res_y)
                .map_err(|e| CliError::usage(e.to_string()))?;
            let r = fit_resistance(&data.flights, &data.resistance_ohm, a.stress)
                .map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
            Some((r, path.as_path()))
        }
        None => None,
    };
    // Recorded before rendering: on stderr and in the JSON `warnings` when the command succeeds.
    for w in cap.iter().flat_map(|(f, _)| &f.warnings) {
        output::warn(w.clone());
    }
    for w in res.iter().flat_map(|(r, _)| &r.warnings) {
        output::warn(w.clone());
    }
    let out = match a.format {
        FadeFormat::Json => {
            let mut inputs = json!({ "x": a.x, "eol_soh": a.eol });
            let mut fields = Vec::new();
            if let Some((f, path)) = &cap {
                inputs["capacity"] = json!(path.display().to_string());
                inputs["y"] = json!(cap_y);
                let mut pred = Map::new();
                pred.insert("eol_soh".into(), json!(f.prediction.eol_soh));
                for (k, v) in [
                    ("flights_p10", f.prediction.flights_p10),
                    ("flights_p50", f.prediction.flights_p50),
                    ("flights_p90", f.prediction.flights_p90),
                ] {
                    if let Some(v) = v {
                        pred.insert(k.into(), json!(v));
                    }
                }
                fields.push(("laws", Value::Array(f.laws.iter().map(law_json).collect())));
                fields.push(("chosen", json!(f.laws[f.chosen].law.name())));
                fields.push(("prediction", Value::Object(pred)));
                let e = envelope(Some(f), res.as_ref().map(|(r, _)| r), a);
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
            if let Some((r, path)) = &res {
                inputs["resistance"] = json!(path.display().to_string());
                inputs["resistance_y"] = json!(res_y);
                fields.push((
                    "resistance",
                    json!({
                        "laws": r.laws.iter().map(resistance_law_json).collect::<Vec<_>>(),
                        "chosen": r.laws[r.chosen].law.name(),
                        "envelope": {
                            "flights_from": r.flights_range[0],
                            "flights_to": r.flights_range[1],
                            "points": r.points,
                        },
                    }),
                ));
            }
            if let Some(s) = a.stress {
                inputs["stress"] = json!(s);
            }
            output::json_document("fade fit", inputs, fields)?
        }
        FadeFormat::Table => {
            let mut s = String::new();
            if let Some((f, _)) = &cap {
                s.push_str(&capacity_table(f)?);
            }
            if let Some((r, _)) = &res {
                if !s.is_empty() {
                    s.push('\n');
                }
                s.push_str(&resistance_table(r)?);
            }
            s
        }
        FadeFormat::Toml => toml_block(
            cap.as_ref().map(|(f, p)| (f, *p)),
            res.as_ref().map(|(r, p)| (r, *p)),
            a,
        )?,
    };
    Ok(out)
}

fn capacity_table(f: &FadeFit) -> Result<String, CliError> {
    let chosen = &f.laws[f.chosen];
    let rows: Vec<LawRow> = f
        .laws
        .iter()
        .enumerate()
        .map(|(k, l)| LawRow {
            law: l.law.name(),
            chosen: if k == f.chosen { "*" } else { "" },
            params: fmt_params(l, &l.params),
            stderr: l
                .std_errors
                .as_deref()
                .map_or_else(|| "undetermined".into(), |s| fmt_params(l, s)),
            rmse_mah: l.rmse_ah * 1000.0,
            aic: l.aic,
            bic: l.bic,
        })
        .collect();
    let mut s = format!(
        "Capacity law {} (lowest BIC of {} laws, {} checks over flights {} to {}): SOH {} after {} flights (P10 {}, P90 {}).\n\n",
        chosen.law.name(),
        f.laws.len(),
        f.points,
        f.flights_range[0],
        f.flights_range[1],
        f.prediction.eol_soh,
        flights(f.prediction.flights_p50),
        flights(f.prediction.flights_p10),
        flights(f.prediction.flights_p90),
    );
    s.push_str(&output::table(&rows)?);
    Ok(s)
}
