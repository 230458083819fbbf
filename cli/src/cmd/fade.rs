//! `eaplan fade fit`: capacity-fade laws fitted to capacity checks (issue 11 §3).
//!
//! Reads a CSV of capacity checks (flights or cycles, capacity in Ah; columns by `--x`/`--y`),
//! fits the linear, √n, √n + exponential-knee and power (`n^z`) laws with `ea_fit::fade`, and
//! prints for each its parameters with standard errors, RMSE, AIC and BIC, the chosen law
//! (lowest BIC) and the flights to `--eol` with a P10–P90 band from the parameter covariance.
//! `--format toml` prints a `[[fade]]` block for a scenario file. Warnings go to stderr (and
//! into the JSON `warnings`), never to stdout; every error is exit 2 with one line.

use std::path::PathBuf;

use ea_fit::fade::{CapacityLaw, FadeFit, FadeFitOptions, LawFit, fit_capacity};
use ea_io::capacity::{DEFAULT_X, DEFAULT_Y, load_capacity_checks_file};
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
pub struct FitArgs {
    /// Capacity checks (CSV): one row per check, flights and capacity columns.
    #[arg(long, value_name = "FILE.csv")]
    pub capacity: PathBuf,
    /// Column of the flight (or cycle) count before each check.
    #[arg(long, default_value = DEFAULT_X, value_name = "COLUMN")]
    pub x: String,
    /// Column of the measured capacity, Ah.
    #[arg(long, default_value = DEFAULT_Y, value_name = "COLUMN")]
    pub y: String,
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
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: FadeFormat,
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
/// else the best of those.
fn toml_block(f: &FadeFit, a: &FitArgs) -> Result<String, CliError> {
    let expressible = |l: &LawFit| l.law != CapacityLaw::Power;
    let chosen = &f.laws[f.chosen];
    let pick = if expressible(chosen) {
        chosen
    } else {
        f.laws
            .iter()
            .filter(|l| expressible(l))
            .min_by(|x, y| {
                (x.std_errors.is_none(), x.bic)
                    .partial_cmp(&(y.std_errors.is_none(), y.bic))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .ok_or_else(|| CliError::usage("no law a scenario file can hold could be fitted"))?
    };
    let alpha_at = |i: usize| -> f64 {
        match a.stress {
            Some(s) => pick.params[i] / s,
            None => pick.params[i],
        }
    };
    let mut s = format!(
        "# eaplan fade fit --capacity {}: {} capacity checks, flights {} to {}\n",
        a.capacity.display(),
        f.points,
        f.flights_range[0],
        f.flights_range[1]
    );
    if !expressible(chosen) {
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
    if s.contains("NaN") || s.contains("inf") {
        return Err(CliError::internal("a fitted parameter is not finite"));
    }
    Ok(s)
}

fn fit(a: &FitArgs) -> Result<String, CliError> {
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
    let data = load_capacity_checks_file(&a.capacity, &a.x, &a.y)
        .map_err(|e| CliError::usage(e.to_string()))?;
    let options = FadeFitOptions {
        eol_soh: a.eol,
        stress: a.stress,
        ..FadeFitOptions::default()
    };
    let f = fit_capacity(&data.flights, &data.capacity_ah, &options)
        .map_err(|e| CliError::usage(format!("{}: {e}", a.capacity.display())))?;
    let chosen = &f.laws[f.chosen];
    // Recorded before rendering: on stderr and in the JSON `warnings` when the command succeeds.
    for w in &f.warnings {
        output::warn(w.clone());
    }
    let out = match a.format {
        FadeFormat::Json => {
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
            let mut inputs = json!({
                "capacity": a.capacity.display().to_string(),
                "x": a.x,
                "y": a.y,
                "eol_soh": a.eol,
            });
            if let Some(s) = a.stress {
                inputs["stress"] = json!(s);
            }
            output::json_document(
                "fade fit",
                inputs,
                vec![
                    ("laws", Value::Array(f.laws.iter().map(law_json).collect())),
                    ("chosen", json!(chosen.law.name())),
                    ("prediction", Value::Object(pred)),
                    (
                        "envelope",
                        json!({
                            "flights_from": f.flights_range[0],
                            "flights_to": f.flights_range[1],
                            "points": f.points,
                        }),
                    ),
                ],
            )?
        }
        FadeFormat::Table => {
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
            s
        }
        FadeFormat::Toml => toml_block(&f, a)?,
    };
    Ok(out)
}
