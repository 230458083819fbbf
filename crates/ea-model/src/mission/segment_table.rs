//! Segment flights from a table: the outcome of a voltage-aware segments flight as a smooth
//! function of the pack's state, interpolated instead of computed every flight (issue 22,
//! item 2; see the module docs of [`super::segments`], "Cost").
//!
//! # What is tabulated
//!
//! Within one mission every flight starts at the same fresh-cell depth (0, or the energy window
//! of the mission's charge: a fixed *scaled* depth, [`crate::charge`]), so a flight that flies
//! is a function of two numbers only: the SOH `h = Q/Q0` and the grown resistance
//! `ρ = max(r − 1, 0)` (`r` the relative resistance; without a cell resistance the table is one
//! line in `h`). A node holds the fresh depth at the end of each segment,
//!
//! ```text
//! y(h, ρ) = (x_1, …, x_K)    mAh of one cell
//! ```
//!
//! and the flight follows from it exactly as the quadrature finishes one: the charge
//! `3.6 h (x_K − x_0)`, each segment's end current from the power balance at `F(x_k)` (the
//! voltage `p_k / i_k`, the lowest one and its segment), the mean current and the stress. The
//! depths are smooth in `(h, ρ)`: the time the march takes to a depth is an integral of `1/i`
//! over the depth, scaled by `h`, and `F` is a C¹ monotone cubic, so `y` is C² with a jump of
//! the third derivative where a segment's end crosses a knot of the curve. (Tabulating the
//! currents instead would interpolate `F` itself across its knots, only C¹: errors near 10⁻⁵
//! were measured that way.)
//!
//! # The grid and the interpolant
//!
//! Nodes sit on a uniform grid `h_j = 1 − j Δh`, `ρ_k = k Δρ` ([`DH`], [`DRHO`]); a node's
//! value is the exact flight by quadrature (`quadrature.rs`) at that state, or *invalid*
//! when that flight would stop, reach the fold of the power balance or end in the knee (where
//! the exact path marches it). Nodes are computed lazily, on the first flight whose stencil
//! needs them, so a life builds only the cells along its own path (255 nodes, all levels, for
//! the 875-flight VAH01 life) and every life of a fleet or a sweep flying the same mission
//! value shares them; a node's value depends only on its grid point, so the answer does not
//! depend on the order in which lives or threads touch the table (`OnceLock`, no lock held
//! while reading).
//!
//! Inside a cell `y` is the tensor product of two cubic Lagrange interpolants on four nodes per
//! axis (the cell's own two and one on each side, or two on one side at the edge of the grid
//! or of the valid region: the stencil shifts away from invalid nodes, never extrapolating).
//! Chosen over bicubic Hermite (which needs derivatives: three more flights per node) and over
//! a global Chebyshev series (which needs the whole domain up front and converges only
//! algebraically across the curve's knots): it needs one flight per node, its error is
//! `O(Δ⁴)` where `y` is smooth (`O(Δ³)` across a knot) and it stays local.
//!
//! # Error control
//!
//! Every cell is checked before its first use: the exact flight at its centre is computed and
//! compared with the interpolant; the cell is used only when every end depth is within
//! [`CHECK_TOL`] (2.5·10⁻⁷) of the flight's depth. A cell that fails, or has no valid stencil
//! (it touches a flight that stops), is *refined*: the lookup goes to the next level, a grid
//! of half the steps (lazily built the same way), up to [`LEVELS`] times; there the cell's
//! error is an eighth or less and the stencil reaches half as far towards the stop. What no
//! level answers is computed exactly. The bound stated and tested
//! (`interpolation_error_is_within_the_bound_between_the_nodes`, at points the check never
//! sees: edge midpoints, quarter points and points off the grid's lines, on the VAH01 mission,
//! its 4.0 V charge variant and Traub's cell) is
//!
//! ```text
//! |q̃ − q| ≤ ERROR_BOUND · q,   |Ṽ_min − V_min| ≤ ERROR_BOUND · V_min,  the same lowest segment
//! ```
//!
//! with [`ERROR_BOUND`] = 10⁻⁶ (the stress is proportional to `q`, so it holds for the stress;
//! 3 µV on a 3 V cell). Measured there: at most 4.4·10⁻⁷ in charge and 1.8·10⁻⁷ in voltage.
//!
//! # Where the exact flight is used
//!
//! The table answers only flights it can guarantee. A flight is computed exactly (the
//! quadrature, and the step march where that stops) when its state is outside the grid
//! (`h < `[`H_MIN`], `ρ > `[`RHO_MAX`]), no level has a valid stencil (the flight may stop,
//! reach the fold or the knee) that passed its check, or the interpolated outcome is within
//! [`MARGIN`] (10⁻⁴ relative, 100 × the bound) of a decision: a segment's end current within it
//! of the cutoff current (the voltage reserve above the cutoff), the end depth of the knee, the
//! DOD of `dod_max`, or the two lowest segment voltages of each other (which segment is the
//! lowest). So the flight that may stop is always flown exactly, and a life's stop reason, stop
//! flight and segment come from the exact path; a life differs from the exact engine's only by
//! the drift of its SOH and resistance under stresses within 10⁻⁶ of the exact ones (tested:
//! within ±1 flight, the same end reason and segment). A new pack's first flight
//! ([`super::segments::Segments::first`]) is always exact.

