//! Closed-form full-discharge lifetime: the result of [`crate::lifetime::simulate`] with
//! [`FullDischarge`] in O(1) work (O(log(1/SOH_eol)) for the linear law), cycle for cycle.
//!
//! # Equations
//!
//! At constant C-rate stress `s` and usable fraction `u` the engine flies cycle `n = 1, 2, …` with
//! capacity `Q(n) = Q0 (1 − s S(n−1))`, where `S(m) = Σ_{k≤m} d(k)` is the cumulative unit fade of
//! the law ([`crate::fade`], Eq. 16–18):
//!
//! ```text
//! linear     d(k) = α                      S(m) = α m
//! sqrt       d(k) = α/(2√k)                S(m) = (α/2) H(m),  H(m) = Σ_{k≤m} k^{-1/2}
//! sqrt-exp   d(k) = α/(2√k) + c r^k        S(m) = (α/2) H(m) + c r (r^m − 1)/(r − 1)
//!            (c = α4/β, r = e^{1/β})
//! ```
//!
//! The life ends after `N` cycles, the smallest `m ≥ 1` with `Q(m+1) < SOH_eol Q0`, i.e.
//! `s S(m) > B` with the fade budget `B = 1 − fl(SOH_eol Q0)/Q0` (the strict `<` of the engine
//! becomes a strict `>` here), unless the cap `max_cycles` comes first (`N > max_cycles`: stop
//! [`StopReason::CycleCap`] after `max_cycles` cycles). The totals are
//!
//! ```text
//! T(N) = Σ_{n≤N} Q(n)/Q0 = N − s C(N−1),   C(M) = Σ_{n≤M} S(n) = (M+1) S(M) − Σ_{k≤M} k d(k)
//! charge = u Q0 T,   endurance E = u Q0 T / I,   range = v E
//! ```
//!
//! with `Σ k d(k) = (α/2) G(M)` for the √n term, `G(M) = Σ_{k≤M} √k`, and geometric and
//! arithmetico-geometric series for the exponential term.
//!
//! `H` and `G` are summed directly below 64 terms and otherwise by Euler–Maclaurin summation
//! (DLMF §2.10(i), §25.2(iii) for the constants; Abramowitz & Stegun 23.1.30):
//!
//! ```text
//! H(m) = ζ(½)  + 2√m        + ½ m^{-1/2} − m^{-3/2}/24 + m^{-7/2}/384 − m^{-11/2}/1024 + …
//! G(m) = ζ(−½) + ⅔ m^{3/2} + ½ m^{1/2}  + m^{-1/2}/24 − m^{-5/2}/1920 + m^{-9/2}/9216 − …
//! ```
//!
//! with `ζ(½) = −1.4603545088095868` and `ζ(−½) = −ζ(3/2)/(4π) = −0.20788622497735457`
//! (DLMF 25.4.1 and 25.6; the terms kept make the truncation error below 10⁻¹⁹ for m ≥ 64).
//!
//! `N` is found from the asymptotic inverse (`√N ≈ B/(sα) − ζ(½)/2` for the √n law; a
//! safeguarded Newton iteration on the continuous `S` for sqrt-exp), then corrected to the exact
//! integer by evaluating the partial sums at the neighbouring integers.
//!
//! # Matching the loop's floating point
//!
//! The goal is the *same* summary as the loop, not only the same mathematics:
//!
//! * **linear**: every cycle subtracts the same `x = fl(Q0 fl(α s))`, and within a binade of
//!   `Q` the rounding of `Q − x` is the same every cycle, so the loop drifts by up to half an ulp
//!   per cycle from the exact arithmetic series (10⁻¹¹ relative after 10⁵ cycles). The closed form
//!   therefore replays the loop's capacities exactly: within a binade `[2^e, 2^{e+1})` the loop
//!   subtracts `x` rounded to a multiple of the ulp, so many cycles are one integer step; each
//!   binade crossing is one literal loop step. Cycle count, final capacity and `θ` are bit-equal
//!   to the loop's; the work is O(number of binades between Q0 and the threshold).
//! * **sqrt-exp**: the engine's cursor ([`crate::fade::SqrtExpCursor`]) advances `e^{n/β}` by
//!   multiplication in blocks of 16 cycles, so its exponential is `c·r̃·σ^j·p_k` for cycle
//!   `n = 16j + k + 1`, with the floating-point constants `r̃ = fl(e^{1/β})`, `p_k` (r̃^k by
//!   repeated products) and `σ = fl(p_15 r̃)`. Those constants carry a systematic relative error of
//!   up to `n·ε` at cycle `n`; the closed form sums the same block geometric series with the same
//!   constants, so that only unbiased rounding noise is left between the two.
//! * **the boundary**: the loop's capacity differs from the exact value by accumulated rounding,
//!   bounded (first order) by `δ(N) = 2^-51 [(N + 256) + (N/16 + 256) s S(N)]` of `Q0` (half an
//!   ulp per subtraction, and for sqrt-exp the exponential's block products, with a 4× margin and
//!   room for the closed form's own error; the second term is dropped without an exponential).
//!   Replaying a few cycles around the boundary cannot reproduce rounding accumulated since
//!   cycle 1, so when `s S(N) − B` or `s S(N−1) − B` (or, for a cap, `s S(max_cycles) − B`) is
//!   within `δ` of zero, the decision is handed to the loop itself ([`simulate`]), whose summary
//!   is then returned. For the √n laws this happens with probability about `8 ε N²/B` per
//!   lifetime (≈ 4·10⁻⁷ at the paper's 7000 cycles, ≈ 10⁻² at 10⁶). Beyond
//!   [`FALLBACK_MAX_CYCLES`] cycles the loop is never run: the exact value decides, and the
//!   loop's own rounding may then differ by one cycle in such near-ties. The linear law needs no
//!   fallback (it is replayed exactly) except on an exact rounding tie of `x` (never in practice).
//!
//! Totals agree with the loop to its summation rounding (≈ √N ε; 10⁻¹³ relative in practice).
//! The engine adds identical flights when nothing fades, where its sum drifts by up to `N ε/2`
//! relative; the closed form returns the correctly rounded product instead. `eol_fraction` is a
//! ratio of the last-cycle margin to the last decrement and agrees to ≈ `δ/(s d(N))` (10⁻⁹) for
//! the √n laws (bit-equal for linear).
//!
//! # Domain
//!
//! Zero fade (all α = 0, or `s = 0`) stops at the cycle cap in O(1) whatever `max_cycles`
//! (audit finding F13). Inputs the engine's validated constructors never produce — a non-finite
//! or negative stress with the linear law, a non-finite usable fraction, a subnormal or
//! non-finite capacity — are handed to the loop unchanged. The analysis assumes the per-cycle
//! fade is far above an ulp of the capacity (true below ≈ 10¹² cycles), so that the loop's
//! rounding is unbiased.

