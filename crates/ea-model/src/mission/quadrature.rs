//! The flight of a segments mission by quadrature instead of step by step (see the module docs
//! of [`super::segments`], "Cost").
//!
//! # The march as an integral
//!
//! Within a segment of constant cell power `p` the march advances the fresh-cell depth by
//! `x_{j+1} = x_j + i(x_j) Δt / (3.6 h)` (mAh, `h` the SOH), where `i(x)` solves the power
//! balance `p = i^{1−n} F(x) − i² R` (`R = R0 (r − 1)`). This is the explicit Euler method for
//! the autonomous equation `x' = f(x) = i(x)/(3.6 h)`. Its modified equation
//! `x' = f − (Δt/2) f f' + O(Δt²)` gives the time the march takes from `x_a` to `x` in closed form
//! to first order in `Δt`:
//!
//! ```text
//! τ(x) = 3.6 h ∫_{x_a}^{x} dξ / i(ξ)  +  (Δt/2) ln(i(x)/i(x_a))  + O(Δt²)
//! ```
//!
//! (the second term is what makes the result the march's, not the Δt → 0 limit: about 0.1 s per
//! segment for the VAH01 landing). The end depth of a segment of duration `T` solves `τ(x) = T`.
//!
//! # The integral
//!
//! The depth axis `[0, C]` is cut into panels at the knots of a monotone curve (where `F''`
//! jumps) and at most `C/`[`PANELS`] wide; each panel carries the 4-point Gauss–Legendre nodes
//! and, per node, `H = F^{1/(1−n)}` and `G² = F^{−2/(1−n)}` (computed once per mission). At a
//! node the current is `i = p^{1/(1−n)} G · u(a)` with `a = p^{(1+n)/(1−n)} R G²` and `u(a)` the
//! root of `u^{1−n} − a u² = 1` on the rising branch (`u(0) = 1`), a function of `a` alone for the
//! cell's `n`, tabulated once (cubic Hermite on [`U_TABLE`] intervals of
//! `[0, 0.9 a_crit]`, `a_crit` the fold where the power stops being deliverable; error below
//! 10⁻¹²). So a node costs a multiplication and a table lookup, no power, no Newton iteration.
//! A whole panel is integrated by Gauss (degree 7 exact); the panel where a segment ends, and the
//! one where it starts, by the cubic through the panel's four nodes, on which Newton's method
//! solves `τ(x) = T` without new evaluations. The end state's current is then computed exactly.
//!
//! # When the step march is used instead
//!
//! The quadrature answers only flights that fly. A flight that would stop (a segment ending
//! above the cutoff current, beyond the capacity, or near the fold: `a ≥ 0.9 a_crit` at a node),
//! is flown again by the step march, so the stop, its segment, time and voltage are exactly the
//! march's. It is not used at all (every flight is marched) for a rate-aware cell (its `F`
//! depends on the current), a curve that is not monotone or not positive on `[0, C]`, or a step
//! longer than 1 s (`steps_per_hour` < 3600: the `O(Δt²)` term is then no longer negligible, and
//! the march is cheap anyway).

use crate::discharge::CurveModel;

/// Panels per capacity at least (each at most `C/PANELS` wide).
pub const PANELS: usize = 16;
/// Intervals of the table of `u(a)`.
pub const U_TABLE: usize = 2048;
/// Longest step of the march the quadrature reproduces, s.
pub const MAX_STEP_S: f64 = 1.0;

/// Gauss–Legendre abscissae and weights on `[−1, 1]`.
pub(crate) const GL_T: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
pub(crate) const GL_W: [f64; 4] = [
    0.347_854_845_137_453_8,
    0.652_145_154_862_546_2,
    0.652_145_154_862_546_2,
    0.347_854_845_137_453_8,
];