use std::sync::OnceLock;

/// Grid step in SOH.
pub const DH: f64 = 0.01;
/// Grid step in grown resistance `ρ = r − 1`.
pub const DRHO: f64 = 0.02;
/// Lowest SOH tabulated (below it every flight is exact).
pub const H_MIN: f64 = 0.3;
/// Largest grown resistance tabulated, `r − 1` (above it every flight is exact).
pub const RHO_MAX: f64 = 3.0;
/// A cell is used when its centre's interpolated outcome is within this relative error.
pub const CHECK_TOL: f64 = 2.5e-7;
/// The stated bound on the interpolation error, relative, of the charge and of each segment's
/// end current (module docs).
pub const ERROR_BOUND: f64 = 1e-6;
/// Relative distance to a decision (cutoff current, knee, `dod_max`, the lowest segment) below
/// which a flight is computed exactly.
pub const MARGIN: f64 = 1e-4;

/// Levels of refinement below the first grid (each halves both steps).
pub const LEVELS: u8 = 2;

/// A node: the exact end depths of the segments, `None` when that flight is not answered by
/// the quadrature (it would stop, reach the fold, or end in the knee).
type Node = Option<Box<[f64]>>;

/// A grid point: its node and the check of the cell whose top-left corner it is (the cell of
/// the `ρ = 0` line in the last column).
#[derive(Debug, Clone, Default)]
struct Point {
    node: OnceLock<Node>,
    /// The cell's stencil starts when it passed its check (`None`: no valid stencil, or the
    /// check failed).
    cell: OnceLock<Option<(u32, u32)>>,
}

/// The lazily built table of one mission (module docs): one level of the grid and, built on
/// first need, the next finer one.
#[derive(Debug, Clone)]
pub(super) struct FlightTable {
    level: u8,
    dh: f64,
    drho: f64,
    rows_n: usize,
    cols_n: usize,
    /// Per SOH row, its points (allocated on the row's first use).
    rows: Vec<OnceLock<Box<[Point]>>>,
    /// Whether the resistance enters (a cell resistance): else the table is one line in `h`.
    two_d: bool,
    finer: OnceLock<Box<FlightTable>>,
}

/// Cubic Lagrange weights on nodes `0, 1, 2, 3` at `t ∈ [0, 3]`.
#[inline]
fn weights(t: f64) -> [f64; 4] {
    let (a, b, c, d) = (t, t - 1.0, t - 2.0, t - 3.0);
    [
        -b * c * d / 6.0,
        a * c * d / 2.0,
        -a * b * d / 2.0,
        a * b * c / 6.0,
    ]
}

