//! The collapsed curve `F(D)`: Traub's rational Eq. 4 and a monotone (PCHIP) interpolant.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// Traub's rational form of Eq. 4, `F(D) = (a + cD + eD²)/(1 + bD + dD² + fD³)`, D in mAh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rational {
    /// Constant of the numerator, V·Aⁿ.
    pub a: f64,
    /// Linear coefficient of the denominator, 1/mAh.
    pub b: f64,
    /// Linear coefficient of the numerator, V·Aⁿ/mAh.
    pub c: f64,
    /// Quadratic coefficient of the denominator, 1/mAh².
    pub d: f64,
    /// Quadratic coefficient of the numerator, V·Aⁿ/mAh².
    pub e: f64,
    /// Cubic coefficient of the denominator, 1/mAh³.
    pub f: f64,
}

impl Rational {
    /// Numerator `a + cD + eD²`.
    #[inline]
    pub fn numerator(&self, d_mah: f64) -> f64 {
        self.a + d_mah * (self.c + d_mah * self.e)
    }
    /// Denominator `1 + bD + dD² + fD³`.
    #[inline]
    pub fn denominator(&self, d_mah: f64) -> f64 {
        1.0 + d_mah * (self.b + d_mah * (self.d + d_mah * self.f))
    }
    /// `F(D)`.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        self.numerator(d_mah) / self.denominator(d_mah)
    }
    /// The coefficients in the order `a, b, c, d, e, f`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.a, self.b, self.c, self.d, self.e, self.f]
    }
    /// From the coefficients in the order `a, b, c, d, e, f`.
    pub fn from_array(p: [f64; 6]) -> Self {
        Self {
            a: p[0],
            b: p[1],
            c: p[2],
            d: p[3],
            e: p[4],
            f: p[5],
        }
    }

    /// Checks the coefficients are finite and `F` sound on `[0, d_max_mah]`: see
    /// [`Rational::problem_on`].
    ///
    /// # Errors
    /// A non-finite coefficient, or the first problem found, naming `field` and the `D`.
    pub fn validate(&self, field: &str, d_max_mah: f64) -> Result<(), ModelError> {
        for (name, v) in ["a", "b", "c", "d", "e", "f"].iter().zip(self.to_array()) {
            if !v.is_finite() {
                return Err(ModelError::Invalid {
                    field: format!("{field}.{name}"),
                    message: format!("{v} is not a finite number"),
                });
            }
        }
        let [lo, hi] = super::F0_RANGE;
        if !(self.a >= lo && self.a <= hi) {
            return Err(ModelError::Invalid {
                field: format!("{field}.a"),
                message: format!(
                    "F(0) = a = {} V·Aⁿ is outside the accepted [{lo}, {hi}] V·Aⁿ (the open-circuit end of one cell or a small series module)",
                    crate::error::number(self.a)
                ),
            });
        }
        match self.problem_on(0.0, d_max_mah) {
            Some(message) => Err(ModelError::Invalid {
                field: field.to_string(),
                message,
            }),
            None => Ok(()),
        }
    }

    /// Why `F` is not a discharge curve on `[lo, hi]`, if it is not. Checked analytically, not
    /// on samples, from the extrema of polynomials of degree ≤ 4 (a continuous function takes its
    /// extreme values on an interval at the ends or where its derivative vanishes; those roots
    /// are bracketed recursively by the roots of the next derivative, see [`poly_roots_in`]):
    ///
    /// 1. the denominator `Q = 1 + bD + dD² + fD³` stays above [`Rational::MIN_DENOMINATOR`]
    ///    (its minimum over the ends and the roots of `Q'` — so a double root between any
    ///    samples is found), i.e. no pole;
    /// 2. the numerator `P = a + cD + eD²` stays positive (minimum at the ends or the vertex),
    ///    so `F > 0`;
    /// 3. `F' = (P'Q − PQ')/Q²` stays ≤ `1e-9 F(lo)/(hi − lo)` (rounding): the maximum of the
    ///    quartic `G = P'Q − PQ'` over the ends and the roots of `G'`.
    pub fn problem_on(&self, lo: f64, hi: f64) -> Option<String> {
        let q = [1.0, self.b, self.d, self.f];
        let p = [self.a, self.c, self.e];
        let extrema = |c: &[f64]| {
            let mut x = vec![lo, hi];
            x.extend(poly_roots_in(&poly_derivative(c), lo, hi));
            x
        };
        // 1. no pole
        let (q_at, q_min) = extrema(&q).into_iter().map(|x| (x, poly_eval(&q, x))).fold(
            (lo, f64::INFINITY),
            |a, b| {
                if b.1 < a.1 || b.1.is_nan() { b } else { a }
            },
        );
        if q_min.is_nan() || q_min <= Self::MIN_DENOMINATOR {
            return Some(format!(
                "the denominator of F(D) falls to {q_min:.3e} at D = {q_at:.1} mAh, inside [{lo}, {hi}] mAh (a pole of F)"
            ));
        }
        // 2. F > 0
        let (p_at, p_min) = extrema(&p).into_iter().map(|x| (x, poly_eval(&p, x))).fold(
            (lo, f64::INFINITY),
            |a, b| {
                if b.1 < a.1 || b.1.is_nan() { b } else { a }
            },
        );
        if p_min.is_nan() || p_min <= 0.0 {
            return Some(format!(
                "F(D) = {:.4} is not positive at D = {p_at:.1} mAh, inside [{lo}, {hi}] mAh",
                p_min / poly_eval(&q, p_at)
            ));
        }
        // 3. non-increasing
        let g = poly_sub(
            &poly_mul(&poly_derivative(&p), &q),
            &poly_mul(&p, &poly_derivative(&q)),
        );
        let tol = 1e-9 * self.eval(lo).abs() / (hi - lo).max(f64::MIN_POSITIVE);
        for x in extrema(&g) {
            let qx = poly_eval(&q, x);
            let slope = poly_eval(&g, x) / (qx * qx);
            if slope.is_nan() || slope > tol {
                return Some(format!(
                    "F(D) increases with D near D = {x:.1} mAh (slope {slope:.3e} V·Aⁿ/mAh), inside [{lo}, {hi}] mAh: a discharge curve only falls"
                ));
            }
        }
        None
    }

    /// Smallest value the denominator may take on `[0, C]` (it is 1 at `D = 0`): below it `F`
    /// has, or nearly has, a pole.
    pub const MIN_DENOMINATOR: f64 = 1e-6;

    /// The first `D` in `[lo, hi]` where the denominator is not above
    /// [`Rational::MIN_DENOMINATOR`], found analytically (ends and roots of its derivative).
    pub fn denominator_root_in(&self, lo: f64, hi: f64) -> Option<f64> {
        let q = [1.0, self.b, self.d, self.f];
        let mut xs = vec![lo];
        xs.extend(poly_roots_in(&poly_derivative(&q), lo, hi));
        xs.push(hi);
        xs.into_iter().find(|&x| {
            let v = poly_eval(&q, x);
            v.is_nan() || v <= Self::MIN_DENOMINATOR
        })
    }
}