/// Per segment: `p`, `p^{−1/(1−n)}`, `p^{1/(1−n)}`, `p^{(1+n)/(1−n)}`.
#[derive(Debug, Clone, Copy)]
struct SegmentPowers {
    p: f64,
    s: f64,
    pow: f64,
    k: f64,
}

/// The precomputed quadrature of one mission on one cell.
#[derive(Debug, Clone)]
pub(super) struct Quadrature {
    inv_1mn: f64,
    /// Panel boundaries, mAh (`P + 1`, from 0 to the capacity).
    bounds: Vec<f64>,
    /// Per node (panel-major): `[w · half-width · H, H, G²]`.
    nodes: Vec<[f64; 3]>,
    /// Monomial coefficients of the Lagrange basis on the Gauss nodes: `lagrange[j][d]`.
    lagrange: [[f64; 4]; 4],
    /// `1/u(a)` per table interval, as a cubic in the interval's local coordinate.
    table: Vec<[f64; 4]>,
    inv_da: f64,
    a_top: f64,
    powers: Vec<SegmentPowers>,
    dt_half_s: f64,
}

/// What a flight by quadrature gives: charge (A·s per cell), lowest voltage and its segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Flown {
    pub charge_as: f64,
    pub min_voltage_v: f64,
    pub min_segment: u16,
}

/// `u(a)` on the rising branch, Newton from `u`.
fn solve_u(a: f64, n: f64, mut u: f64) -> f64 {
    for _ in 0..60 {
        let g = u.powf(1.0 - n) - a * u * u - 1.0;
        let dg = (1.0 - n) * u.powf(-n) - 2.0 * a * u;
        let du = -g / dg;
        u += du;
        if du.abs() <= 1e-16 * u {
            break;
        }
    }
    u
}

fn lagrange_monomials() -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (j, row) in out.iter_mut().enumerate() {
        // Π_{i≠j} (t − t_i)/(t_j − t_i), expanded.
        let mut c = [1.0, 0.0, 0.0, 0.0];
        let mut deg = 0;
        for (i, &ti) in GL_T.iter().enumerate() {
            if i == j {
                continue;
            }
            let scale = 1.0 / (GL_T[j] - ti);
            let mut next = [0.0; 4];
            for d in 0..=deg {
                next[d + 1] += c[d] * scale;
                next[d] -= c[d] * ti * scale;
            }
            c = next;
            deg += 1;
        }
        *row = c;
    }
    out
}