impl FlightTable {
    /// An empty table; `two_d` when the flight depends on the resistance.
    pub(super) fn new(two_d: bool) -> Self {
        Self::at_level(two_d, 0)
    }

    fn at_level(two_d: bool, level: u8) -> Self {
        let scale = f64::from(1u32 << level);
        let (dh, drho) = (DH / scale, DRHO / scale);
        let rows_n = ((1.0 - H_MIN) / dh).round() as usize;
        let cols_n = (RHO_MAX / drho).round() as usize;
        Self {
            level,
            dh,
            drho,
            rows_n,
            cols_n,
            rows: (0..=rows_n).map(|_| OnceLock::new()).collect(),
            two_d,
            finer: OnceLock::new(),
        }
    }

    #[inline]
    fn point(&self, j: usize, k: usize) -> &Point {
        &self.rows[j].get_or_init(|| (0..=self.cols_n).map(|_| Point::default()).collect())[k]
    }

    /// The node `(j, k)`, computed by `exact(h, ρ)` on first use.
    #[inline]
    fn node<F: Fn(f64, f64) -> Node>(&self, j: usize, k: usize, exact: &F) -> Option<&[f64]> {
        self.point(j, k)
            .node
            .get_or_init(|| exact(1.0 - j as f64 * self.dh, k as f64 * self.drho))
            .as_deref()
    }

    /// The first stencil start of `[j − 1, j − 2, j]` within `0..=last − 3` whose nodes pass
    /// `ok` (the cell `[j, j + 1]` inside it), `None` when none does.
    #[inline]
    fn stencil(j: usize, last: usize, ok: impl Fn(usize) -> bool) -> Option<usize> {
        let top = last.checked_sub(3)?;
        [j.checked_sub(1), j.checked_sub(2), Some(j)]
            .into_iter()
            .flatten()
            .filter(|&s| s <= top && s + 3 > j)
            .find(|&s| (s..s + 4).all(&ok))
    }

    /// The interpolated end depths at `(h, ρ)` into `out`, from this level or a finer one;
    /// `false` when the table cannot answer (outside the grid, an invalid node in every
    /// stencil or a cell that failed its check at every level). `start` is the flight's start
    /// depth, `exact` computes a node.
    pub(super) fn lookup<F: Fn(f64, f64) -> Node>(
        &self,
        h: f64,
        rho: f64,
        start: f64,
        out: &mut [f64],
        exact: &F,
    ) -> bool {
        let u = (1.0 - h) / self.dh;
        if !(u >= 0.0 && u < self.rows_n as f64) {
            return false;
        }
        let j = (u as usize).min(self.rows_n - 1);
        let line = !self.two_d || rho <= 0.0;
        let v = if line { 0.0 } else { rho / self.drho };
        if v.is_nan() || v >= self.cols_n as f64 {
            return false;
        }
        let k = (v as usize).min(self.cols_n - 1);
        if self.answer(j, k, u, v, line, start, out, exact) {
            return true;
        }
        self.level < LEVELS
            && self
                .finer
                .get_or_init(|| Box::new(Self::at_level(self.two_d, self.level + 1)))
                .lookup(h, rho, start, out, exact)
    }

