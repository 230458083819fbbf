//! `eaplan fade fit`: capacity-fade laws fitted to capacity checks (issue 11 §3).
//!
//! Reads a CSV of capacity checks (flights or cycles, capacity in Ah; columns by `--x`/`--y`),
//! fits the linear, √n, √n + exponential-knee and power (`n^z`) laws with `ea_fit::fade`, and
//! prints for each its parameters with standard errors, RMSE, AIC and BIC, the chosen law
//! (lowest BIC) and the flights to `--eol` with a P10–P90 band from the parameter covariance.
//! `--format toml` prints a `[[fade]]` block for a scenario file. `--resistance FILE.csv` fits
//! the resistance-growth laws (`linear`, `sqrt`, `power`: `R0 (1 + α g(n))`, `g = n, √n, n^z`) to resistance measurements
//! versus flights the same way (columns `--x`/`--resistance-y`, or `--y` when no capacity file
//! is given), and the TOML gains the block's `resistance` law. The fits, their JSON and the block
//! are the library's (`ea_sweep::fade_fit`); this module maps the flags to a request and renders
//! the tables. Warnings go to stderr (and into the JSON `warnings`), never to stdout; every error
//! is exit 2 with one line, worded by the library.

use std::path::PathBuf;

use ea_fit::fade::{FadeFit, LawFit, ResistanceFit};
use ea_io::capacity::DEFAULT_X;
use ea_sweep::fade_fit::{
    CovariateColumn, FadeFitRequest, PooledFits, fit as fit_files, fit_pooled_file_with,
};
use serde::Serialize;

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
#[command(group(clap::ArgGroup::new("data").required(true).multiple(true).args(["capacity", "resistance", "stress_charge"])))]
pub struct FitArgs {
    /// Capacity checks (CSV): one row per check, flights and capacity columns.
    #[arg(long, value_name = "FILE.csv")]
    pub capacity: Option<PathBuf>,
    /// Resistance measurements (CSV), e.g. DCIR pulses: flights and resistance (Ω) columns.
    #[arg(long, value_name = "FILE.csv")]
    pub resistance: Option<PathBuf>,
    /// Capacity checks of cells charged at different CC rates (CSV; as `eaplan charge fit
    /// --cells`): fits the charge exponent `k` of `[[fade]] charge = { k, c_ref, c_rate }`.
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["capacity", "resistance"])]
    pub stress_charge: Option<PathBuf>,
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
    /// End-of-life threshold on SOH = Q/Q0, a fraction in (0, 1) or a percentage (`80%`).
    #[arg(
        long,
        default_value = "0.8",
        allow_hyphen_values = true,
        value_parser = crate::units::fraction,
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
    /// Pooled fit across the cells of the `--capacity` file (a cell column, `--cell-col`): one
    /// shared law, a per-cell factor on the fade rate with a fitted log-normal spread; prints
    /// each cell's posterior and the population prior of a new pack (`ea_fit::pooled`).
    #[arg(long, requires = "capacity", conflicts_with = "resistance")]
    pub pooled: bool,
    /// Column naming the cell (or pack) of each check, with `--pooled`.
    #[arg(
        long,
        default_value = "cell",
        value_name = "COLUMN",
        requires = "pooled"
    )]
    pub cell_col: String,
    /// A per-cell covariate column of the `--capacity` file for `--pooled` (repeatable; e.g. a
    /// load in A, a DOD, a C-rate, a temperature): one value per cell; each cell's log fade
    /// factor regresses on it, so the spread sigma is what the covariates leave.
    #[arg(long, value_name = "COLUMN", requires = "pooled")]
    pub covariate: Vec<String>,
    /// The covariate value the population (its typical alpha, a new pack's prior, the TOML
    /// block) is stated at, `COLUMN=VALUE` (repeatable; default: the cells' mean).
    #[arg(long, value_name = "COLUMN=VALUE", value_parser = covariate_at_arg, requires = "covariate")]
    pub covariate_at: Vec<(String, f64)>,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: FadeFormat,
}