impl Quadrature {
    /// The quadrature of `curve` (exponent `n`, capacity `cap_mah`) for segments of cell powers
    /// `powers_w`, reproducing a march of step `dt_s`; `None` when it does not apply (module
    /// docs).
    pub(super) fn new(
        curve: &CurveModel,
        n: f64,
        cap_mah: f64,
        powers_w: &[f64],
        dt_s: f64,
        monotone_table: bool,
    ) -> Option<Self> {
        if dt_s > MAX_STEP_S || !monotone_table || cap_mah.is_nan() || cap_mah <= 0.0 {
            return None;
        }
        let inv_1mn = 1.0 / (1.0 - n);
        // Panel boundaries: the curve's knots inside (0, C), then at most C/PANELS wide.
        let mut cuts = vec![0.0];
        if let CurveModel::Monotone(m) = curve {
            cuts.extend(
                m.d_mah()
                    .iter()
                    .copied()
                    .filter(|&x| x > 0.0 && x < cap_mah),
            );
        }
        cuts.push(cap_mah);
        let width = cap_mah / PANELS as f64;
        let mut bounds = vec![0.0];
        for w in cuts.windows(2) {
            let len = w[1] - w[0];
            if len <= 1e-9 * cap_mah {
                continue;
            }
            let parts = (len / width).ceil().max(1.0) as usize;
            for k in 1..=parts {
                bounds.push(if k == parts {
                    w[1]
                } else {
                    w[0] + len * k as f64 / parts as f64
                });
            }
        }
        let mut nodes = Vec::with_capacity(4 * (bounds.len() - 1));
        let mut hint = usize::MAX;
        for w in bounds.windows(2) {
            let half = 0.5 * (w[1] - w[0]);
            for (t, wt) in GL_T.iter().zip(GL_W) {
                let f = curve.eval_hint(w[0] + half * (1.0 + t), &mut hint);
                if !(f > 0.0 && f.is_finite()) {
                    return None;
                }
                let h = f.powf(inv_1mn);
                nodes.push([wt * half * h, h, 1.0 / (h * h)]);
            }
        }
        // u(a) from 0 to 0.9 of the fold a_crit = (1−n)/((1+n) u_c²), u_c^{1−n} = 2/(1+n).
        let u_c = (2.0 / (1.0 + n)).powf(inv_1mn);
        let a_top = 0.9 * (1.0 - n) / ((1.0 + n) * u_c * u_c);
        let da = a_top / U_TABLE as f64;
        let mut u = 1.0;
        let mut vm = Vec::with_capacity(U_TABLE + 1);
        for k in 0..=U_TABLE {
            let a = da * k as f64;
            u = solve_u(a, n, u);
            let dphi = (1.0 - n) * u.powf(-n) - 2.0 * a * u;
            // V = 1/u, dV/da = −1/φ'(u).
            vm.push((1.0 / u, -da / dphi));
            let du = u * u / dphi;
            u += du * da;
        }
        let table = vm
            .windows(2)
            .map(|w| {
                let ((v0, m0), (v1, m1)) = (w[0], w[1]);
                [
                    v0,
                    m0,
                    3.0 * (v1 - v0) - 2.0 * m0 - m1,
                    2.0 * (v0 - v1) + m0 + m1,
                ]
            })
            .collect();
        let powers = powers_w
            .iter()
            .map(|&p| SegmentPowers {
                p,
                s: p.powf(-inv_1mn),
                pow: p.powf(inv_1mn),
                k: p.powf((1.0 + n) * inv_1mn),
            })
            .collect();
        Some(Self {
            inv_1mn,
            bounds,
            nodes,
            lagrange: lagrange_monomials(),
            table,
            inv_da: 1.0 / da,
            a_top,
            powers,
            dt_half_s: 0.5 * dt_s,
        })
    }

    /// `1/u(a)`, for `0 ≤ a < a_top`.
    #[inline]
    fn inv_u(&self, a: f64) -> f64 {
        let s = a * self.inv_da;
        let k = (s as usize).min(U_TABLE - 1);
        let t = s - k as f64;
        let [c0, c1, c2, c3] = self.table[k];
        c0 + t * (c1 + t * (c2 + t * c3))
    }

    /// Gauss integral of `1/i` over panel `k` at `kappa = p^{(1+n)/(1−n)} R` (without the factor
    /// `p^{−1/(1−n)}`) and the nodes' `1/u`; `None` near the fold.
    #[inline]
    fn panel(&self, k: usize, kappa: f64) -> Option<(f64, [f64; 4])> {
        let mut v = [0.0; 4];
        let mut sum = 0.0;
        for (j, node) in self.nodes[4 * k..4 * k + 4].iter().enumerate() {
            let a = kappa * node[2];
            if a >= self.a_top {
                return None;
            }
            v[j] = self.inv_u(a);
            sum += node[0] * v[j];
        }
        Some((sum, v))
    }

    /// Monomial coefficients (in the panel coordinate `τ ∈ [−1, 1]`) of the cubic through the
    /// values `1/i` at the four nodes of panel `k`.
    #[inline]
    fn cubic(&self, k: usize, s: f64, v: &[f64; 4]) -> [f64; 4] {
        let mut c = [0.0; 4];
        for (j, (l, node)) in self.lagrange.iter().zip(&self.nodes[4 * k..]).enumerate() {
            let q = s * node[1] * v[j];
            for d in 0..4 {
                c[d] += q * l[d];
            }
        }
        c
    }