    /// [`Self::lookup`] on this level alone, in cell `(j, k)`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn answer<F: Fn(f64, f64) -> Node>(
        &self,
        j: usize,
        k: usize,
        u: f64,
        v: f64,
        line: bool,
        start: f64,
        out: &mut [f64],
        exact: &F,
    ) -> bool {
        let cell = &self.point(j, if line { self.cols_n } else { k }).cell;
        let stencil = *cell.get_or_init(|| {
            // No valid stencil: remembered, so that the next flight here does not look again.
            let (sj, sk) = self.stencils(j, k, line, exact)?;
            // The check: the exact flight at the cell's centre against the interpolant.
            let (uc, vc) = (j as f64 + 0.5, if line { 0.0 } else { k as f64 + 0.5 });
            let want = exact(1.0 - uc * self.dh, vc * self.drho)?;
            let mut got = vec![0.0; out.len()];
            self.interpolate(uc, vc, sj, sk, line, &mut got, exact);
            // Each end depth within CHECK_TOL of the flight's depth (its charge).
            let scale = CHECK_TOL * (want[want.len() - 1] - start);
            want.iter()
                .zip(&got)
                .all(|(w, g)| (g - w).abs() <= scale)
                .then_some((sj as u32, sk as u32))
        });
        let Some((sj, sk)) = stencil else {
            return false;
        };
        self.interpolate(u, v, sj as usize, sk as usize, line, out, exact);
        true
    }

    /// The stencil starts `(row, column)` of cell `(j, k)` (column unused on the line).
    #[inline]
    fn stencils<F: Fn(f64, f64) -> Node>(
        &self,
        j: usize,
        k: usize,
        line: bool,
        exact: &F,
    ) -> Option<(usize, usize)> {
        if line {
            let sj = Self::stencil(j, self.rows_n, |r| self.node(r, 0, exact).is_some())?;
            return Some((sj, 0));
        }
        // Columns centred first; for each, the rows (the whole 4 × 4 block valid).
        for sk in [k.checked_sub(1), k.checked_sub(2), Some(k)]
            .into_iter()
            .flatten()
        {
            if sk + 3 > self.cols_n || sk + 3 <= k {
                continue;
            }
            if let Some(sj) = Self::stencil(j, self.rows_n, |r| {
                (sk..sk + 4).all(|c| self.node(r, c, exact).is_some())
            }) {
                return Some((sj, sk));
            }
        }
        None
    }

    /// The tensor cubic at grid coordinates `(u, v)` on the stencil `(sj, sk)` (all valid).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn interpolate<F: Fn(f64, f64) -> Node>(
        &self,
        u: f64,
        v: f64,
        sj: usize,
        sk: usize,
        line: bool,
        out: &mut [f64],
        exact: &F,
    ) {
        out.fill(0.0);
        let wh = weights(u - sj as f64);
        let wr = if line {
            [1.0, 0.0, 0.0, 0.0]
        } else {
            weights(v - sk as f64)
        };
        let cols = if line { 1 } else { 4 };
        for (a, &w1) in wh.iter().enumerate() {
            let row = self.rows[sj + a]
                .get_or_init(|| (0..=self.cols_n).map(|_| Point::default()).collect());
            for (b, &w2) in wr[..cols].iter().enumerate() {
                let w = w1 * w2;
                let n = match row[sk + b].node.get() {
                    Some(Some(n)) => n,
                    _ => self.node(sj + a, sk + b, exact).unwrap_or(&[]),
                };
                for (o, y) in out.iter_mut().zip(n) {
                    *o += w * y;
                }
            }
        }
    }
}

#[cfg(test)]
impl FlightTable {
    /// Nodes computed so far, on every level.
    pub(super) fn count_nodes(&self) -> usize {
        self.rows
            .iter()
            .filter_map(|r| r.get())
            .map(|r| r.iter().filter(|p| p.node.get().is_some()).count())
            .sum::<usize>()
            + self.finer.get().map_or(0, |f| f.count_nodes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discharge::presets;
    use crate::input::{MissionSpec, SegmentSpec, SegmentsSpec};
    use crate::lifetime::{LifetimeOptions, StopReason, simulate_with};
    use crate::mission::{AnyMission, DodRef, Segments, SegmentsOutcome};
    use crate::pack::PackSpec;
    use crate::params::ScenarioSpec;
    use crate::resistance::ResistanceSpec;
    use crate::scenario::Scenario;

    /// The committed VAH01 scenario (`examples/evtol-vtc6/scenario.toml`), its charge's CV
    /// voltage set to `cv_v` (a start depth below full for 4.0 and 4.1 V).
    fn vah01(cv_v: Option<f64>) -> (Scenario, Segments) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/evtol-vtc6/scenario.toml"
        );
        let mut spec: ScenarioSpec =
            toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        if let (Some(v), Some(MissionSpec::Segments(m))) = (cv_v, spec.mission.as_mut()) {
            m.charge.as_mut().unwrap().cv_voltage_v = v;
        }
        let s = spec.clone().validate().unwrap();
        let AnyMission::Segments(m) = spec.mission.unwrap().build_without_speed(&s).unwrap() else {
            panic!("a segments mission")
        };
        (s, *m)
    }