use crate::battery::Battery;
use crate::fade::{Fade, Linear, Sqrt, SqrtExp};
use crate::lifetime::{Flown, Life, LifetimeOptions, LifetimeSummary, StopReason, simulate};
use crate::mission::full_discharge::FullDischarge;

/// `ζ(½)` (DLMF 25.2, numerical value).
pub const ZETA_HALF: f64 = -1.460_354_508_809_586_8;
/// `ζ(−½) = −ζ(3/2)/(4π)` (DLMF 25.4.1).
pub const ZETA_MINUS_HALF: f64 = -0.207_886_224_977_354_57;

/// Lifetimes whose boundary decision is within the loop's rounding bound are handed to the loop
/// only up to this many cycles (≈ 10 ms of loop); beyond, the exact value decides.
pub const FALLBACK_MAX_CYCLES: u64 = 1 << 22;

/// Below this many terms `H` and `G` are summed directly.
const DIRECT_MAX: u64 = 64;
/// Block length of [`crate::fade::SqrtExpCursor`]; checked by a test against the cursor.
const CURSOR_BLOCK: u64 = 16;

// Euler–Maclaurin coefficients B_8/8! · (s)_7 for s = ½ and s = −½.
const H_C4: f64 = 135_135.0 / 154_828_800.0;
const G_C4: f64 = 10_395.0 / 154_828_800.0;

/// `H(m) = Σ_{k=1}^{m} k^{-1/2}`, the generalised harmonic number of order ½.
pub fn half_harmonic(m: u64) -> f64 {
    if m < DIRECT_MAX {
        (1..=m).rev().map(|k| 1.0 / (k as f64).sqrt()).sum()
    } else {
        let r = (m as f64).sqrt();
        let t = 1.0 / r;
        let (t2, t4) = (t * t, t * t * t * t);
        let corr =
            t * (0.5 + t2 * (-1.0 / 24.0 + t4 * (1.0 / 384.0 + t4 * (-1.0 / 1024.0 + t4 * H_C4))));
        2.0 * r + (ZETA_HALF + corr)
    }
}

/// `G(m) = Σ_{k=1}^{m} √k`.
pub fn sqrt_sum(m: u64) -> f64 {
    if m < DIRECT_MAX {
        (1..=m).map(|k| (k as f64).sqrt()).sum()
    } else {
        let mf = m as f64;
        let r = mf.sqrt();
        let t = 1.0 / r;
        let t4 = t * t * t * t;
        let corr = t * (1.0 / 24.0 + t4 * (-1.0 / 1920.0 + t4 * (1.0 / 9216.0 - t4 * G_C4)));
        (2.0 / 3.0) * mf * r + 0.5 * r + (ZETA_MINUS_HALF + corr)
    }
}

/// The exponential term of sqrt-exp as the cursor computes it (see the module docs).
#[derive(Debug, Clone, Copy)]
struct ExpTerm {
    /// `c·r̃`.
    cr: f64,
    /// `σ − 1`, exact in floating point for σ ∈ [½, 2^53).
    h: f64,
    /// `ln σ`.
    lambda: f64,
    /// `p_k`, k = 0…15.
    #[cfg(test)]
    p: [f64; 16],
    /// `P_K = Σ_{k<K} p_k`, K = 0…16.
    pk: [f64; 17],
    /// `R_K = Σ_{K'≤K} P_{K'}`, K = 0…15.
    rk: [f64; 16],
    /// Exact-arithmetic constant `c e^{1/β}/expm1(1/β)` and `1/β` for the Newton search.
    a_exact: f64,
    inv_beta: f64,
}

impl ExpTerm {
    /// `None` when the law has no exponential term (its cursor then adds exactly 0).
    fn new(law: &SqrtExp) -> Option<Self> {
        if law.alpha_exp == 0.0 {
            return None;
        }
        let coef = law.alpha_exp / law.beta;
        let ratio = (1.0 / law.beta).exp();
        let mut p = [1.0; 16];
        for k in 1..16 {
            p[k] = p[k - 1] * ratio;
        }
        let step = p[15] * ratio;
        let mut pk = [0.0; 17];
        for k in 0..16 {
            pk[k + 1] = pk[k] + p[k];
        }
        let mut rk = [0.0; 16];
        let mut acc = 0.0;
        for k in 0..16 {
            acc += pk[k];
            rk[k] = acc;
        }
        let h = step - 1.0;
        let inv_beta = 1.0 / law.beta;
        Some(Self {
            cr: coef * ratio,
            h,
            lambda: h.ln_1p(),
            #[cfg(test)]
            p,
            pk,
            rk,
            a_exact: coef * ratio / inv_beta.exp_m1(),
            inv_beta,
        })
    }