/// `c[0] + c[1] x + c[2] x² + …` (Horner).
#[inline]
pub fn poly_eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

fn poly_derivative(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(k, &v)| k as f64 * v)
        .collect()
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn poly_sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    (0..n)
        .map(|k| a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0))
        .collect()
}

/// The real roots of the polynomial `c` (ascending coefficients) in `[lo, hi]`, sorted.
///
/// Recursive isolation: between consecutive roots of the derivative (and the ends) the
/// polynomial is monotone, so each such piece holds at most one root, found by bisection to
/// machine precision when the signs at its ends differ (or one is zero). A root of even
/// multiplicity (no sign change) is an extremum: callers that need it look at the values at the
/// derivative's roots, as [`Rational::problem_on`] does. A polynomial that is identically zero has
/// no isolated roots.
pub fn poly_roots_in(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut deg = c.len();
    while deg > 0 && c[deg - 1] == 0.0 {
        deg -= 1;
    }
    let c = &c[..deg];
    if deg <= 1 || lo.is_nan() || hi.is_nan() || lo > hi {
        return Vec::new();
    }
    if deg == 2 {
        let x = -c[0] / c[1];
        return if x >= lo && x <= hi {
            vec![x]
        } else {
            Vec::new()
        };
    }
    let mut knots = vec![lo];
    knots.extend(poly_roots_in(&poly_derivative(c), lo, hi));
    knots.push(hi);
    let mut roots: Vec<f64> = Vec::new();
    for w in knots.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        let (mut fa, fb) = (poly_eval(c, a), poly_eval(c, b));
        let x = if fa == 0.0 {
            Some(a)
        } else if fb == 0.0 {
            Some(b)
        } else if fa.signum() != fb.signum() {
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let fm = poly_eval(c, m);
                if fm == 0.0 {
                    a = m;
                    b = m;
                    break;
                }
                if fm.signum() == fa.signum() {
                    a = m;
                    fa = fm;
                } else {
                    b = m;
                }
            }
            Some(0.5 * (a + b))
        } else {
            None
        };
        if let Some(x) = x
            && roots.last().is_none_or(|&r| r < x)
        {
            roots.push(x);
        }
    }
    roots
}