    /// The exact current of segment `seg` at depth `x` (`f = F(x)`) and grown resistance `rp`
    /// (Ω), `None` near the fold: what the flight computes at a segment's end.
    #[inline]
    pub(super) fn end_current(&self, seg: usize, f: f64, rp: f64) -> Option<f64> {
        self.current(f, &self.powers[seg], rp)
    }

    /// The exact current at depth `x` (`f = F(x)`), `None` near the fold.
    #[inline]
    fn current(&self, f: f64, sp: &SegmentPowers, rp: f64) -> Option<f64> {
        if !(f > 0.0 && f.is_finite()) {
            return None;
        }
        let g = f.powf(-self.inv_1mn);
        let a = sp.k * rp * g * g;
        if a >= self.a_top {
            return None;
        }
        Some(sp.pow * g / self.inv_u(a))
    }

    /// One flight at SOH `h` and grown resistance `rp = R0 (r − 1)`, Ω: segments of durations
    /// `durations_s` and cutoff currents `i_lim`, from the fresh depth `start_mah` (0 for a
    /// full pack; the energy window of a charge, [`crate::charge`]). `None` when the flight would stop or the
    /// quadrature does not apply to it (then the caller marches it). Each segment's end current
    /// depth (mAh) is written to `ends` when given ([`super::segment_table`] tabulates them).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn fly(
        &self,
        curve: &CurveModel,
        h: f64,
        rp: f64,
        durations_s: &[f64],
        i_lim: &[f64],
        start_mah: f64,
        mut ends: Option<&mut [f64]>,
    ) -> Option<Flown> {
        let c = 3.6 * h;
        let last = self.bounds.len() - 1;
        let mut x = start_mah;
        let mut k = 0usize;
        let mut hint = usize::MAX;
        let mut f = curve.eval_hint(start_mah, &mut hint);
        let mut min_v = f64::INFINITY;
        let mut min_seg = 0u16;
        for (seg, ((sp, &t_seg), &lim)) in
            self.powers.iter().zip(durations_s).zip(i_lim).enumerate()
        {
            let i_a = self.current(f, sp, rp)?;
            let kappa = sp.k * rp;
            while k + 1 < last && self.bounds[k + 1] <= x {
                k += 1;
            }
            let ka = k;
            let half_of = |k: usize| 0.5 * (self.bounds[k + 1] - self.bounds[k]);
            let (mut full, mut v) = self.panel(k, kappa)?;
            full *= sp.s;
            let tau_a = (x - self.bounds[k]) / half_of(k) - 1.0;
            let cub = self.cubic(k, sp.s, &v);
            let mut acc = -half_of(k) * integral(&cub, tau_a);
            // First panel whose end the march reaches after T, ignoring the (positive) ln term.
            while c * (acc + full) < t_seg {
                acc += full;
                k += 1;
                if k == last {
                    return None;
                }
                let (s, vv) = self.panel(k, kappa)?;
                full = s * sp.s;
                v = vv;
            }
            // The ln term can only move the end back.
            let mut cub = self.cubic(k, sp.s, &v);
            while k > ka {
                let q0 = value(&cub, -1.0);
                if q0.is_nan() || q0 <= 0.0 {
                    return None;
                }
                if c * acc - self.dt_half_s * (q0 * i_a).ln() < t_seg {
                    break;
                }
                k -= 1;
                let (s, vv) = self.panel(k, kappa)?;
                full = s * sp.s;
                acc -= full;
                cub = self.cubic(k, sp.s, &vv);
            }
            let half = half_of(k);
            let lo = if k == ka { tau_a } else { -1.0 };
            // φ(τ) = c (acc + half P(τ)) − (Δt/2) ln(Q(τ) i_a) − T, increasing on [lo, 1].
            let phi = |tau: f64| -> Option<(f64, f64)> {
                let q = value(&cub, tau);
                if q.is_nan() || q <= 0.0 {
                    return None;
                }
                let dq = slope(&cub, tau);
                Some((
                    c * (acc + half * integral(&cub, tau))
                        - self.dt_half_s * (q * i_a).ln()
                        - t_seg,
                    c * half * q - self.dt_half_s * dq / q,
                ))
            };
            // Start from the root without the ln term (linear in the integral), then Newton.
            let (i_lo, i_hi) = (half * integral(&cub, lo), half * integral(&cub, 1.0));
            let want = t_seg / c - acc;
            let mut tau = if i_hi > i_lo {
                (lo + (1.0 - lo) * (want - i_lo) / (i_hi - i_lo)).clamp(lo, 1.0)
            } else {
                1.0
            };
            for _ in 0..30 {
                let (g, dg) = phi(tau)?;
                if dg.is_nan() || dg <= 0.0 {
                    return None;
                }
                let next = (tau - g / dg).clamp(lo, 1.0);
                let done = (next - tau).abs() <= 1e-12;
                tau = next;
                if done {
                    break;
                }
            }
            x = self.bounds[k] + half * (1.0 + tau);
            f = curve.eval_hint(x, &mut hint);
            let i_b = self.current(f, sp, rp)?;
            if i_b > lim {
                return None;
            }
            if let Some(e) = ends.as_deref_mut() {
                e[seg] = x;
            }
            let volts = sp.p / i_b;
            if volts < min_v {
                min_v = volts;
                min_seg = seg as u16;
            }
        }
        Some(Flown {
            charge_as: c * (x - start_mah),
            min_voltage_v: min_v,
            min_segment: min_seg,
        })
    }
}