    /// `(σ^j − 1, Σ_{i<j} σ^i)`.
    #[inline]
    fn geo(&self, j: f64) -> (f64, f64) {
        if self.h == 0.0 {
            (0.0, j)
        } else {
            // exp is cheaper than exp_m1 and loses under 2 bits of σ^j − 1 once σ^j ≥ 2.
            let z = j * self.lambda;
            let e1 = if z >= std::f64::consts::LN_2 {
                z.exp() - 1.0
            } else {
                z.exp_m1()
            };
            (e1, e1 / self.h)
        }
    }

    /// The cursor's decrement of cycle `n ≥ 1`.
    #[cfg(test)]
    fn at(&self, n: u64) -> f64 {
        let (j, k) = ((n - 1) / CURSOR_BLOCK, ((n - 1) % CURSOR_BLOCK) as usize);
        let (e1, _) = self.geo(j as f64);
        self.cr * (e1 + 1.0) * self.p[k]
    }

    /// `Σ_{n≤m}` of the decrements.
    #[inline]
    fn sum(&self, m: u64) -> f64 {
        let (j, k) = (m / CURSOR_BLOCK, (m % CURSOR_BLOCK) as usize);
        let (e1, g0) = self.geo(j as f64);
        self.cr * (self.pk[16] * g0 + (e1 + 1.0) * self.pk[k])
    }

    /// `Σ_{n≤m} sum(n)`.
    fn cum(&self, m: u64) -> f64 {
        let (j, k) = (m / CURSOR_BLOCK, (m % CURSOR_BLOCK) as usize);
        let jf = j as f64;
        let (e1, g0) = self.geo(jf);
        let sg0 = if self.h == 0.0 {
            jf * (jf - 1.0) / 2.0
        } else {
            (g0 - jf) / self.h
        };
        let p16 = self.pk[16];
        self.cr
            * (16.0 * p16 * sg0
                + self.rk[15] * g0
                + (k as f64 + 1.0) * p16 * g0
                + (e1 + 1.0) * self.rk[k])
    }

    /// Exact-arithmetic `Σ_{k≤x} c e^{k/β}` at real `x`, and its derivative.
    #[inline]
    fn smooth(&self, x: f64) -> (f64, f64) {
        // An estimate only: exp − 1 is accurate enough and cheaper than exp_m1.
        let e = (x * self.inv_beta).exp();
        (self.a_exact * (e - 1.0), self.a_exact * self.inv_beta * e)
    }
}

/// The √n-family law: `d(k) = (α/2) k^{-1/2} + exp term`, at stress `s`.
struct SqrtFamily {
    half_alpha: f64,
    exp: Option<ExpTerm>,
    s: f64,
}

impl SqrtFamily {
    /// `S(m)`.
    #[inline]
    fn cum_fade(&self, m: u64) -> f64 {
        let sq = self.half_alpha * half_harmonic(m);
        match &self.exp {
            Some(e) => sq + e.sum(m),
            None => sq,
        }
    }
    /// `C(M) = Σ_{n≤M} S(n)`.
    fn cum_cum_fade(&self, m: u64) -> f64 {
        let sq = self.half_alpha * ((m as f64 + 1.0) * half_harmonic(m) - sqrt_sum(m));
        match &self.exp {
            Some(e) => sq + e.cum(m),
            None => sq,
        }
    }
    /// Boundary-decision margin `δ(m)` (module docs), given `s S(m) ≥ s S_exp(m)`.
    fn delta(&self, m: u64, s_cum_fade: f64) -> f64 {
        let mf = m as f64;
        let exp = if self.exp.is_some() { s_cum_fade } else { 0.0 };
        2f64.powi(-51) * ((mf + 256.0) + (mf / 16.0 + 256.0) * exp)
    }
    /// Real-valued estimate of `N`: the root of the continuous `s S(x) = b`.
    fn estimate(&self, b: f64) -> f64 {
        let sa = 2.0 * self.half_alpha * self.s;
        // √n part alone: √x + 1/(4√x) = y.
        let x_sqrt = |b: f64| {
            if sa <= 0.0 {
                return f64::INFINITY;
            }
            let y = b / sa - ZETA_HALF / 2.0;
            if y <= 1.0 {
                return 1.0;
            }
            let r = 0.5 * (y + (y * y - 1.0).sqrt());
            r * r
        };
        let Some(e) = &self.exp else {
            return x_sqrt(b);
        };
        let a = self.s * e.a_exact;
        let x_exp = |b: f64| (b / a).ln_1p() / e.inv_beta;
        let g = |x: f64| {
            let (ge, dge) = e.smooth(x);
            let r = x.sqrt();
            (
                sa * (r + ZETA_HALF / 2.0 + 0.25 / r) + self.s * ge - b,
                sa * (0.5 / r - 0.125 / (x * r)) + self.s * dge,
            )
        };
        // Each part is increasing and non-negative, so the root lies below the first point where
        // one part alone reaches b; the bracket tightens as Newton's iterates fall on each side.
        let mut lo = 1.0;
        let mut hi = x_sqrt(b).min(x_exp(b)).max(lo);
        if !hi.is_finite() {
            return f64::NAN;
        }
        let mut x = hi;
        for _ in 0..100 {
            let (gx, dg) = g(x);
            if gx > 0.0 {
                hi = x;
            } else {
                lo = x;
            }
            let mut nx = x - gx / dg;
            if !(nx > lo && nx < hi) {
                nx = 0.5 * (lo + hi);
            }
            // Quadratic convergence: after a step below 2 cycles the error is ≪ 1 cycle, and
            // `locate` corrects to the exact integer anyway.
            let done = (nx - x).abs() < 2.0 || hi - lo < 0.5;
            x = nx;
            if done {
                break;
            }
        }
        x
    }
}

