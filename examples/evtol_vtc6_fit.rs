//! Fits the VAH01 eVTOL cell (Sony-Murata VTC6, CMU eVTOL dataset) from its own measurements and
//! writes `examples/evtol-vtc6/scenario.toml`, then flies it and compares the landing voltage
//! with the measured one.
//!
//! Run from the repository root (the data live in `../shared/data/cmu-evtol-vah01/`):
//!
//! ```text
//! cargo run --release --example evtol_vtc6_fit
//! ```
//!
//! # What is fitted, from what
//!
//! The dataset has no constant-current curves, so Traub's collapse (`iⁿV = F(D)`) is fitted to
//! the **mission traces** of missions 1 and 415 (mission 829, the failed one, is held out), with
//! the capacity checks (RPT) and DC resistances (DCIR) fixing the state of the cell at each
//! mission:
//!
//! 1. `R0` = the DCIR at 60 % DOD, 30 s after the current step, of the first RPT (the landing is
//!    at 45–60 % DOD and lasts 105 s, so the 30 s resistance is the relevant one);
//! 2. for each trace sample of mission `m` (state of health `h(m)` and resistance ratio `r(m)`
//!    interpolated from the RPT and DCIR tables), the fresh-cell depth `x = D/h` and the fresh
//!    collapsed value `F = iⁿ (V + i R0 (r − 1))` (the model's voltage equation solved for `F`);
//!    samples within 60 s of the cruise start (relaxation after take-off) and those whose power
//!    is more than 2 % off the segment's are left out;
//! 3. `n` minimises the spread of `F` within 50 mAh bins of `x` (Traub's Eq. 3 on records: the
//!    bins where cruise samples of the aged cell overlap landing samples of the fresh cell fix
//!    it); `F(x)` is the bin means on a 100 mAh grid made non-increasing (pool adjacent
//!    violators), anchored at the end of the first C/5 capacity check (`x = C`,
//!    `F = (C/5)ⁿ · 2.5 V`);
//! 4. the capacity law (`linear` or `sqrt`, the one with the lower RMSE) and the resistance law
//!    (`linear`, `sqrt` or `power` `n^z` with `z` on a 0.01 grid, the one with the lowest BIC)
//!    are fitted by linear least squares on the stress-stretched basis `B(n) = Σ s_k Δ(k)` of the
//!    model's own per-flight stress `s_k` (iterated with the flown life until it settles), to
//!    all RPT capacities and all DCIR ratios.
//!
//! The landing voltages of the validation are therefore out of sample except for missions near
//! 1 and 415 (whose traces shaped `F`); the laws are fitted on the whole life's RPT/DCIR data.
//!
//! # The capacity law from the first 30 % of the checks
//!
//! `capacity.csv` and `capacity.svg` test the capacity law as an operator would use it early in
//! a pack's life: `ea_fit::fade::fit_capacity` (the fit of `eaplan fade fit`) on the first
//! ⌈0.3 × 18⌉ = 6 capacity checks (missions 0–250), the law it chooses (lowest BIC), its
//! prediction at every later check, and a P10–P90 band from [`BAND_DRAWS`] joint normal draws
//! of its parameters (the fit's covariance; counter-based draws of seed [`BAND_SEED`], so the
//! files are reproducible on any machine), against the 12 checks that followed.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ea_model::discharge::{CELL_SCHEMA_VERSION, CellSpec, CurveSpec, RateBehaviour};
use ea_model::fade::Linear;
use ea_model::lifetime::{CycleRecord, LifetimeOptions, simulate_with};
use ea_model::mission::{DodRef, MissionSpec, SegmentSpec, SegmentsSpec};
use ea_model::pack::PackSpec;
use ea_model::params::{BatterySpec, FadeSpec, LawKind, ScenarioSpec};
use ea_model::resistance::ResistanceSpec;

type Table = Vec<BTreeMap<String, String>>;

/// Share of the capacity checks the early fit sees (the first `⌈0.3 × 18⌉ = 6`).
const EARLY_SHARE: f64 = 0.3;
/// Parameter draws of the early fit's P10–P90 band.
const BAND_DRAWS: u64 = 4000;
/// Seed of those draws.
const BAND_SEED: u64 = 829;

/// The rows of a CSV table by column name (read with the `csv` crate), for the tables no `ea-io`
/// reader covers: the mission traces (with their text `segment` column) and the landing summary.
fn read_table(path: &Path) -> Result<Table, Box<dyn std::error::Error>> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header = rdr.headers()?.clone();
    let mut rows = Table::new();
    for r in rdr.records() {
        let r = r?;
        rows.push(
            header
                .iter()
                .map(str::to_string)
                .zip(r.iter().map(str::to_string))
                .collect(),
        );
    }
    Ok(rows)
}