/// A monotone (non-increasing) piecewise-cubic Hermite interpolant of `F(D)` with Fritsch–Carlson
/// (PCHIP) slopes: no overshoot, monotone between monotone knots. Held constant outside its knots.
#[derive(Debug, Clone, PartialEq)]
pub struct Monotone {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Monotone {
    /// Builds the interpolant through `(d_mah[k], f[k])`.
    ///
    /// # Errors
    /// Fewer than two knots, lengths that differ, non-finite values, a negative first `D`, `D` not
    /// strictly increasing, or `F` increasing somewhere (a discharge curve only falls).
    pub fn new(field: &str, d_mah: Vec<f64>, f: Vec<f64>) -> Result<Self, ModelError> {
        let invalid = |message: String| ModelError::Invalid {
            field: field.to_string(),
            message,
        };
        if d_mah.len() != f.len() {
            return Err(invalid(format!(
                "d_mah has {} knots but f has {}",
                d_mah.len(),
                f.len()
            )));
        }
        if d_mah.len() < 2 {
            return Err(invalid(format!(
                "needs at least 2 knots, got {}",
                d_mah.len()
            )));
        }
        for (k, (&x, &y)) in d_mah.iter().zip(&f).enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(invalid(format!(
                    "knot {k} ({} mAh, {}) is not finite",
                    crate::error::number(x),
                    crate::error::number(y)
                )));
            }
        }
        if d_mah[0] < 0.0 {
            return Err(invalid(format!("first knot at D = {} mAh < 0", d_mah[0])));
        }
        for k in 1..d_mah.len() {
            if d_mah[k] <= d_mah[k - 1] {
                return Err(invalid(format!(
                    "knot D must increase strictly: knot {k} at {} mAh after {} mAh",
                    d_mah[k],
                    d_mah[k - 1]
                )));
            }
            if f[k] > f[k - 1] {
                return Err(invalid(format!(
                    "F must not increase with D: knot {k} ({} mAh) has F = {} > {}",
                    d_mah[k],
                    f[k],
                    f[k - 1]
                )));
            }
        }
        let m = pchip_slopes(&d_mah, &f);
        Ok(Self { x: d_mah, y: f, m })
    }

    /// Knot positions, mAh.
    pub fn d_mah(&self) -> &[f64] {
        &self.x
    }
    /// Knot values of `F`.
    pub fn f(&self) -> &[f64] {
        &self.y
    }
    /// `D` of the last knot, mAh.
    pub fn d_max_mah(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// `F(D)`, held at the end values outside the knots.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        let mut hint = usize::MAX;
        self.eval_hint(d_mah, &mut hint)
    }

    /// `F(D)` starting the search for the interval at `*hint` (updated): O(1) when successive
    /// calls move little along the curve, as in a march. Any hint value is valid.
    #[inline]
    pub fn eval_hint(&self, d_mah: f64, hint: &mut usize) -> f64 {
        let x = &self.x;
        let n = x.len();
        if d_mah <= x[0] {
            return self.y[0];
        }
        if d_mah >= x[n - 1] {
            return self.y[n - 1];
        }
        // interval k with x[k] <= d < x[k+1]
        let mut k = *hint;
        if k >= n - 1 {
            k = x.partition_point(|&v| v <= d_mah) - 1;
        } else {
            let mut walked = 0;
            while d_mah >= x[k + 1] {
                k += 1;
                walked += 1;
                if walked > 8 {
                    k = x.partition_point(|&v| v <= d_mah) - 1;
                    break;
                }
            }
            while d_mah < x[k] {
                k -= 1;
            }
        }
        *hint = k;
        let h = x[k + 1] - x[k];
        let t = (d_mah - x[k]) / h;
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        h00 * self.y[k] + h10 * h * self.m[k] + h01 * self.y[k + 1] + h11 * h * self.m[k + 1]
    }
}

/// Fritsch–Carlson slopes with the shape-preserving three-point end conditions.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut m = vec![0.0; n];
    if n == 2 {
        m[0] = delta[0];
        m[1] = delta[0];
        return m;
    }
    for k in 1..n - 1 {
        let (d0, d1) = (delta[k - 1], delta[k]);
        if d0 * d1 <= 0.0 {
            m[k] = 0.0;
        } else {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    m[0] = end(h[0], h[1], delta[0], delta[1]);
    m[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    m
}

/// A collapsed curve `F(D) = iⁿV(D)`: Traub's rational form or a monotone interpolant.
#[derive(Debug, Clone, PartialEq)]
pub enum CurveModel {
    /// Eq. 4.
    Rational(Rational),
    /// Monotone cubic through knots.
    Monotone(Monotone),
}

impl CurveModel {
    /// `F(D)`.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        match self {
            CurveModel::Rational(r) => r.eval(d_mah),
            CurveModel::Monotone(m) => m.eval(d_mah),
        }
    }

    /// `F(D)` with a search hint for monotone curves (see [`Monotone::eval_hint`]).
    #[inline]
    pub fn eval_hint(&self, d_mah: f64, hint: &mut usize) -> f64 {
        match self {
            CurveModel::Rational(r) => r.eval(d_mah),
            CurveModel::Monotone(m) => m.eval_hint(d_mah, hint),
        }
    }
}