/// What a closed form found, as fractions of `Q0`.
struct Outcome {
    cycles: u64,
    stop: StopReason,
    /// `Σ_{n≤cycles} Q(n)/Q0`.
    sum_soh: f64,
    /// `Q(cycles)/Q0`, the capacity at the start of the last flight.
    last_soh: f64,
    /// `Q(cycles+1)/Q0`.
    final_soh: f64,
    eol_fraction: f64,
}

/// Where the boundary of an increasing `f` lies, from [`locate`].
enum Found {
    /// `N` (smallest `m ≥ 1` with `f(m) > 0`), `f(N)` and `f(N−1)`.
    At(u64, f64, f64),
    /// `f(limit) ≤ 0`: no boundary up to the limit.
    Beyond,
}

/// The boundary of the increasing `f` (with `f(0) = f0 < 0`) up to `limit ≥ 1`, searched from
/// the estimate `x`: a few unit steps, then doubling and bisection (O(log) evaluations at
/// worst). `None` when `f` is not finite there.
fn locate(f: impl Fn(u64) -> f64, f0: f64, x: f64, limit: u64) -> Option<Found> {
    let at = |m: u64| if m == 0 { f0 } else { f(m) };
    let finite = |v: f64| v.is_finite().then_some(v);
    let mut m = if x >= 1.0 {
        (x.ceil() as u64).min(limit)
    } else {
        1
    };
    let mut fm = finite(f(m))?;
    for _ in 0..4 {
        if fm > 0.0 {
            let fp = finite(at(m - 1))?;
            if fp <= 0.0 {
                return Some(Found::At(m, fm, fp));
            }
            m -= 1;
            fm = fp;
        } else {
            if m == limit {
                return Some(Found::Beyond);
            }
            m += 1;
            fm = finite(f(m))?;
        }
    }
    let (mut lo, mut hi) = if fm > 0.0 {
        let mut d = 1u64;
        loop {
            let lo = m.saturating_sub(d);
            if finite(at(lo))? <= 0.0 {
                break (lo, m);
            }
            d = d.saturating_mul(2);
        }
    } else {
        let mut d = 1u64;
        loop {
            let hi = m.saturating_add(d).min(limit);
            if finite(f(hi))? > 0.0 {
                break (m, hi);
            }
            if hi == limit {
                return Some(Found::Beyond);
            }
            d = d.saturating_mul(2);
        }
    };
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if finite(f(mid))? > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(Found::At(hi, finite(f(hi))?, finite(at(lo))?))
}

/// The √n-family lifetime, or `Err(cycles the loop would need)` when the boundary decision is
/// within the loop's rounding bound (never with `exact`, which decides by the exact value) or the
/// partial sums are not finite (`u64::MAX`).
fn sqrt_family(law: &SqrtFamily, b: f64, max_cycles: u64, exact: bool) -> Result<Outcome, u64> {
    let delta = |m: u64, sf: f64| if exact { 0.0 } else { law.delta(m, sf) };
    let f = |m: u64| law.s * law.cum_fade(m) - b;
    let (n, f_n, f_prev) = match locate(f, -b, law.estimate(b), max_cycles).ok_or(u64::MAX)? {
        Found::At(n, f_n, f_prev) => (n, f_n, f_prev),
        Found::Beyond => {
            // No end of life within the cap (unless within the loop's rounding of it).
            let m = max_cycles;
            let fmax = f(m);
            if fmax > -delta(m, fmax + b) {
                return Err(m);
            }
            return Ok(Outcome {
                cycles: m,
                stop: StopReason::CycleCap,
                sum_soh: m as f64 - law.s * law.cum_cum_fade(m - 1),
                last_soh: 1.0 - law.s * law.cum_fade(m - 1),
                final_soh: 1.0 - (fmax + b),
                eol_fraction: 1.0,
            });
        }
    };
    let d = delta(n, f_n + b);
    if f_n <= d || f_prev >= -d {
        return Err(n);
    }
    // s d(N), to ≈ 10⁻¹¹ relative (the loop's own last decrement is rounded to an ulp of Q).
    let step = f_n - f_prev;
    Ok(Outcome {
        cycles: n,
        stop: StopReason::EndOfLife,
        sum_soh: n as f64 - law.s * law.cum_cum_fade(n - 1),
        last_soh: 1.0 - (f_prev + b),
        final_soh: 1.0 - (f_n + b),
        eol_fraction: (-f_prev / step).clamp(0.0, 1.0),
    })
}

/// Capacities of the linear law's loop, replayed exactly (module docs).
struct LinearRun {
    cycles: u64,
    stop: StopReason,
    sum_q: f64,
    q_last: f64,
    q_final: f64,
}

/// `2^e` for `e ≥ −1074`.
fn pow2(e: i64) -> f64 {
    if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (e + 1074))
    }
}