/// VAH01's capacity checks (`missions_before_rpt`, `rpt_capacity_Ah`), read and checked by
/// `ea-io` as `eaplan fade fit --capacity` reads them.
fn capacity_checks(dir: &Path) -> Result<ea_io::CapacityChecks, ea_io::Error> {
    ea_io::load_capacity_checks_file(
        &dir.join("rpt_capacity_VAH01.csv"),
        "missions_before_rpt",
        "rpt_capacity_Ah",
    )
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row.get(key)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Linear interpolation in a sorted table, extrapolated linearly from the last two points.
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let k = xs.partition_point(|&v| v <= x).clamp(1, xs.len() - 1);
    let (x0, x1, y0, y1) = (xs[k - 1], xs[k], ys[k - 1], ys[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// The dataset directory, relative to the repository root.
pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cmu-evtol-vah01")
}

struct Sample {
    x_mah: f64,
    i: f64,
    /// `V + i R0 (r − 1)`: the fresh-resistance voltage.
    v_fresh: f64,
}

struct Data {
    rpt_n: Vec<f64>,
    rpt_soh: Vec<f64>,
    capacity_mah: f64,
    dcir_n: Vec<f64>,
    dcir_r: Vec<f64>,
    r0_ohm: f64,
    samples: Vec<Sample>,
}

fn load(dir: &Path, train: &[u32]) -> Result<Data, Box<dyn std::error::Error>> {
    let rpt = capacity_checks(dir)?;
    let (rpt_n, cap) = (rpt.flights, rpt.capacity_ah);
    let rpt_soh: Vec<f64> = cap.iter().map(|c| c / cap[0]).collect();
    let dcir = ea_io::load_resistance_checks_file(
        &dir.join("dcir_VAH01.csv"),
        "missions_before_rpt",
        "dcir_60pct_30s_ohm",
    )?;
    let (dcir_n, res) = (dcir.flights, dcir.resistance_ohm);
    let r0_ohm = res[0];
    let dcir_r: Vec<f64> = res.iter().map(|r| r / r0_ohm).collect();
    let traces = read_table(&dir.join("mission_traces_VAH01.csv"))?;
    let nominal = |seg: &str| if seg == "cruise" { 16.0 } else { 54.0 };
    let mut samples = Vec::new();
    for &m in train {
        let rows: Vec<_> = traces
            .iter()
            .filter(|r| num(r, "mission_number") as u32 == m)
            .collect();
        let h = interp(&rpt_n, &rpt_soh, f64::from(m));
        let r = interp(&dcir_n, &dcir_r, f64::from(m));
        let mut d_as = 0.0;
        let mut last: Option<(f64, f64)> = None;
        let mut cruise_start = f64::NAN;
        for row in rows {
            let t = num(row, "t_mission_s");
            let i = num(row, "current_A").abs();
            let v = num(row, "voltage_V");
            let seg = row.get("segment").map_or("", String::as_str);
            if let Some((t0, i0)) = last {
                d_as += 0.5 * (i + i0) * (t - t0);
            }
            last = Some((t, i));
            if seg == "cruise" && cruise_start.is_nan() {
                cruise_start = t;
            }
            let p = num(row, "power_W");
            if (p / nominal(seg) - 1.0).abs() > 0.02 || (seg == "cruise" && t < cruise_start + 60.0)
            {
                continue;
            }
            samples.push(Sample {
                x_mah: d_as / 3.6 / h,
                i,
                v_fresh: v + i * r0_ohm * (r - 1.0),
            });
        }
    }
    Ok(Data {
        rpt_n,
        rpt_soh,
        capacity_mah: cap[0] * 1000.0,
        dcir_n,
        dcir_r,
        r0_ohm,
        samples,
    })
}

/// Spread of `F = iⁿ V` within 50 mAh bins of `x` (Traub's collapse criterion on records,
/// [`ea_sweep::discharge::collapse_spread`]).
fn collapse(samples: &[Sample], n: f64) -> f64 {
    let bins = (samples.iter().map(|s| s.x_mah).fold(0.0, f64::max) / 50.0) as usize + 1;
    ea_sweep::discharge::collapse_spread(
        bins,
        samples
            .iter()
            .map(|s| ((s.x_mah / 50.0) as usize, s.i.powf(n) * s.v_fresh)),
    )
}

fn fit_cell(data: &Data) -> (CellSpec, f64) {
    let n = (0..=100)
        .map(|k| f64::from(k) * 0.0025)
        .min_by(|a, b| collapse(&data.samples, *a).total_cmp(&collapse(&data.samples, *b)))
        .unwrap_or(0.0);
    let step = 100.0;
    let x_max = data.samples.iter().map(|s| s.x_mah).fold(0.0, f64::max);
    let knots = (x_max / step).floor() as usize + 1;
    let mut sum = vec![0.0; knots + 1];
    let mut cnt = vec![0.0; knots + 1];
    for s in &data.samples {
        // Tent weights onto the two nearest knots: a piecewise-linear least-squares estimate.
        let u = s.x_mah / step;
        let k = (u.floor() as usize).min(knots - 1);
        let w = u - k as f64;
        let f = s.i.powf(n) * s.v_fresh;
        sum[k] += (1.0 - w) * f;
        cnt[k] += 1.0 - w;
        sum[k + 1] += w * f;
        cnt[k + 1] += w;
    }
    let mut d = Vec::new();
    let mut f = Vec::new();
    let mut w = Vec::new();
    for k in 0..=knots {
        if cnt[k] > 0.05 {
            d.push(k as f64 * step);
            f.push(sum[k] / cnt[k]);
            w.push(cnt[k]);
        }
    }
    // The end of the first C/5 capacity check: 2.5 V at C/5 when the capacity is used.
    let c5 = data.capacity_mah / 1000.0 / 5.0;
    d.push(data.capacity_mah);
    f.push(c5.powf(n) * 2.5);
    w.push(1.0);
    let f = ea_fit::isotonic::non_increasing(&f, &w);
    let cell = CellSpec {
        schema_version: CELL_SCHEMA_VERSION,
        name: Some(
            "Sony-Murata VTC6 (CMU eVTOL VAH01), fitted by examples/evtol_vtc6_fit.rs".into(),
        ),
        n,
        capacity_mah: data.capacity_mah,
        curve: CurveSpec::Monotone { d_mah: d, f },
        d_range_mah: [0.0, data.capacity_mah],
        rate_curves: Vec::new(),
        max_current_a: None,
        resistance_ohm: None,
        fit: None,
        warnings: Vec::new(),
    };
    (cell, n)
}

/// The VAH01 protocol: 54 W for 75 s, 16 W for 800 s, 54 W for 105 s.
pub fn vah01_mission() -> SegmentsSpec {
    SegmentsSpec {
        segment: vec![
            SegmentSpec::power("takeoff", 54.0, 75.0),
            SegmentSpec::power("cruise", 16.0, 800.0),
            SegmentSpec::power("landing", 54.0, 105.0),
        ],
        dod_max: 1.0,
        dod_ref: DodRef::Design,
        power_scale: 1.0,
        charge: None,
        exact_flights: false,
    }
}

fn scenario(
    cell: &CellSpec,
    r0: f64,
    cutoff: Option<f64>,
    fade: (LawKind, f64),
    res: ResistanceSpec,
) -> ScenarioSpec {
    ScenarioSpec {
        battery: BatterySpec {
            capacity_ah: cell.capacity_mah / 1000.0,
            voltage_v: 3.6,
            eol_soh: if cutoff.is_some() { 0.0 } else { 0.3 },
            one_c_current_a: Some(3.0),
        },
        fade: vec![FadeSpec {
            resistance: Some(res),
            ..FadeSpec::new("vah01", fade.0, fade.1)
        }],
        pack: Some(PackSpec {
            cutoff_voltage_v: cutoff,
            cell_resistance_ohm: Some(r0),
            rate: RateBehaviour::Plain,
            ..PackSpec::with_cell(1, 1, cell.clone())
        }),
        mission: Some(MissionSpec::Segments(vah01_mission())),
        ..ScenarioSpec::default()
    }
}

/// Flies `spec` and returns the history.
pub fn fly(spec: &ScenarioSpec, max: u64) -> Result<Vec<CycleRecord>, Box<dyn std::error::Error>> {
    let s = spec.validate()?;
    let m = spec
        .mission
        .as_ref()
        .ok_or("no mission")?
        .build_without_speed(&s)?;
    let f = &s.fades[0];
    let mut h = Vec::new();
    let opts = LifetimeOptions::with_max_cycles(max)?;
    ea_model::with_law!(&f.fade, |law| simulate_with(
        &s.battery,
        law,
        f.resistance,
        &m,
        &opts,
        Some(&mut h)
    ));
    Ok(h)
}

/// `B(n) = Σ_{k ≤ n} s_k Δ(k)` at the given `n`, for unit increments `Δ`.
fn basis(h: &[CycleRecord], at: &[f64], unit: impl Fn(u64) -> f64) -> Vec<f64> {
    let mut cum = vec![0.0];
    for c in h {
        let last = *cum.last().unwrap_or(&0.0);
        cum.push(last + c.flight.stress * unit(c.cycle));
    }
    at.iter()
        .map(|&n| cum[(n as usize).min(cum.len() - 1)])
        .collect()
}

/// Least squares `y ≈ α B` through the origin (`ea_fit::linear_least_squares` on the one
/// column `B`): `(α, rmse, standard error of α)`, the standard error with `N − 1` degrees of
/// freedom, `√(SSR/(N−1) / ΣB²)`.
fn through_origin(b: &[f64], y: &[f64]) -> Result<(f64, f64, f64), ea_fit::FitError> {
    let rows: Vec<Vec<f64>> = b.iter().map(|&b| vec![b]).collect();
    let f = ea_fit::linear_least_squares(&rows, y)?;
    let se = f.std_errors.map_or(f64::NAN, |s| s[0]);
    Ok((f.params[0], f.rms, se))
}

struct Fit {
    cell: CellSpec,
    n: f64,
    r0: f64,
    /// Law, alpha, RMSE, standard error of alpha.
    fade: (LawKind, f64, f64, f64),
    /// Law, RMSE, standard error of its alpha.
    res: (ResistanceSpec, f64, f64),
}

fn fit(dir: &Path) -> Result<Fit, Box<dyn std::error::Error>> {
    let data = load(dir, &[1, 415])?;
    let (cell, n) = fit_cell(&data);
    let y_cap: Vec<f64> = data.rpt_soh.iter().map(|h| 1.0 - h).collect();
    let y_res: Vec<f64> = data.dcir_r.iter().map(|r| r - 1.0).collect();
    let lin = |_: u64| Linear { alpha: 1.0 }.alpha;
    let sq = |k: u64| 0.5 / (k as f64).sqrt();
    let mut fade = (LawKind::Sqrt, 6e-3, f64::NAN, f64::NAN);
    let mut res = (ResistanceSpec::Linear { alpha: 4e-4 }, f64::NAN, f64::NAN);
    for _ in 0..6 {
        let spec = scenario(&cell, data.r0_ohm, None, (fade.0, fade.1), res.0);
        let h = fly(&spec, 829)?;
        let (a_lin, e_lin, s_lin) = through_origin(&basis(&h, &data.rpt_n, lin), &y_cap)?;
        let (a_sq, e_sq, s_sq) = through_origin(&basis(&h, &data.rpt_n, sq), &y_cap)?;
        fade = if e_sq <= e_lin {
            (LawKind::Sqrt, a_sq, e_sq, s_sq)
        } else {
            (LawKind::Linear, a_lin, e_lin, s_lin)
        };
        let (r_lin, f_lin, rs_lin) = through_origin(&basis(&h, &data.dcir_n, lin), &y_res)?;
        let (r_sq, f_sq, rs_sq) = through_origin(&basis(&h, &data.dcir_n, sq), &y_res)?;
        // The power law `r = 1 + α n^z`: α by least squares at each z of a fine grid.
        let mut power = Vec::new();
        for z in (0..=350).map(|i| 0.5 + 0.01 * f64::from(i)) {
            let unit = |k: u64| (k as f64).powf(z) - (k as f64 - 1.0).powf(z);
            let (a, e, se) = through_origin(&basis(&h, &data.dcir_n, unit), &y_res)?;
            power.push((a, z, e, se));
        }
        let (r_pow, z_pow, f_pow, rs_pow) = power
            .into_iter()
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .expect("a grid of exponents");
        // Chosen by BIC (`m ln(RMSE²) + k ln m`), as `eaplan fade fit` chooses: the power law
        // pays for its second parameter.
        let m = y_res.len() as f64;
        let bic = |rmse: f64, k: f64| m * (rmse * rmse).ln() + k * m.ln();
        res = [
            (ResistanceSpec::Linear { alpha: r_lin }, f_lin, rs_lin, 1.0),
            (ResistanceSpec::Sqrt { alpha: r_sq }, f_sq, rs_sq, 1.0),
            (
                ResistanceSpec::Power {
                    alpha: r_pow,
                    z: z_pow,
                },
                f_pow,
                rs_pow,
                2.0,
            ),
        ]
        .into_iter()
        .min_by(|a, b| bic(a.1, a.3).total_cmp(&bic(b.1, b.3)))
        .map(|(spec, rmse, se, _)| (spec, rmse, se))
        .expect("three laws");
    }
    Ok(Fit {
        cell,
        n,
        r0: data.r0_ohm,
        fade,
        res,
    })
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.6}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The validity envelope of the fitted laws: the missions of the data (0 to the last capacity
/// check), and the range of the measured missions' mean C-rate (`Ah / 980 s / 3 A`) and DOD
/// (their charge over the capacity interpolated between checks), from
/// `landing_summary_VAH01.csv`.
fn envelope(dir: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let rpt = capacity_checks(dir)?;
    let (rpt_n, cap) = (rpt.flights, rpt.capacity_ah);
    let landing = read_table(&dir.join("landing_summary_VAH01.csv"))?;
    let (mut c, mut d) = ((f64::INFINITY, 0.0f64), (f64::INFINITY, 0.0f64));
    for r in &landing {
        let (m, ah) = (num(r, "mission_number"), num(r, "mission_discharge_Ah"));
        let c_rate = ah / (980.0 / 3600.0) / 3.0;
        let dod = ah / interp(&rpt_n, &cap, m);
        c = (c.0.min(c_rate), c.1.max(c_rate));
        d = (d.0.min(dod), d.1.max(dod));
    }
    Ok(format!(
        "envelope = {{ flights = [0.0, {:.1}], c_rate = [{:.3}, {:.3}], dod = [{:.3}, {:.3}] }}",
        rpt_n[rpt_n.len() - 1],
        c.0,
        c.1,
        d.0,
        d.1
    ))
}

/// The charge term of the law: the pooled fit of the three CMU cells charged at C/2, 1C and 1.5C
/// (`../cmu-evtol-charge/`, beside the VAH01 data; `ea_sweep::charge_fit`).
fn charge_term(dir: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(dir.join("../cmu-evtol-charge/rpt_capacity.csv"))?;
    let cells = ea_sweep::charge_fit::cmu_charged_cells(&text)?;
    let f = ea_sweep::charge_fit::fit_charge_exponent(&cells, 1.0)?;
    let [lo, hi] = f.c_rate_range;
    Ok(format!(
        "# The charge term (issue 20): every flight's stress times (c_rate / 1C)^k, k fitted on the\n\
         # capacity checks of VAH01 (1C), VAH06 (C/2) and VAH16 (1.5C) pooled, sqrt law shared:\n\
         # k = {k:.4} ± {se:.4} (AIC {a1:.1} with, {a0:.1} without; BIC {b1:.1}, {b0:.1}): the\n\
         # checks do not tell the rates apart beyond the cells' own spread.\n\
         charge = {{ k = {k:.4}, c_ref = 1.0, c_rate = [{lo:.1}, {hi:.1}] }}",
        k = f.k,
        se = f.k_se,
        a1 = f.aic.0,
        a0 = f.aic.1,
        b1 = f.bic.0,
        b0 = f.bic.1,
    ))
}

fn write_scenario(path: &Path, f: &Fit, envelope: &str) -> std::io::Result<()> {
    let CurveSpec::Monotone { d_mah, f: fk } = &f.cell.curve else {
        unreachable!("the fit writes a monotone curve")
    };
    let (law, alpha, rmse, se) = f.fade;
    let law = if law == LawKind::Sqrt {
        "sqrt"
    } else {
        "linear"
    };
    let (rlaw, ralpha, rz) = match f.res.0 {
        ResistanceSpec::Linear { alpha } => ("linear", alpha, String::new()),
        ResistanceSpec::Sqrt { alpha } => ("sqrt", alpha, String::new()),
        ResistanceSpec::Power { alpha, z } => ("power", alpha, format!(", z = {z:.2}")),
    };
    let mut s = String::new();
    let _ = write!(
        s,
        r#"# The CMU eVTOL VAH01 protocol on a 1s1p Sony-Murata VTC6 (../shared/data/cmu-evtol-vah01/,
# PROVENANCE.md; Bills et al., Sci. Data 10, 344 (2023), CC-BY-4.0).
# GENERATED by `cargo run --release --example evtol_vtc6_fit` from that data: do not edit by hand.
# Cell: Traub collapse fitted to the traces of missions 1 and 415 (n, F(D)), anchored at the end of
# the first C/5 capacity check; R0 = DCIR at 60 % DOD, 30 s, first RPT.
# Capacity law RMSE on the 18 RPT capacities: {rmse:.4} (SOH); resistance law RMSE on the 17 DCIR
# ratios: {rres:.4}. Alphas are at unit stress (stress = mean C-rate x DOD, dod_max = 1).

[aircraft]  # not used by power segments
mass_kg = 600.0
wing_area_m2 = 10.0
air_density_kg_m3 = 1.1
efficiency = 0.68
cd0 = 0.025
k = 0.039

[battery]
# Capacity comes from the pack; no eol_soh: the end of life is the 2.5 V landing cutoff.
capacity_ah = {cap:.6}
voltage_v = 3.6
one_c_current_a = 3.0

[[fade]]
name = "vah01"
law = "{law}"
alpha = {alpha:.6e}
resistance = {{ law = "{rlaw}", alpha = {ralpha:.6e}{rz} }}
# The data the laws were fitted on (missions, their mean C-rate and DOD): flown outside it,
# eaplan warns.
{envelope}
# Parameter uncertainty of the two fits, for --draws: the standard errors of the least squares
# (through the origin, N - 1 degrees of freedom; the power law's alpha at its fitted z), the
# capacity law's as its 1x1 covariance. Bands
# from them show what the data leave open about the laws, not the model's own error.
[fade.uncertainty]
covariance = [[{var:.6e}]]
resistance_alpha = {{ normal = {rse:.6e} }}

[pack]
series = 1
parallel = 1
cutoff_voltage_v = 2.5
cell_resistance_ohm = {r0:.6}
full_voltage_v = 4.2
steps_per_hour = 3600
rate = "plain"

[pack.cell]
schema_version = {ver}
name = "Sony-Murata VTC6 (CMU eVTOL VAH01), fitted by examples/evtol_vtc6_fit.rs"
n = {n:.4}
capacity_mah = {cap_mah:.3}
d_range_mah = [0.0, {cap_mah:.3}]
curve = {{ model = "monotone", d_mah = [{d}], f = [{fv}] }}

[mission]
kind = "segments"

[[mission.segment]]
name = "takeoff"
power_w = 54.0
duration_s = 75.0

[[mission.segment]]
name = "cruise"
power_w = 16.0
duration_s = 800.0

[[mission.segment]]
name = "landing"
power_w = 54.0
duration_s = 105.0

# The VAH01 charge between missions: CC at 1C to 4.2 V, CV until C/30 (the rests until the cell
# cools are not modelled); full_voltage_v is the charge voltage of the capacity checks.
[mission.charge]
c_rate = 1.0
cv_voltage_v = 4.2
"#,
        rres = f.res.1,
        var = se * se,
        rse = f.res.2,
        cap = f.cell.capacity_mah / 1000.0,
        r0 = f.r0,
        ver = CELL_SCHEMA_VERSION,
        n = f.n,
        cap_mah = f.cell.capacity_mah,
        d = fmt_list(d_mah),
        fv = fmt_list(fk),
    );
    std::fs::write(path, s)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = data_dir();
    if !dir.exists() {
        return Err(format!("{} not found (the VAH01 data)", dir.display()).into());
    }
    let f = fit(&dir)?;
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/evtol-vtc6");
    std::fs::create_dir_all(&out)?;
    let envelope = format!("{}\n{}", envelope(&dir)?, charge_term(&dir)?);
    write_scenario(&out.join("scenario.toml"), &f, &envelope)?;
    println!(
        "n = {:.4}, R0 = {:.5} ohm, capacity {:?} alpha = {:.4e} ± {:.2e} (rmse {:.4}), resistance {:?} ± {:.2e} (rmse {:.4})",
        f.n, f.r0, f.fade.0, f.fade.1, f.fade.3, f.fade.2, f.res.0, f.res.2, f.res.1
    );
    println!("wrote {}", out.join("scenario.toml").display());
    // Fly the file as written and compare with the measured landings.
    let spec = ea_sweep::config::load_file(&out.join("scenario.toml"))?;
    let h = fly(&spec, 100_000)?;
    let landing = read_table(&dir.join("landing_summary_VAH01.csv"))?;
    let mut rows = Vec::new();
    for r in &landing {
        let m = num(r, "mission_number") as usize;
        let measured = num(r, "landing_min_voltage_V");
        let predicted = h
            .get(m - 1)
            .and_then(|c| c.flight.voltage)
            .map(|v| v.min_voltage_v);
        rows.push((m, measured, predicted));
    }
    let mut csv = String::from("mission,measured_landing_min_v,predicted_min_v,error_v\n");
    for (m, meas, pred) in &rows {
        let p = pred.map_or(String::new(), |p| format!("{p:.4}"));
        let e = pred.map_or(String::new(), |p| format!("{:.4}", p - meas));
        let _ = writeln!(csv, "{m},{meas:.4},{p},{e}");
    }
    std::fs::write(out.join("validation.csv"), csv)?;
    std::fs::write(out.join("validation.svg"), svg(&h, &rows))?;
    let early = early_capacity(&dir)?;
    std::fs::write(out.join("capacity.csv"), early.csv())?;
    std::fs::write(out.join("capacity.svg"), early.svg(&h))?;
    println!("{}", early.summary());
    let errs: Vec<f64> = rows
        .iter()
        .filter_map(|(_, m, p)| p.map(|p| p - m))
        .collect();
    let rmse = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let max = errs.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    println!(
        "flights to end of life: predicted {} ({}), measured 829; landing min voltage over {} \
         missions: RMSE {rmse:.4} V, max |error| {max:.4} V",
        h.len(),
        h.len() as f64 / 829.0 - 1.0,
        errs.len()
    );
    Ok(())
}

/// The frame both charts share: 720 × 420 px, the mission number `0 ..= n_max` across and
/// `lo ..= hi` up.
struct Frame {
    n_max: f64,
    lo: f64,
    hi: f64,
}

impl Frame {
    const W: f64 = 720.0;
    const HT: f64 = 420.0;
    const L: f64 = 60.0;
    const R: f64 = 20.0;
    const T: f64 = 30.0;
    const B: f64 = 50.0;

    fn x(&self, n: f64) -> f64 {
        Self::L + (Self::W - Self::L - Self::R) * n / self.n_max
    }

    fn y(&self, v: f64) -> f64 {
        Self::T + (Self::HT - Self::T - Self::B) * (self.hi - v) / (self.hi - self.lo)
    }

    /// The picture up to its data: `title`, a grid line at each of `grid_y`, the mission
    /// numbers every 200 up to `200 · ticks`, and the axis names.
    fn start(
        &self,
        title: &str,
        grid_y: impl Iterator<Item = f64>,
        ticks: usize,
        y_name: &str,
    ) -> String {
        let (w, ht, l, r, b) = (Self::W, Self::HT, Self::L, Self::R, Self::B);
        let mut s = format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{ht}" font-family="sans-serif" font-size="12">
<rect width="100%" height="100%" fill="white"/>
<text x="{}" y="18" text-anchor="middle">{title}</text>
"#,
            w / 2.0
        );
        for v in grid_y {
            let _ = writeln!(
                s,
                r##"<line x1="{l}" x2="{}" y1="{yy:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{v:.1}</text>"##,
                w - r,
                l - 6.0,
                self.y(v) + 4.0,
                yy = self.y(v)
            );
        }
        for k in 0..=ticks {
            let n = 200.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{}" text-anchor="middle">{n}</text>"#,
                self.x(n),
                ht - b + 18.0
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">mission (flight) number</text><text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">{y_name}</text>"#,
            (l + w - r) / 2.0,
            ht - 12.0,
            ht / 2.0,
            ht / 2.0
        );
        s
    }
}

/// Predicted (line) and measured (dots) landing minimum voltage against the mission number.
fn svg(h: &[CycleRecord], rows: &[(usize, f64, Option<f64>)]) -> String {
    let n_max = (h.len().max(829) as f64 / 100.0).ceil() * 100.0;
    let (v_lo, v_hi) = (2.4, 3.2);
    let f = Frame {
        n_max,
        lo: v_lo,
        hi: v_hi,
    };
    let (w, ht, l, r, t, b) = (Frame::W, Frame::HT, Frame::L, Frame::R, Frame::T, Frame::B);
    let (x, y) = (|n: f64| f.x(n), |v: f64| f.y(v));
    let mut s = f.start(
        "VAH01 landing minimum voltage: eaplan (line) vs measured (dots)",
        (0..=8).map(|k| v_lo + 0.1 * f64::from(k)),
        (n_max / 200.0) as usize,
        "voltage, V",
    );
    let _ = writeln!(
        s,
        r##"<line x1="{l}" x2="{}" y1="{yy:.1}" y2="{yy:.1}" stroke="#c00" stroke-dasharray="4 3"/><text x="{}" y="{:.1}" fill="#c00" text-anchor="end">cutoff 2.5 V</text>"##,
        w - r,
        w - r - 4.0,
        y(2.5) - 4.0,
        yy = y(2.5)
    );
    let pts: Vec<String> = h
        .iter()
        .filter_map(|c| {
            c.flight.voltage.map(|v| {
                format!(
                    "{:.1},{:.1}",
                    x(c.cycle as f64),
                    y(v.min_voltage_v.max(v_lo))
                )
            })
        })
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline fill="none" stroke="#1f77b4" stroke-width="1.5" points="{}"/>"##,
        pts.join(" ")
    );
    for (m, v, _) in rows {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="#ff7f0e"/>"##,
            x(*m as f64),
            y(*v)
        );
    }
    for (n, label, colour) in [
        (829.0, "measured end 829", "#ff7f0e"),
        (h.len() as f64, "predicted end", "#1f77b4"),
    ] {
        let xx = x(n);
        let _ = writeln!(
            s,
            r##"<line x1="{xx:.1}" x2="{xx:.1}" y1="{t}" y2="{}" stroke="{colour}" stroke-dasharray="2 3"/><text x="{:.1}" y="{}" fill="{colour}" text-anchor="end">{label} ({n})</text>"##,
            ht - b,
            xx - 4.0,
            t + 14.0 + if label.starts_with('p') { 14.0 } else { 0.0 },
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The capacity law fitted to the first [`EARLY_SHARE`] of the capacity checks, and what it
/// predicts for the rest.
struct Early {
    /// Checks the fit saw.
    k: usize,
    /// The law `fit_capacity` chose on them (lowest BIC).
    law: ea_fit::fade::CapacityLaw,
    /// Its parameters (`q0_ah` first).
    params: Vec<f64>,
    /// Every check: mission, measured Ah.
    checks: Vec<(f64, f64)>,
    /// Parameter draws for the band (each a full parameter vector).
    draws: Vec<Vec<f64>>,
    /// The `sqrt` law (the scenario's law form) fitted to the same checks, for comparison.
    sqrt: Vec<f64>,
}

impl Early {
    fn capacity(&self, p: &[f64], n: f64) -> f64 {
        p[0] * self.law.soh(p, n)
    }

    /// `(prediction, P10, P90)` at mission `n`, Ah.
    fn at(&self, n: f64) -> (f64, f64, f64) {
        let mut v: Vec<f64> = self
            .draws
            .iter()
            .map(|p| self.capacity(p, n))
            .filter(|c| c.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
        (self.capacity(&self.params, n), q(0.1), q(0.9))
    }

    /// The early `sqrt` law's capacity at mission `n`, Ah.
    fn sqrt_at(&self, n: f64) -> f64 {
        self.sqrt[0] * ea_fit::fade::CapacityLaw::Sqrt.soh(&self.sqrt, n)
    }

    fn csv(&self) -> String {
        let mut s = String::from(
            "mission,measured_capacity_ah,in_fit,predicted_capacity_ah,p10_ah,p90_ah,error_ah,error_pct,sqrt_predicted_ah,sqrt_error_pct\n",
        );
        for (i, &(n, c)) in self.checks.iter().enumerate() {
            let (p, lo, hi) = self.at(n);
            let q = self.sqrt_at(n);
            let _ = writeln!(
                s,
                "{n},{c:.4},{},{p:.4},{lo:.4},{hi:.4},{:.4},{:.2},{q:.4},{:.2}",
                u8::from(i < self.k),
                p - c,
                100.0 * (p - c) / c,
                100.0 * (q - c) / c
            );
        }
        s
    }

    fn summary(&self) -> String {
        let held: Vec<(f64, f64)> = self.checks[self.k..].to_vec();
        let errs: Vec<f64> = held.iter().map(|&(n, c)| self.at(n).0 - c).collect();
        let rmse = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
        let inside = held
            .iter()
            .filter(|&&(n, c)| {
                let (_, lo, hi) = self.at(n);
                lo <= c && c <= hi
            })
            .count();
        let (n_last, c_last) = self.checks[self.checks.len() - 1];
        let (p_last, lo, hi) = self.at(n_last);
        let worst = held
            .iter()
            .map(|&(n, c)| 100.0 * (self.at(n).0 - c) / c)
            .fold(0.0f64, |a, e| if e.abs() > a.abs() { e } else { a });
        let q = self.sqrt_at(n_last);
        format!(
            "capacity law from the first {} of {} checks: {} {:?}; at mission {n_last}: {p_last:.4} Ah \
             (P10 {lo:.4}, P90 {hi:.4}) vs {c_last:.4} Ah measured ({:+.2} %); held-out RMSE \
             {rmse:.4} Ah, worst {worst:+.2} %, {inside} of {} held-out checks inside P10-P90; \
             sqrt from the same checks: {q:.4} Ah at {n_last} ({:+.2} %)",
            self.k,
            self.checks.len(),
            self.law.name(),
            self.params,
            100.0 * (p_last - c_last) / c_last,
            held.len(),
            100.0 * (q - c_last) / c_last
        )
    }

    /// The early prediction (line), its P10–P90 band (shaded), the checks it saw (filled dots)
    /// and those that followed (open dots), with the scenario's own capacity across life (fitted
    /// on all checks, flown by the model) for reference.
    fn svg(&self, h: &[CycleRecord]) -> String {
        let n_max = 1000.0;
        let (c_lo, c_hi) = (2.3, 3.15);
        let f = Frame {
            n_max,
            lo: c_lo,
            hi: c_hi,
        };
        let (ht, l, t, b) = (Frame::HT, Frame::L, Frame::T, Frame::B);
        let (x, y) = (|n: f64| f.x(n), |c: f64| f.y(c));
        let title = format!(
            "VAH01 capacity: the {} law from the first {} of {} checks (line, P10–P90 shaded) vs \
             the checks",
            self.law.name(),
            self.k,
            self.checks.len()
        );
        let mut s = f.start(
            &title,
            (0..=8)
                .map(|k| 2.4 + 0.1 * f64::from(k))
                .take_while(|&c| c <= c_hi),
            5,
            "capacity, Ah",
        );
        let grid: Vec<f64> = (0..=100).map(|k| n_max * f64::from(k) / 100.0).collect();
        let at: Vec<(f64, f64, f64)> = grid.iter().map(|&n| self.at(n)).collect();
        let clip = |c: f64| c.clamp(c_lo, c_hi);
        let upper: Vec<String> = grid
            .iter()
            .zip(&at)
            .map(|(&n, a)| format!("{:.1},{:.1}", x(n), y(clip(a.2))))
            .collect();
        let lower: Vec<String> = grid
            .iter()
            .zip(&at)
            .rev()
            .map(|(&n, a)| format!("{:.1},{:.1}", x(n), y(clip(a.1))))
            .collect();
        let _ = writeln!(
            s,
            r##"<polygon fill="#1f77b4" fill-opacity="0.18" stroke="none" points="{} {}"/>"##,
            upper.join(" "),
            lower.join(" ")
        );
        let line: Vec<String> = grid
            .iter()
            .zip(&at)
            .map(|(&n, a)| format!("{:.1},{:.1}", x(n), y(clip(a.0))))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline fill="none" stroke="#1f77b4" stroke-width="1.5" points="{}"/>"##,
            line.join(" ")
        );
        let sqrt: Vec<String> = grid
            .iter()
            .map(|&n| format!("{:.1},{:.1}", x(n), y(clip(self.sqrt_at(n)))))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline fill="none" stroke="#2ca02c" stroke-width="1.2" stroke-dasharray="6 3" points="{}"/>"##,
            sqrt.join(" ")
        );
        let model: Vec<String> = h
            .iter()
            .filter(|c| (c.cycle as f64) <= n_max)
            .step_by(5)
            .map(|c| {
                format!(
                    "{:.1},{:.1}",
                    x(c.cycle as f64 - 1.0),
                    y(clip(c.capacity_c / 3600.0))
                )
            })
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline fill="none" stroke="#888" stroke-width="1" stroke-dasharray="5 3" points="{}"/>"##,
            model.join(" ")
        );
        let xx = x(0.5 * (self.checks[self.k - 1].0 + self.checks[self.k].0));
        let _ = writeln!(
            s,
            r##"<line x1="{xx:.1}" x2="{xx:.1}" y1="{t}" y2="{}" stroke="#999" stroke-dasharray="2 3"/><text x="{:.1}" y="{}" fill="#555">fit | held out</text>"##,
            ht - b,
            xx + 4.0,
            t + 14.0,
        );
        for (i, &(n, c)) in self.checks.iter().enumerate() {
            let fill = if i < self.k { "#ff7f0e" } else { "white" };
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="3.5" fill="{fill}" stroke="#ff7f0e" stroke-width="1.5"/>"##,
                x(n),
                y(c)
            );
        }
        let legend = [
            ("#ff7f0e", "checks fitted (filled) / held out (open)"),
            (
                "#1f77b4",
                "chosen law (lowest BIC) from the fitted checks, P10–P90 shaded",
            ),
            ("#2ca02c", "sqrt law from the same checks"),
            ("#888", "scenario.toml law (all 18 checks), as flown"),
        ];
        for (k, (colour, text)) in legend.iter().enumerate() {
            let yy = ht - b - 76.0 + 16.0 * k as f64;
            let _ = writeln!(
                s,
                r##"<line x1="{}" x2="{}" y1="{yy:.1}" y2="{yy:.1}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{:.1}">{text}</text>"##,
                l + 10.0,
                l + 30.0,
                l + 36.0,
                yy + 4.0
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Fits the capacity laws to the first [`EARLY_SHARE`] of VAH01's capacity checks
/// (`ea_fit::fade::fit_capacity`, the fit of `eaplan fade fit`) and draws the chosen law's
/// parameters from its covariance for the band.
fn early_capacity(dir: &Path) -> Result<Early, Box<dyn std::error::Error>> {
    let rpt = capacity_checks(dir)?;
    let checks: Vec<(f64, f64)> = rpt.flights.into_iter().zip(rpt.capacity_ah).collect();
    let k = (EARLY_SHARE * checks.len() as f64).ceil() as usize;
    let (x, y): (Vec<f64>, Vec<f64>) = checks[..k].iter().copied().unzip();
    let f = ea_fit::fade::fit_capacity(&x, &y, &ea_fit::fade::FadeFitOptions::default())?;
    let chosen = &f.laws[f.chosen];
    let np = chosen.params.len();
    let cov = chosen
        .covariance
        .as_ref()
        .ok_or("the early fit does not determine every parameter: no band")?;
    let flat: Vec<f64> = (0..np * np).map(|i| cov[(i / np, i % np)]).collect();
    let chol = ea_model::uncertain::cholesky_psd(&flat, np)?;
    let draws = (0..BAND_DRAWS)
        .map(|d| {
            let mut rng = ea_model::uncertainty::DrawRng::for_draw(BAND_SEED, d);
            let z: Vec<f64> = (0..np).map(|_| rng.standard_normal()).collect();
            (0..np)
                .map(|i| chosen.params[i] + (0..=i).map(|j| chol[i * np + j] * z[j]).sum::<f64>())
                .collect()
        })
        .collect();
    let sqrt = f
        .laws
        .iter()
        .find(|l| l.law == ea_fit::fade::CapacityLaw::Sqrt)
        .ok_or("the sqrt law could not be fitted to the early checks")?
        .params
        .clone();
    Ok(Early {
        k,
        law: chosen.law,
        params: chosen.params.clone(),
        checks,
        draws,
        sqrt,
    })
}