    /// Traub's cell (the `electrify_1300` preset) with a cutoff and a cell resistance, three
    /// segments of cell powers `p_hi` / `p_lo` / `p_hi`.
    fn traub(p_hi: f64, p_lo: f64, t_lo: f64, r0: f64, cutoff: f64) -> (Scenario, Segments) {
        let s = ScenarioSpec {
            pack: Some(PackSpec {
                cutoff_voltage_v: Some(cutoff),
                cell_resistance_ohm: Some(r0),
                ..PackSpec::with_cell(1, 1, presets::electrify_1300())
            }),
            ..ScenarioSpec::default()
        }
        .validate()
        .unwrap();
        let spec = SegmentsSpec {
            segment: vec![
                SegmentSpec::power("takeoff", p_hi, 75.0),
                SegmentSpec::power("cruise", p_lo, t_lo),
                SegmentSpec::power("landing", p_hi, 105.0),
            ],
            dod_max: 0.95,
            dod_ref: DodRef::Design,
            power_scale: 1.0,
            charge: None,
            exact_flights: false,
        };
        let m = Segments::new(&spec, &s, None).unwrap();
        (s, m)
    }

    /// The table's flight against the exact one at `(h, r)`: equal (the table did not answer),
    /// or both flown within [`ERROR_BOUND`] in charge and lowest voltage, in the same segment.
    /// The worst relative errors `(charge, voltage)`.
    fn compare(m: &Segments, q0: f64, h: f64, r: f64) -> (f64, f64) {
        match (m.fly(h * q0, r), m.fly_exact(h * q0, r)) {
            (
                SegmentsOutcome::Flew {
                    charge_c: qa,
                    voltage: Some(va),
                },
                SegmentsOutcome::Flew {
                    charge_c: qb,
                    voltage: Some(vb),
                },
            ) => {
                assert_eq!(va.segment, vb.segment, "h {h} r {r}");
                let e = (
                    (qa / qb - 1.0).abs(),
                    (va.min_voltage_v / vb.min_voltage_v - 1.0).abs(),
                );
                assert!(
                    e.0 <= ERROR_BOUND && e.1 <= ERROR_BOUND,
                    "h {h} r {r}: {e:?}"
                );
                e
            }
            (a, b) => {
                assert_eq!(a, b, "h {h} r {r}");
                (0.0, 0.0)
            }
        }
    }