fn linear_replay(q0: f64, thr: f64, x: f64, max_cycles: u64) -> Option<LinearRun> {
    const BASE: u64 = 1 << 52;
    let (mut q, mut n, mut sum_q, mut q_last) = (q0, 0u64, 0.0, q0);
    let stop = loop {
        if q < thr {
            break StopReason::EndOfLife;
        }
        if n >= max_cycles {
            break StopReason::CycleCap;
        }
        if q - x == q {
            // Nothing fades any more: the loop flies the remaining cycles at this capacity.
            sum_q += (max_cycles - n) as f64 * q;
            q_last = q;
            n = max_cycles;
            break StopReason::CycleCap;
        }
        let bits = q.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i64;
        if e == 0 || e == 0x7ff || bits >> 63 != 0 {
            return None;
        }
        let a = (bits & (BASE - 1)) | BASE;
        let u = pow2(e - 1075);
        let xu = x / u;
        if xu.is_nan() || xu >= 4.0e18 {
            return None;
        }
        let xi = xu.floor();
        let frac = xu - xi;
        if frac == 0.5 {
            return None; // A tie: the loop's rounding would alternate with the parity of Q.
        }
        let step = xi as u64 + u64::from(frac > 0.5);
        // Flights whose result stays in this binade, and flights starting at or above the
        // threshold (a multiple of u when it lies in this binade); none when the step rounds to 0.
        let k = a
            .saturating_sub(BASE + 1)
            .checked_div(step)
            .map_or(0, |k1| {
                let k2 = if thr >= u * BASE as f64 {
                    let t = (thr / u) as u64;
                    if a >= t { (a - t) / step + 1 } else { 0 }
                } else {
                    u64::MAX
                };
                k1.min(k2).min(max_cycles - n)
            });
        if k > 0 {
            let (kf, af, sf) = (k as f64, a as f64, step as f64);
            sum_q += u * (kf * af - sf * (kf * (kf - 1.0) / 2.0));
            q_last = (a - (k - 1) * step) as f64 * u;
            q = (a - k * step) as f64 * u;
            n += k;
            continue;
        }
        // One literal loop step across the binade edge.
        q_last = q;
        sum_q += q;
        q -= x;
        n += 1;
    };
    Some(LinearRun {
        cycles: n,
        stop,
        sum_q,
        q_last,
        q_final: q,
    })
}

