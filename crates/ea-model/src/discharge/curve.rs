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

    /// Checks the coefficients are finite and the denominator positive on `[0, d_max_mah]`
    /// (sampled on 4096 points, plus the ends).
    ///
    /// # Errors
    /// A non-finite coefficient, or the first sampled `D` with a non-positive denominator.
    pub fn validate(&self, field: &str, d_max_mah: f64) -> Result<(), ModelError> {
        for (name, v) in ["a", "b", "c", "d", "e", "f"].iter().zip(self.to_array()) {
            if !v.is_finite() {
                return Err(ModelError::Invalid {
                    field: format!("{field}.{name}"),
                    message: format!("{v} is not a finite number"),
                });
            }
        }
        if let Some(d) = self.denominator_root_in(0.0, d_max_mah) {
            return Err(ModelError::Invalid {
                field: field.to_string(),
                message: format!(
                    "the denominator of F(D) is not positive at D = {d:.1} mAh, inside [0, {d_max_mah}] mAh (a pole of F)"
                ),
            });
        }
        Ok(())
    }

    /// The first sampled `D` in `[lo, hi]` where the denominator is not positive, if any.
    pub fn denominator_root_in(&self, lo: f64, hi: f64) -> Option<f64> {
        const SAMPLES: usize = 4096;
        (0..=SAMPLES)
            .map(|k| lo + (hi - lo) * k as f64 / SAMPLES as f64)
            .find(|&d| self.denominator(d).is_nan() || self.denominator(d) <= 0.0)
    }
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
                return Err(invalid(format!("knot {k} ({x} mAh, {y}) is not finite")));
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