    #[test]
    fn interpolation_error_is_within_the_bound_between_the_nodes() {
        // Between the nodes, where the cell check never looks (edge midpoints and quarter
        // points of the first grid's cells, and points off the grid's lines): every flight the
        // table answers is within ERROR_BOUND (10⁻⁶, relative) of the exact one in charge and
        // lowest voltage, in the same segment. Scanned: VAH01 below 3·10⁻⁷ in charge and
        // 2·10⁻⁷ in voltage.
        let mut worst = (0.0f64, 0.0f64);
        let mut answered = 0;
        let (s, vah) = vah01(None);
        let (_, vah40) = vah01(Some(4.0));
        let (ts, t) = traub(60.0, 20.0, 600.0, 0.03, 2.9);
        for (m, q0) in [
            (&vah, s.battery.capacity_c()),
            (&vah40, s.battery.capacity_c()),
            (&t, ts.battery.capacity_c()),
        ] {
            for a in 0..=40 {
                for b in 0..=24 {
                    let h = 1.0 - DH * (0.25 * f64::from(a) + 0.125 * f64::from(a % 3));
                    let r = 1.0 + DRHO * (0.5 * f64::from(b) + 0.25 * f64::from(b % 2));
                    let e = compare(m, q0, h, r);
                    worst = (worst.0.max(e.0), worst.1.max(e.1));
                    answered += usize::from(e != (0.0, 0.0));
                }
            }
        }
        eprintln!("worst {worst:?}, {answered} answered");
        // The table answers most of them (else the test would test nothing).
        assert!(answered > 1500, "{answered}");
    }

    /// The life of `m` by `fade` with resistance growth.
    fn life(s: &Scenario, m: &Segments) -> crate::lifetime::LifetimeSummary {
        let f = &s.fades[0];
        crate::with_law!(&f.fade, |law| simulate_with(
            &s.battery,
            law,
            f.resistance,
            m,
            &LifetimeOptions::default(),
            None
        ))
    }

    #[test]
    fn the_vah01_lives_from_the_table_are_the_exact_engine_s() {
        // The golden 875 ± 5 flights, and the charge variants of issue 20 (a start depth below
        // full at 4.0 and 4.1 V): within ±1 flight of the exact engine, the same end reason and
        // segment (the interpolation error, 10⁻⁶ of the stress, moves a life by far less).
        for cv in [None, Some(4.0), Some(4.1)] {
            let (s, m) = vah01(cv);
            assert!(m.uses_table());
            let exact = m.clone().with_exact_flights();
            assert!(!exact.uses_table());
            let (a, b) = (life(&s, &m), life(&s, &exact));
            eprintln!("{cv:?}: {} nodes", m.table_nodes());
            assert!(a.cycles.abs_diff(b.cycles) <= 1, "{cv:?}: {a:?} vs {b:?}");
            assert_eq!(a.stop, b.stop, "{cv:?}");
            if cv.is_none() {
                assert!(a.cycles.abs_diff(875) <= 5, "{a:?}");
                assert_eq!(a.stop, StopReason::VoltageCutoff { segment: 2 });
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        #[test]
        fn random_segment_lives_from_the_table_are_the_exact_engine_s(
            p_hi in 30.0f64..70.0, p_lo in 5.0f64..25.0, t_lo in 100.0f64..900.0,
            r0 in 0.0f64..0.06, below in 0.02f64..0.4, alpha in 0.002f64..0.02,
            r_alpha in 0.0f64..0.02,
        ) {
            // Random three-segment missions on Traub's cell, cutoffs `below` V under the fresh
            // pack's lowest voltage, sqrt fade and linear resistance growth: every life within
            // ±1 flight of the exact engine, with the same end reason (and segment).
            let (_, fresh) = traub(p_hi, p_lo, t_lo, r0, 0.5);
            let SegmentsOutcome::Flew { voltage: Some(v0), .. } = fresh.first() else {
                return Ok(());
            };
            let (s, m) = traub(p_hi, p_lo, t_lo, r0, (v0.min_voltage_v - below).max(0.5));
            let law = crate::fade::Sqrt { alpha };
            let res = Some(ResistanceSpec::Linear { alpha: r_alpha }.validate("test").unwrap());
            let opts = LifetimeOptions::with_max_cycles(20_000).unwrap();
            let run = |m: &Segments| simulate_with(&s.battery, &law, res, m, &opts, None);
            let (a, b) = (run(&m), run(&m.clone().with_exact_flights()));
            proptest::prop_assert!(a.cycles.abs_diff(b.cycles) <= 1, "{:?} vs {:?}", a, b);
            proptest::prop_assert_eq!(a.stop, b.stop);
        }
    }
}