/// `Q(τ)`.
#[inline]
fn value(c: &[f64; 4], t: f64) -> f64 {
    c[0] + t * (c[1] + t * (c[2] + t * c[3]))
}

/// `Q'(τ)`.
#[inline]
fn slope(c: &[f64; 4], t: f64) -> f64 {
    c[1] + t * (2.0 * c[2] + t * 3.0 * c[3])
}

/// `∫_{−1}^{τ} Q`.
#[inline]
fn integral(c: &[f64; 4], t: f64) -> f64 {
    let p = |t: f64| t * (c[0] + t * (c[1] / 2.0 + t * (c[2] / 3.0 + t * c[3] / 4.0)));
    p(t) - p(-1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_of_u_solves_its_equation() {
        let curve = CurveModel::Rational(crate::discharge::Rational::from_array([
            4.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]));
        for n in [0.0, 0.03, 0.0675, 0.2] {
            let q = Quadrature::new(&curve, n, 1000.0, &[1.0], 1.0, true).unwrap();
            let mut worst = 0.0f64;
            for k in 0..10_000 {
                let a = q.a_top * (f64::from(k) + 0.37) / 10_000.0;
                let u = 1.0 / q.inv_u(a);
                worst = worst.max((u.powf(1.0 - n) - a * u * u - 1.0).abs());
            }
            assert!(worst < 1e-12, "n = {n}: {worst:e}");
        }
    }

    #[test]
    fn the_cubic_integrates_a_cubic_exactly() {
        // Lagrange basis on the Gauss nodes reproduces 1 + 2τ − τ³ and its integral.
        let l = lagrange_monomials();
        let g = |t: f64| 1.0 + 2.0 * t - t * t * t;
        let mut c = [0.0; 4];
        for (j, row) in l.iter().enumerate() {
            for d in 0..4 {
                c[d] += g(GL_T[j]) * row[d];
            }
        }
        for t in [-1.0, -0.3, 0.5, 1.0] {
            assert!((value(&c, t) - g(t)).abs() < 1e-14);
            let want = (t + t * t - t.powi(4) / 4.0) - (-1.0 + 1.0 - 0.25);
            assert!((integral(&c, t) - want).abs() < 1e-14);
            assert!((slope(&c, t) - (2.0 - 3.0 * t * t)).abs() < 1e-13);
        }
    }
}