/// Parses `COLUMN=VALUE`, the value a finite number.
fn covariate_at_arg(s: &str) -> Result<(String, f64), String> {
    let (c, v) = s
        .split_once('=')
        .ok_or_else(|| format!("\"{s}\": expected COLUMN=VALUE, e.g. load_a=14"))?;
    let v: f64 = v
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| format!("\"{s}\": the value is not a finite number (COLUMN=VALUE)"))?;
    Ok((c.trim().to_string(), v))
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

/// Runs `eaplan fade …`.
pub fn run(a: &Args) -> Result<String, CliError> {
    match &a.command {
        Command::Fit(f) => fit(f),
    }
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
    /// The law's weight in the prediction's mixture.
    weight: f64,
    /// Its own P10–P50–P90 flights to the threshold (`-` without a band).
    flights_p10_p50_p90: String,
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

/// A flight count of the prediction, `at least N` when it is a lower bound.
fn flights(v: f64, lower_bound: bool) -> String {
    if lower_bound {
        format!("at least {v:e} (beyond the search horizon)")
    } else {
        format!("{v:.0}")
    }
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

fn fit(a: &FitArgs) -> Result<String, CliError> {
    if let Some(p) = &a.stress_charge {
        use crate::cmd::charge::{ChargeFormat, fit_cells};
        let format = match a.format {
            FadeFormat::Table => ChargeFormat::Table,
            FadeFormat::Json => ChargeFormat::Json,
            FadeFormat::Toml => ChargeFormat::Toml,
        };
        return fit_cells(p, 1.0, format);
    }
    let req = FadeFitRequest {
        capacity: a.capacity.clone(),
        resistance: a.resistance.clone(),
        x: a.x.clone(),
        y: a.y.clone(),
        resistance_y: a.resistance_y.clone(),
        eol_soh: a.eol,
        stress: a.stress,
        c_rate: a.c_rate,
        dod: a.dod,
        spelling: ea_sweep::fade_fit::Spelling::Flags,
    };
    if a.pooled {
        return pooled(&req, a);
    }
    let fits = fit_files(&req)?;
    // Recorded before rendering: on stderr and in the JSON `warnings` when the command succeeds.
    for w in fits.warnings() {
        output::warn(w);
    }
    let out = match a.format {
        FadeFormat::Json => {
            output::json_document("fade fit", fits.json_inputs(), fits.json_sections())?
        }
        FadeFormat::Table => {
            let mut s = String::new();
            if let Some(c) = &fits.capacity {
                s.push_str(&capacity_table(&c.fit)?);
            }
            if let Some(r) = &fits.resistance {
                if !s.is_empty() {
                    s.push('\n');
                }
                s.push_str(&resistance_table(&r.fit)?);
            }
            s
        }
        FadeFormat::Toml => {
            let block = fits.block()?;
            for w in &block.warnings {
                output::warn(w.clone());
            }
            block.to_toml()
        }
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
            weight: f.prediction.per_law[k].weight,
            flights_p10_p50_p90: f.prediction.per_law[k].percentiles.map_or_else(
                || "-".into(),
                |q| {
                    q.map(|v| {
                        v.map_or_else(
                            || format!(">{:e}", ea_fit::fade::MAX_FLIGHTS),
                            |v| format!("{v:.0}"),
                        )
                    })
                    .join("–")
                },
            ),
        })
        .collect();
    let mut s = format!(
        "Capacity law {} (lowest BIC of {} laws, {} checks over flights {} to {}): SOH {} after {} flights (P10 {}, P90 {}), the mixture of the laws by their {}.\n\n",
        chosen.law.name(),
        f.laws.len(),
        f.points,
        f.flights_range[0],
        f.flights_range[1],
        f.prediction.eol_soh,
        flights(f.prediction.flights_p50, f.prediction.lower_bound[1]),
        flights(f.prediction.flights_p10, f.prediction.lower_bound[0]),
        flights(f.prediction.flights_p90, f.prediction.lower_bound[2]),
        match f.prediction.evidence {
            ea_fit::fade::Evidence::Stacking => {
                "stacking weights (their predictions of the later half of the checks from the earlier)"
            }
            ea_fit::fade::Evidence::Schwarz => "Schwarz weights (BIC)",
            ea_fit::fade::Evidence::Akaike => "Akaike weights (AIC)",
            ea_fit::fade::Evidence::ChosenOnly => "chosen law alone",
        },
    );
    s.push_str(&output::table(&rows)?);
    Ok(s)
}

/// `fade fit --pooled`: the library's pooled fit, rendered.
fn pooled(req: &FadeFitRequest, a: &FitArgs) -> Result<String, CliError> {
    let covs = CovariateColumn::from_names(&a.covariate, &a.covariate_at, req.spelling)?;
    let fits = fit_pooled_file_with(req, &a.cell_col, &covs)?;
    for w in fits.warnings() {
        output::warn(w);
    }
    Ok(match a.format {
        FadeFormat::Json => {
            output::json_document("fade fit", fits.json_inputs(), fits.json_sections())?
        }
        FadeFormat::Table => pooled_table(&fits)?,
        FadeFormat::Toml => {
            let block = fits.block()?;
            for w in &block.warnings {
                output::warn(w.clone());
            }
            block.to_toml()
        }
    })
}

#[derive(Serialize)]
struct PooledRow {
    cell: String,
    checks: usize,
    q0_ah: String,
    factor_p10_p50_p90: String,
    flights_p10_p50_p90: String,
}

fn pooled_table(fits: &PooledFits) -> Result<String, CliError> {
    let f = &fits.fit;
    let l = &f.laws[f.chosen];
    let band = |p: &ea_fit::pooled::PackPosterior| {
        let q = p.prediction;
        (0..3)
            .map(|k| flights(q.flights[k], q.lower_bound[k]))
            .collect::<Vec<_>>()
            .join("–")
    };
    let row = |p: &ea_fit::pooled::PackPosterior, name: String| PooledRow {
        cell: name,
        checks: p.checks,
        q0_ah: format!("{:.4}", p.q0_ah),
        factor_p10_p50_p90: format!(
            "{:.3}–{:.3}–{:.3}",
            p.factor.p10, p.factor.p50, p.factor.p90
        ),
        flights_p10_p50_p90: band(p),
    };
    let mut rows: Vec<PooledRow> = f.packs.iter().map(|p| row(p, p.name.clone())).collect();
    rows.push(row(&f.prior, "population (a new pack)".into()));
    let se = l
        .sigma_se
        .map_or_else(|| "on its bound".to_string(), |s| format!("± {s:.3}"));
    let mut s = format!(
        "Pooled capacity law {} (lowest BIC of {} laws, {} cells, {} checks over flights {} to {}): pack-to-pack spread of the fade rate sigma = {:.3} ({se}), typical alpha {:.5e}; flights to SOH {} per cell (its posterior) and for a new pack (the population prior), the laws mixed by their Schwarz weights.\n\n",
        l.law.name(),
        f.laws.len(),
        f.packs.len(),
        f.checks,
        f.flights_range[0],
        f.flights_range[1],
        l.sigma,
        l.params[1],
        f.prior.prediction.eol_soh,
    );
    if !l.covariates.is_empty() {
        s.push_str(&format!(
            "Covariates of ln alpha (each cell's prior at its own values; the population at the reference): {}.\n\n",
            l.covariates
                .iter()
                .map(|c| format!(
                    "{} slope {:.4} per unit ({}), reference {}",
                    c.name,
                    c.slope,
                    c.slope_se.map_or_else(|| "no se".to_string(), |s| format!("± {s:.4}")),
                    c.reference
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    s.push_str(&output::table(&rows)?);
    Ok(s)
}