/// The full-discharge lifetime of [`crate::lifetime::simulate`] (same [`LifetimeSummary`]) in
/// closed form; see the [module docs](self) for the equations, the accuracy and when the loop
/// is run instead.
pub fn full_discharge(
    battery: &Battery,
    law: &Fade,
    mission: &FullDischarge,
    options: &LifetimeOptions,
) -> LifetimeSummary {
    let fallback = || {
        #[cfg(test)]
        tests::FALLBACKS.with(|c| c.set(c.get() + 1));
        crate::with_law!(law, |l| simulate(battery, l, mission, options, None))
    };
    let q0 = battery.capacity_c();
    let thr = battery.eol_soh() * q0;
    let max = options.max_cycles;
    let usable = mission.usable_fraction();
    let s = mission.stress();
    // No flight flown: a new pack's summary.
    let none = |stop| Life::new(battery, ()).summary(stop);
    if q0 < thr {
        return none(StopReason::EndOfLife);
    }
    if max == 0 {
        return none(StopReason::CycleCap);
    }
    if usable <= 0.0 {
        return none(StopReason::Infeasible);
    }
    if !usable.is_finite() || !q0.is_normal() || !thr.is_finite() {
        return fallback();
    }
    let inv_current = 1.0 / mission.current_a();
    let speed = mission.speed_ms();
    // Summary from the fractions of Q0 (√n laws) or the replayed capacities (linear), with the
    // fraction θ of the last flight from the closed form's own sums.
    let build = |cycles: u64, stop, sum_q: f64, q_last: f64, q_final: f64, theta: f64| {
        let t = usable * sum_q * inv_current;
        let last_t = usable * q_last * inv_current;
        let flown = Flown {
            cycles,
            capacity_c: q_final,
            last_capacity_c: q_last,
            duration_s: t,
            distance_m: speed * t,
            charge_c: usable * sum_q,
            first_dod: usable,
            last: (usable, last_t, speed * last_t),
        };
        Life::flown(q0, battery.eol_soh(), flown).summary_with(stop, theta)
    };
    let family = match *law {
        Fade::Linear(Linear { alpha }) => {
            if !(s >= 0.0 && s.is_finite()) {
                return fallback();
            }
            let x = q0 * (alpha * s);
            if x == 0.0 {
                return build(max, StopReason::CycleCap, max as f64 * q0, q0, q0, 1.0);
            }
            return match linear_replay(q0, thr, x, max) {
                Some(r) => {
                    let theta = if r.stop == StopReason::EndOfLife && r.q_last > r.q_final {
                        ((r.q_last - thr) / (r.q_last - r.q_final)).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    build(r.cycles, r.stop, r.sum_q, r.q_last, r.q_final, theta)
                }
                None => fallback(),
            };
        }
        Fade::Sqrt(Sqrt { alpha }) => SqrtFamily {
            half_alpha: 0.5 * alpha,
            exp: None,
            s,
        },
        Fade::SqrtExp(l) => SqrtFamily {
            half_alpha: 0.5 * l.alpha,
            exp: ExpTerm::new(&l),
            s,
        },
    };
    // The cursor never fades at stress <= 0 (or NaN); nor does a law with no coefficient.
    if s.is_nan() || s <= 0.0 || (family.half_alpha == 0.0 && family.exp.is_none()) {
        return build(max, StopReason::CycleCap, max as f64 * q0, q0, q0, 1.0);
    }
    if !s.is_finite() {
        return fallback();
    }
    let b = 1.0 - thr / q0;
    let summary = |o: Outcome| {
        build(
            o.cycles,
            o.stop,
            q0 * o.sum_soh,
            q0 * o.last_soh,
            q0 * o.final_soh,
            o.eol_fraction,
        )
    };
    match sqrt_family(&family, b, max, false) {
        Ok(o) => summary(o),
        // A near-tie: the loop decides when it is affordable, else the exact value does.
        Err(cost) if cost <= FALLBACK_MAX_CYCLES => fallback(),
        Err(_) => match sqrt_family(&family, b, max, true) {
            Ok(o) => summary(o),
            Err(_) => fallback(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fade::{FadeCursor, FadeLaw};
    use crate::pack::{PackSpec, PowerProfile};
    use crate::params::{BatterySpec, ScenarioSpec};
    use crate::units::kmh_to_ms;
    use proptest::prelude::*;
    use std::cell::Cell;

    thread_local! {
        /// Lifetimes handed to the loop on this thread.
        pub(super) static FALLBACKS: Cell<u64> = const { Cell::new(0) };
    }

    fn loop_summary(
        b: &Battery,
        law: &Fade,
        m: &FullDischarge,
        o: &LifetimeOptions,
    ) -> LifetimeSummary {
        crate::with_law!(law, |l| simulate(b, l, m, o, None))
    }

    fn rel(a: f64, b: f64) -> f64 {
        if a == b { 0.0 } else { ((a - b) / b).abs() }
    }

    /// Asserts the closed form reproduces the loop (module-doc tolerances).
    fn assert_same(
        b: &Battery,
        law: &Fade,
        m: &FullDischarge,
        o: &LifetimeOptions,
    ) -> (LifetimeSummary, LifetimeSummary) {
        assert_same_tol(b, law, m, o, 1e-12)
    }

    /// As [`assert_same`] with tolerance `tot` on the totals.
    fn assert_same_tol(
        b: &Battery,
        law: &Fade,
        m: &FullDischarge,
        o: &LifetimeOptions,
        tot: f64,
    ) -> (LifetimeSummary, LifetimeSummary) {
        let want = loop_summary(b, law, m, o);
        let got = full_discharge(b, law, m, o);
        let ctx = format!(
            "{law:?} s={} eol={} max={}: loop {want:?}\n closed {got:?}",
            m.c_rate(),
            b.eol_soh(),
            o.max_cycles
        );
        assert_eq!(got.cycles, want.cycles, "{ctx}");
        assert_eq!(got.stop, want.stop, "{ctx}");
        // The loop's totals are n sums in turn, each rounding by up to ε of the running total:
        // the reference itself is only good to n·ε (8·10⁻¹² at 37,321 cycles, where a random
        // case once found the closed form 1.1·10⁻¹² from it), so the totals are held to `tot`
        // plus that.
        let tot = tot + want.cycles as f64 * f64::EPSILON;
        assert!(
            rel(got.total_duration_s, want.total_duration_s) <= tot,
            "{ctx}"
        );
        assert!(
            rel(got.total_distance_m, want.total_distance_m) <= tot,
            "{ctx}"
        );
        assert!(rel(got.total_charge_c, want.total_charge_c) <= tot, "{ctx}");
        assert!(rel(got.final_soh, want.final_soh) <= 1e-12, "{ctx}");
        assert!(
            rel(got.final_capacity_c, want.final_capacity_c) <= 1e-12,
            "{ctx}"
        );
        assert!(
            rel(got.last_duration_s, want.last_duration_s) <= 1e-12,
            "{ctx}"
        );
        assert!(
            rel(got.last_distance_m, want.last_distance_m) <= 1e-12,
            "{ctx}"
        );
        assert_eq!(got.first_dod, want.first_dod, "{ctx}");
        assert_eq!(got.last_dod, want.last_dod, "{ctx}");
        // θ divides a capacity margin by the last decrement s d(N): both sides carry ≈ 10⁻¹⁴ of
        // rounding in the margin.
        let step = m.stress() * law.decrement(want.cycles.max(1));
        let theta_tol = 1e-6f64.max(1e-12 / step);
        assert!(
            (got.eol_fraction - want.eol_fraction).abs() <= theta_tol,
            "{ctx}"
        );
        if let Fade::Linear(_) = law {
            // The linear law is replayed exactly.
            assert_eq!(got.final_capacity_c, want.final_capacity_c, "{ctx}");
            assert_eq!(got.eol_fraction, want.eol_fraction, "{ctx}");
        }
        (got, want)
    }

    /// Kahan-compensated direct sum of `f(k)`, k = 1..=m.
    fn direct(m: u64, f: impl Fn(f64) -> f64) -> f64 {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for k in 1..=m {
            let y = f(k as f64) - c;
            let t = s + y;
            c = (t - s) - y;
            s = t;
        }
        s
    }

    #[test]
    fn euler_maclaurin_sums_match_direct_sums() {
        for m in (0..200).chain([255, 1000, 7001, 65_536, 1_000_003]) {
            let h = direct(m, |k| 1.0 / k.sqrt());
            let g = direct(m, f64::sqrt);
            assert!(
                rel(half_harmonic(m), h) < 4e-15,
                "H({m}) = {} vs {h}",
                half_harmonic(m)
            );
            assert!(
                rel(sqrt_sum(m), g) < 4e-15,
                "G({m}) = {} vs {g}",
                sqrt_sum(m)
            );
        }
        // ζ(−½) = −ζ(3/2)/(4π) with ζ(3/2) = 2.612375348685488 (DLMF 25.6).
        assert!(
            (ZETA_MINUS_HALF + 2.612_375_348_685_488 / (4.0 * std::f64::consts::PI)).abs() < 1e-16
        );
    }

    #[test]
    fn exponential_mirror_tracks_the_cursor() {
        // With α = 0 the cursor hands out exactly the exponential term.
        for beta in [20.0, 1000.0, 3.0e4] {
            let law = SqrtExp {
                alpha: 0.0,
                alpha_exp: 3.1e-5,
                beta,
            };
            let e = ExpTerm::new(&law).unwrap();
            let mut c = law.cursor();
            let (mut sum, mut cum) = (0.0, 0.0);
            let n_max = (20.0 * beta).min(200_000.0) as u64;
            for n in 1..=n_max {
                let d = c.advance(1.0);
                sum += d;
                cum += sum;
                assert!(
                    rel(e.at(n), d) < 2e-14,
                    "β={beta} n={n}: {} vs {d}",
                    e.at(n)
                );
                if n % 997 == 0 || n < 40 {
                    assert!(rel(e.sum(n), sum) < 1e-13, "β={beta} S({n})");
                    assert!(rel(e.cum(n), cum) < 1e-12, "β={beta} C({n})");
                }
            }
        }
    }

    #[test]
    fn paper_sweep_303_lifetimes_are_identical() {
        let s = ScenarioSpec::default().validate().unwrap();
        let opts = LifetimeOptions::default();
        let mut worst = 0.0f64;
        for f in &s.fades {
            for kmh in 50..=150 {
                let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(kmh as f64)).unwrap();
                let (got, want) = assert_same(&s.battery, &f.fade, &m, &opts);
                assert_eq!(got.stop, StopReason::EndOfLife);
                worst = worst.max(rel(got.total_duration_s, want.total_duration_s));
            }
        }
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn zero_fade_stops_at_any_cap_at_once() {
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(100.0)).unwrap();
        let e = s.battery.capacity_c() / m.current_a();
        for law in [
            Fade::linear(0.0).unwrap(),
            Fade::sqrt(0.0).unwrap(),
            Fade::sqrt_exp(0.0, 0.0, 1000.0).unwrap(),
        ] {
            let o = LifetimeOptions {
                max_cycles: u64::MAX,
            };
            let r = full_discharge(&s.battery, &law, &m, &o);
            assert_eq!(r.stop, StopReason::CycleCap);
            assert_eq!(r.cycles, u64::MAX);
            assert!(rel(r.total_duration_s, u64::MAX as f64 * e) < 1e-15);
            assert_eq!(r.final_soh, 1.0);
            // And against the loop on a cap it can run.
            assert_same(
                &s.battery,
                &law,
                &m,
                &LifetimeOptions::with_max_cycles(1000).unwrap(),
            );
        }
        // No stress: no fade either, even with a fast-growing exponential.
        let still = FullDischarge::with_current(30.0, 0.0, &s.battery);
        let law = Fade::sqrt_exp(2e-3, 3.1e-5, 1.0).unwrap();
        let r = full_discharge(
            &s.battery,
            &law,
            &still,
            &LifetimeOptions {
                max_cycles: u64::MAX,
            },
        );
        assert_eq!((r.stop, r.cycles), (StopReason::CycleCap, u64::MAX));
    }

    #[test]
    fn huge_caps_finish_at_once() {
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(100.0)).unwrap();
        let huge = LifetimeOptions {
            max_cycles: u64::MAX,
        };
        // Real fade: the same end of life as under the default cap.
        for f in &s.fades {
            let a = full_discharge(&s.battery, &f.fade, &m, &huge);
            let b = full_discharge(&s.battery, &f.fade, &m, &LifetimeOptions::default());
            assert_eq!(a, b);
        }
        // Fade so slow that end of life lies beyond u64::MAX cycles (≈ 10²² for the √n law):
        // the cap, in O(1), with the capacity the partial sums give.
        for law in [
            Fade::sqrt(1e-12).unwrap(),
            Fade::sqrt_exp(1e-12, 1e-30, 1e25).unwrap(),
        ] {
            let r = full_discharge(&s.battery, &law, &m, &huge);
            assert_eq!(
                (r.stop, r.cycles),
                (StopReason::CycleCap, u64::MAX),
                "{law:?}"
            );
            let lost = 1.0 - r.final_soh;
            let want = m.c_rate() * 1e-12 * (u64::MAX as f64).sqrt();
            assert!(
                (lost / want - 1.0).abs() < 1e-6,
                "{law:?}: {lost} vs {want}"
            );
        }
    }

    #[test]
    fn edge_cases_match_the_loop() {
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(100.0)).unwrap();
        let laws = [
            Fade::linear(2.86e-5).unwrap(),
            Fade::sqrt(2.41e-3).unwrap(),
            Fade::sqrt_exp(2.0e-3, 3.1e-5, 1000.0).unwrap(),
            // Dies in the first cycles, or at once.
            Fade::linear(0.3).unwrap(),
            Fade::sqrt(1.0).unwrap(),
            Fade::sqrt_exp(0.0, 1e-3, 0.01).unwrap(),
            Fade::sqrt_exp(1e-3, 1e-2, 3.0).unwrap(),
            // Exponential only; or a huge β (almost linear).
            Fade::sqrt_exp(0.0, 3.1e-5, 1000.0).unwrap(),
            Fade::sqrt_exp(1e-4, 1.0, 1e9).unwrap(),
            // Decrement below half an ulp of the capacity: the loop never fades.
            Fade::linear(1e-18).unwrap(),
        ];
        let stuck = laws.len() - 1;
        for (i, law) in laws.iter().enumerate() {
            for max in [1, 2, 3, 17, 100, 5000, 6000, 7000, 20_000, 1_000_000] {
                // Identical flights: the loop's running sum drifts by up to N ε/2 (the closed
                // form returns N times the flight).
                let tot = if i == stuck {
                    max as f64 * f64::EPSILON / 2.0
                } else {
                    1e-12
                };
                let o = LifetimeOptions::with_max_cycles(max).unwrap();
                let (got, _) = assert_same_tol(&s.battery, law, &m, &o, tot.max(1e-12));
                if i == stuck {
                    let e = max as f64 * got.last_duration_s;
                    assert!(rel(got.total_duration_s, e) <= 2.0 * f64::EPSILON);
                }
            }
        }
        // No cycle at all.
        let r = full_discharge(&s.battery, &laws[0], &m, &LifetimeOptions { max_cycles: 0 });
        assert_eq!(
            r,
            loop_summary(&s.battery, &laws[0], &m, &LifetimeOptions { max_cycles: 0 })
        );
    }

    #[test]
    fn long_lives_beyond_the_fallback_range_match_the_loop() {
        // ≈ 5·10⁶ – 10⁷ cycles: the linear replay stays exact, the √n laws decide by the exact
        // value (no fallback is affordable) and still agree with the loop.
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::with_current(30.0, 80.0, &s.battery);
        let o = LifetimeOptions::with_max_cycles(20_000_000).unwrap();
        for law in [
            Fade::linear(2.0e-8).unwrap(),
            Fade::sqrt(7.0e-5).unwrap(),
            Fade::sqrt_exp(5.0e-5, 1e-5, 1.0e6).unwrap(),
        ] {
            let (got, _) = assert_same(&s.battery, &law, &m, &o);
            assert_eq!(got.stop, StopReason::EndOfLife);
            assert!(got.cycles > FALLBACK_MAX_CYCLES, "{law:?}: {}", got.cycles);
        }
    }

    #[test]
    fn binding_cap_at_the_exact_end_of_life_cycle() {
        // max_cycles = N gives EndOfLife (the SOH check comes first); N − 1 gives CycleCap.
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(120.0)).unwrap();
        for f in &s.fades {
            let n = full_discharge(&s.battery, &f.fade, &m, &LifetimeOptions::default()).cycles;
            for max in [n - 1, n, n + 1] {
                let (got, _) = assert_same(
                    &s.battery,
                    &f.fade,
                    &m,
                    &LifetimeOptions::with_max_cycles(max).unwrap(),
                );
                let want = if max < n {
                    StopReason::CycleCap
                } else {
                    StopReason::EndOfLife
                };
                assert_eq!(got.stop, want);
            }
        }
    }

    fn profiles() -> &'static [PowerProfile] {
        use std::sync::OnceLock;
        static P: OnceLock<Vec<PowerProfile>> = OnceLock::new();
        P.get_or_init(|| {
            let pack = PackSpec {
                cutoff_voltage_v: Some(10.0),
                steps_per_hour: 180,
                ..PackSpec::with_preset(1, 1, Some("electrify-1300"))
            }
            .validate()
            .unwrap();
            [20.0, 34.0, 60.0, 90.0]
                .into_iter()
                .map(|p| pack.profile(p).unwrap())
                .filter(|p| p.can_start())
                .collect()
        })
    }

    #[test]
    fn the_loop_is_rarely_needed() {
        // Over the paper sweep at 9 capacities (2727 lifetimes), no lifetime needs the loop:
        // the expected rate at ≈ 10⁴ cycles is ≈ 10⁻⁷ per lifetime.
        let mut spec = ScenarioSpec::default();
        let before = FALLBACKS.with(Cell::get);
        for cap in [20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 200.0] {
            spec.set_capacity_ah(cap).unwrap();
            let s = spec.validate().unwrap();
            for f in &s.fades {
                for kmh in 50..=150 {
                    let m =
                        FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(kmh as f64)).unwrap();
                    full_discharge(&s.battery, &f.fade, &m, &LifetimeOptions::default());
                }
            }
        }
        assert_eq!(FALLBACKS.with(Cell::get) - before, 0);
    }

    #[test]
    fn the_profiles_give_usable_fractions_below_one() {
        let f: Vec<f64> = profiles().iter().map(|p| p.end_fraction()).collect();
        assert!(f.len() >= 2 && f.iter().any(|&x| x < 0.99), "{f:?}");
    }

    fn law_strategy() -> impl Strategy<Value = Fade> {
        prop_oneof![
            (-6.0f64..-3.0).prop_map(|a| Fade::linear(10f64.powf(a)).unwrap()),
            (-4.0f64..-1.7).prop_map(|a| Fade::sqrt(10f64.powf(a)).unwrap()),
            (-5.0f64..-1.7, -7.0f64..-3.0, 1.3f64..5.0, 0u8..8).prop_map(|(a, a4, b, z)| {
                // Sometimes no √n term at all.
                let a = if z == 0 { 0.0 } else { 10f64.powf(a) };
                Fade::sqrt_exp(a, 10f64.powf(a4), 10f64.powf(b)).unwrap()
            }),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn closed_form_equals_the_loop(
            law in law_strategy(),
            log_s in -1.0f64..1.0,
            capacity_ah in 0.5f64..500.0,
            eol in 0.05f64..0.95,
            speed in 10.0f64..80.0,
            profile in 0usize..6,
            max in prop_oneof![1u64..300_000, 1u64..50],
        ) {
            let s = 10f64.powf(log_s);
            let plain = BatterySpec {
                capacity_ah,
                voltage_v: 250.0,
                eol_soh: eol,
                one_c_current_a: None,
            };
            let (battery, mission) = match profiles().get(profile) {
                None => {
                    let b = plain.validate().unwrap();
                    let i = s * b.one_c_current_a();
                    (b, FullDischarge::with_current(speed, i, &b))
                }
                Some(p) => {
                    // Choose the 1C current so that the profile's mean current is at stress s.
                    let i = p.mean_current_a(plain.validate().unwrap().capacity_c());
                    let b = BatterySpec {
                        one_c_current_a: Some(i / s),
                        ..plain
                    }
                    .validate()
                    .unwrap();
                    (b, FullDischarge::from_profile(speed, p, &b))
                }
            };
            let opts = LifetimeOptions::with_max_cycles(max).unwrap();
            assert_same(&battery, &law, &mission, &opts);
        }
    }
}
