//! Monte Carlo building blocks (issue 12): reproducible random streams, parameter distributions
//! and a mergeable streaming quantile sketch. Pure: no threads, no I/O.
//!
//! # Random streams keyed by position, not by order
//!
//! [`DrawRng::new`]`(seed, key)` is a ChaCha8 generator (Bernstein 2008; the `chacha20` crate,
//! successor of `rand_chacha`) whose 256-bit key is `seed ‖ tail ‖ pack ‖ "eaplan/uncert/v1"`
//! (little-endian) and whose 64-bit stream id (nonce) is the draw number. Every
//! `(seed, draw, tail, pack)` therefore owns an independent stream of 2⁶⁴ blocks, and draw `k`
//! is the same whichever thread computes it, in whatever chunk, in whatever order: nothing is
//! carried from one draw to the next. The key is an injective function of `(seed, tail, pack)`,
//! so two keys never collide.
//!
//! Uniforms take the top 53 bits of a `u64` (`[0, 1)`, or `(0, 1)` offset by half a step);
//! standard normals use the Box–Muller transform `z = √(−2 ln u₁) cos(2π u₂)` (Box & Muller
//! 1958), two words per normal, no cached second value. The arithmetic is IEEE; `ln` and `cos`
//! come from the platform's libm, so a draw is bit-identical on machines with the same libm and
//! within an ulp elsewhere.
//!
//! # Distributions
//!
//! A [`Distribution`] perturbs a nominal value `x₀` of a scenario parameter:
//!
//! ```text
//! lognormal { sigma }   x = x₀ e^{σ z}          median x₀, σ the sd of ln x   0 ≤ σ ≤ 5
//! normal    { sd }      x = x₀ + sd z           sd in the parameter's unit     sd ≥ 0
//! uniform   { lo, hi }  x = lo + (hi − lo) u    bounds in the parameter's unit lo ≤ hi
//! ```
//!
//! In TOML: `alpha = { lognormal = { sigma = 0.1 } }`. A normal can leave the physical range
//! of a parameter; the model's validation then rejects the draw (use a lognormal for positive
//! quantities).
//!
//! # Quantiles in bounded memory, mergeable
//!
//! [`QuantileSketch`] is a logarithmic-bucket histogram (the DDSketch of Masson, Rim & Lee,
//! VLDB 2019, without bucket collapsing): a value `x > 0` is counted in bucket
//! `i = ⌈ln x / ln γ⌉`, `γ = (1 + α)/(1 − α)`, negative values in a mirrored set, zeros apart.
//! Reported quantile `q` is the representative `2γ^i/(γ + 1)` of the bucket holding the lower
//! order statistic `x₍r₎`, `r = ⌊q (n − 1)⌋` (0-based), clamped to the exact `[min, max]`, so
//!
//! ```text
//! |x̂_q − x₍r₎| ≤ α |x₍r₎|        (plus ≈ 10⁻¹⁵ relative from rounding ln near a bucket edge)
//! ```
//!
//! Merging adds integer counts, so it is exactly associative and commutative: any split of the
//! draws into chunks, merged in any order, gives the same sketch as one pass. Memory is one
//! bucket per distinct occupied `(sign, i)`, at most `ln(max/min)/ln γ + 1` per sign whatever the
//! number of values (e.g. 3 500 buckets for values spanning a factor 1000 at α = 10⁻³; the
//! whole f64 range at α = 10⁻³ is ≈ 7·10⁵). Non-finite values are counted apart and excluded.

use std::collections::BTreeMap;

use chacha20::ChaCha8Rng;
use chacha20::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::{Expected, ModelError, non_negative, number, out_of_range};

/// Which stream of a Monte Carlo run: the draw, and within a fleet the tail and the pack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StreamKey {
    /// Draw number, from 0.
    pub draw: u64,
    /// Aircraft (tail) within a fleet draw; 0 outside fleets.
    pub tail: u32,
    /// Pack of that tail; 0 outside fleets.
    pub pack: u32,
}

/// The counter-based random stream of one [`StreamKey`] (module docs).
#[derive(Debug)]
pub struct DrawRng {
    inner: ChaCha8Rng,
}

const KEY_DOMAIN: &[u8; 16] = b"eaplan/uncert/v1";

impl DrawRng {
    /// The stream of `key` under `seed`.
    pub fn new(seed: u64, key: StreamKey) -> Self {
        let mut k = [0u8; 32];
        k[..8].copy_from_slice(&seed.to_le_bytes());
        k[8..12].copy_from_slice(&key.tail.to_le_bytes());
        k[12..16].copy_from_slice(&key.pack.to_le_bytes());
        k[16..].copy_from_slice(KEY_DOMAIN);
        let mut inner = ChaCha8Rng::from_seed(k);
        inner.set_stream(key.draw);
        Self { inner }
    }

    /// The stream of draw `draw` outside a fleet.
    pub fn for_draw(seed: u64, draw: u64) -> Self {
        Self::new(
            seed,
            StreamKey {
                draw,
                ..StreamKey::default()
            },
        )
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform on `[0, 1)`, multiples of 2⁻⁵³.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on `(0, 1)`: odd multiples of 2⁻⁵⁴, never 0 or 1.
    #[inline]
    pub fn open_uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by Box–Muller (two words).
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        let u1 = self.open_uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Largest accepted lognormal `sigma`: beyond, one standard deviation is a factor above 150.
pub const MAX_LOGNORMAL_SIGMA: f64 = 5.0;

/// How a parameter varies about its nominal value (module docs).
///
/// In a scenario file either the long form `{ lognormal = { sigma = 0.1 } }`,
/// `{ normal = { sd = 2e-4 } }`, `{ uniform = { lo = 1, hi = 2 } }`, or the shorthand
/// `{ lognormal = 0.1 }`, `{ normal = 2e-4 }`, `{ uniform = [1, 2] }`. It serialises in the
/// long form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    /// `x₀ e^{σ z}`: median `x₀`, `sigma` the standard deviation of `ln x` (dimensionless).
    Lognormal {
        /// Standard deviation of `ln x`, in `[0, 5]`.
        sigma: f64,
    },
    /// `x₀ + sd z`.
    Normal {
        /// Standard deviation, in the parameter's unit, `≥ 0`.
        sd: f64,
    },
    /// Uniform on `[lo, hi]` (the nominal value is not used).
    Uniform {
        /// Lower bound, in the parameter's unit.
        lo: f64,
        /// Upper bound, in the parameter's unit, `≥ lo`.
        hi: f64,
    },
}

impl Distribution {
    /// Checks the distribution of the parameter `field` (e.g. `fade[sqrt].uncertainty.alpha`),
    /// whose values are in `unit`; errors name `field.sigma`, `field.sd`, `field.lo`/`field.hi`.
    ///
    /// # Errors
    /// A non-finite number, a negative or too large `sigma`, a negative `sd`, `lo > hi`.
    pub fn validate(&self, field: &str, unit: &'static str) -> Result<Self, ModelError> {
        match *self {
            Distribution::Lognormal { sigma } => {
                if !(sigma.is_finite() && (0.0..=MAX_LOGNORMAL_SIGMA).contains(&sigma)) {
                    return Err(out_of_range(
                        &format!("{field}.sigma"),
                        sigma,
                        "",
                        Expected::Other(format!(
                            "a finite number in [0, {MAX_LOGNORMAL_SIGMA}] (the standard \
                             deviation of ln x)"
                        )),
                    ));
                }
            }
            Distribution::Normal { sd } => {
                non_negative(&format!("{field}.sd"), sd, unit)?;
            }
            Distribution::Uniform { lo, hi } => {
                for (name, v) in [("lo", lo), ("hi", hi)] {
                    if !v.is_finite() {
                        return Err(out_of_range(
                            &format!("{field}.{name}"),
                            v,
                            unit,
                            Expected::Other("a finite number".into()),
                        ));
                    }
                }
                if lo > hi {
                    return Err(out_of_range(
                        &format!("{field}.hi"),
                        hi,
                        unit,
                        Expected::Other(format!("a finite number >= lo = {}", number(lo))),
                    ));
                }
            }
        }
        Ok(*self)
    }

    /// One value about `nominal`, from `rng` (a lognormal or normal uses two words, a uniform
    /// one).
    pub fn sample(&self, nominal: f64, rng: &mut DrawRng) -> f64 {
        match *self {
            Distribution::Lognormal { sigma } => nominal * (sigma * rng.standard_normal()).exp(),
            Distribution::Normal { sd } => nominal + sd * rng.standard_normal(),
            Distribution::Uniform { lo, hi } => lo + (hi - lo) * rng.uniform(),
        }
    }
}

/// What a distribution's table holds: a number, a list of numbers or named numbers.
enum DistArgs {
    Scalar(f64),
    List(Vec<f64>),
    Fields(Vec<(String, f64)>),
}

impl<'de> Deserialize<'de> for DistArgs {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = DistArgs;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, a list [lo, hi] or a table of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<DistArgs, E> {
                Ok(DistArgs::Scalar(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<DistArgs, E> {
                Ok(DistArgs::Scalar(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<DistArgs, E> {
                Ok(DistArgs::Scalar(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<DistArgs, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = a.next_element::<f64>()? {
                    if out.len() == 2 {
                        return Err(serde::de::Error::custom(
                            "a uniform takes two bounds [lo, hi], got more",
                        ));
                    }
                    out.push(x);
                }
                Ok(DistArgs::List(out))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<DistArgs, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = a.next_key::<String>()? {
                    if out.len() == 2 {
                        return Err(serde::de::Error::custom(format!(
                            "unexpected key `{k}`: a distribution has at most two numbers"
                        )));
                    }
                    out.push((k, a.next_value::<f64>()?));
                }
                Ok(DistArgs::Fields(out))
            }
        }
        d.deserialize_any(V)
    }
}

impl DistArgs {
    /// The named numbers `names` of distribution `kind` (a scalar stands for the only one, a
    /// list for them in order).
    fn take<E: serde::de::Error>(self, kind: &str, names: &[&str]) -> Result<Vec<f64>, E> {
        let form = if names.len() == 1 {
            format!("{{ {kind} = X }} or {{ {kind} = {{ {} = X }} }}", names[0])
        } else {
            format!(
                "{{ {kind} = [{0}, {1}] }} or {{ {kind} = {{ {0} = …, {1} = … }} }}",
                names[0], names[1]
            )
        };
        match self {
            DistArgs::Scalar(x) if names.len() == 1 => Ok(vec![x]),
            DistArgs::List(v) if v.len() == names.len() => Ok(v),
            DistArgs::Fields(f) => {
                let mut out = vec![f64::NAN; names.len()];
                let mut seen = vec![false; names.len()];
                for (k, v) in f {
                    let Some(i) = names.iter().position(|n| *n == k) else {
                        return Err(E::custom(format!(
                            "unknown key `{k}` of a {kind} distribution: expected {form}"
                        )));
                    };
                    out[i] = v;
                    seen[i] = true;
                }
                if let Some(i) = seen.iter().position(|s| !s) {
                    return Err(E::custom(format!(
                        "a {kind} distribution needs `{}`: expected {form}",
                        names[i]
                    )));
                }
                Ok(out)
            }
            _ => Err(E::custom(format!("expected {form}"))),
        }
    }
}

impl<'de> Deserialize<'de> for Distribution {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Distribution;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a distribution: { lognormal = SIGMA }, { normal = SD } or \
                     { uniform = [LO, HI] } (or the long forms with named keys)",
                )
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Distribution, A::Error> {
                use serde::de::Error as _;
                let Some(kind) = a.next_key::<String>()? else {
                    return Err(A::Error::custom(
                        "an empty distribution: expected one of lognormal, normal, uniform",
                    ));
                };
                let d = match kind.as_str() {
                    "lognormal" => Distribution::Lognormal {
                        sigma: a.next_value::<DistArgs>()?.take(&kind, &["sigma"])?[0],
                    },
                    "normal" => Distribution::Normal {
                        sd: a.next_value::<DistArgs>()?.take(&kind, &["sd"])?[0],
                    },
                    "uniform" => {
                        let v = a.next_value::<DistArgs>()?.take(&kind, &["lo", "hi"])?;
                        Distribution::Uniform { lo: v[0], hi: v[1] }
                    }
                    other => {
                        return Err(A::Error::custom(format!(
                            "unknown distribution `{other}`: expected one of lognormal, normal, \
                             uniform"
                        )));
                    }
                };
                if let Some(more) = a.next_key::<String>()? {
                    return Err(A::Error::custom(format!(
                        "one distribution per parameter: got `{kind}` and `{more}`"
                    )));
                }
                Ok(d)
            }
        }
        d.deserialize_map(V)
    }
}

/// P10 / P50 / P90 of a sketch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bands {
    /// 10th percentile.
    pub p10: f64,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
}

/// Mergeable streaming quantiles with relative error `α` (module docs). Serialisable (serde), so
/// that chunks computed elsewhere (a Dask worker) can be gathered and merged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "SketchWire", try_from = "SketchWire")]
pub struct QuantileSketch {
    rel_error: f64,
    ln_gamma: f64,
    pos: BTreeMap<i32, u64>,
    neg: BTreeMap<i32, u64>,
    zeros: u64,
    count: u64,
    non_finite: u64,
    min: f64,
    max: f64,
}

/// The serialised form of a [`QuantileSketch`]: buckets as `(index, count)` lists, `min`/`max`
/// absent when empty (JSON has no infinity). Read back through [`QuantileSketch::new`], so a
/// tampered relative error is refused.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SketchWire {
    rel_error: f64,
    pos: Vec<(i32, u64)>,
    neg: Vec<(i32, u64)>,
    zeros: u64,
    count: u64,
    non_finite: u64,
    min: Option<f64>,
    max: Option<f64>,
}

impl From<QuantileSketch> for SketchWire {
    fn from(s: QuantileSketch) -> Self {
        SketchWire {
            rel_error: s.rel_error,
            min: s.min(),
            max: s.max(),
            pos: s.pos.into_iter().collect(),
            neg: s.neg.into_iter().collect(),
            zeros: s.zeros,
            count: s.count,
            non_finite: s.non_finite,
        }
    }
}

impl TryFrom<SketchWire> for QuantileSketch {
    type Error = ModelError;
    fn try_from(w: SketchWire) -> Result<Self, ModelError> {
        let mut s = QuantileSketch::new(w.rel_error)?;
        let total: u64 = w
            .pos
            .iter()
            .chain(&w.neg)
            .map(|&(_, c)| c)
            .fold(w.zeros, u64::saturating_add);
        let bounded = |x: Option<f64>| x.is_none_or(f64::is_finite);
        if total != w.count
            || (w.count > 0) != (w.min.is_some() && w.max.is_some())
            || !bounded(w.min)
            || !bounded(w.max)
        {
            return Err(ModelError::Invalid {
                field: "sketch".into(),
                message: "inconsistent quantile sketch (bucket counts, count and min/max \
                          disagree)"
                    .into(),
            });
        }
        s.pos = w.pos.into_iter().collect();
        s.neg = w.neg.into_iter().collect();
        s.zeros = w.zeros;
        s.count = w.count;
        s.non_finite = w.non_finite;
        s.min = w.min.unwrap_or(f64::INFINITY);
        s.max = w.max.unwrap_or(f64::NEG_INFINITY);
        Ok(s)
    }
}

impl QuantileSketch {
    /// Default relative error `α` of reported quantiles (0.1 %).
    pub const DEFAULT_REL_ERROR: f64 = 1e-3;
    /// Accepted range of `α`.
    pub const REL_ERROR_RANGE: (f64, f64) = (1e-6, 0.1);

    /// An empty sketch whose quantiles are within `rel_error` (relative) of the sample's.
    ///
    /// # Errors
    /// `rel_error` outside [`Self::REL_ERROR_RANGE`].
    pub fn new(rel_error: f64) -> Result<Self, ModelError> {
        let (lo, hi) = Self::REL_ERROR_RANGE;
        if !(rel_error.is_finite() && (lo..=hi).contains(&rel_error)) {
            return Err(out_of_range(
                "quantile_rel_error",
                rel_error,
                "",
                Expected::Other(format!("a finite number in [{lo}, {hi}]")),
            ));
        }
        let gamma = (1.0 + rel_error) / (1.0 - rel_error);
        Ok(Self {
            rel_error,
            ln_gamma: gamma.ln(),
            pos: BTreeMap::new(),
            neg: BTreeMap::new(),
            zeros: 0,
            count: 0,
            non_finite: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        })
    }

    /// The relative error `α`.
    pub fn rel_error(&self) -> f64 {
        self.rel_error
    }

    #[inline]
    fn index(&self, magnitude: f64) -> i32 {
        // |ln x| ≤ 745 and ln γ ≥ 2·10⁻⁶: the index fits an i32.
        (magnitude.ln() / self.ln_gamma).ceil() as i32
    }

    /// Counts one value; a NaN or infinity is counted in [`Self::non_finite`] only.
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.non_finite += 1;
            return;
        }
        self.count += 1;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        if x > 0.0 {
            *self.pos.entry(self.index(x)).or_insert(0) += 1;
        } else if x < 0.0 {
            *self.neg.entry(self.index(-x)).or_insert(0) += 1;
        } else {
            self.zeros += 1;
        }
    }

    /// Adds the counts of `other` (another chunk of the same run).
    ///
    /// # Errors
    /// The two sketches have different relative errors.
    pub fn merge(&mut self, other: &QuantileSketch) -> Result<(), ModelError> {
        if other.rel_error != self.rel_error {
            return Err(ModelError::Invalid {
                field: "quantile_rel_error".into(),
                message: format!(
                    "cannot merge sketches of relative error {} and {}",
                    self.rel_error, other.rel_error
                ),
            });
        }
        for (map, theirs) in [(&mut self.pos, &other.pos), (&mut self.neg, &other.neg)] {
            for (&i, &c) in theirs {
                *map.entry(i).or_insert(0) += c;
            }
        }
        self.zeros += other.zeros;
        self.count += other.count;
        self.non_finite += other.non_finite;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
        Ok(())
    }

    /// Finite values counted.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// Non-finite values seen (excluded from the quantiles).
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }
    /// Smallest finite value (`None` when empty).
    pub fn min(&self) -> Option<f64> {
        (self.count > 0).then_some(self.min)
    }
    /// Largest finite value (`None` when empty).
    pub fn max(&self) -> Option<f64> {
        (self.count > 0).then_some(self.max)
    }
    /// Occupied buckets (the memory in use, ≈ 40 bytes each).
    pub fn bucket_count(&self) -> usize {
        self.pos.len() + self.neg.len() + usize::from(self.zeros > 0)
    }

    /// The quantile `q ∈ [0, 1]`: within `α` (relative) of the lower order statistic
    /// `x₍⌊q(n−1)⌋₎`; exactly the minimum at 0 and the maximum at 1. `None` when the sketch is
    /// empty or `q` is outside `[0, 1]`.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 || !(0.0..=1.0).contains(&q) {
            return None;
        }
        if q == 0.0 {
            return Some(self.min);
        }
        if q == 1.0 {
            return Some(self.max);
        }
        let rank = (q * (self.count - 1) as f64).floor() as u64;
        let rep = |i: i32| 2.0 * (i as f64 * self.ln_gamma).exp() / (1.0 + self.ln_gamma.exp());
        let mut seen = 0u64;
        let value = 'found: {
            for (&i, &c) in self.neg.iter().rev() {
                seen += c;
                if seen > rank {
                    break 'found -rep(i);
                }
            }
            seen += self.zeros;
            if seen > rank {
                break 'found 0.0;
            }
            for (&i, &c) in &self.pos {
                seen += c;
                if seen > rank {
                    break 'found rep(i);
                }
            }
            self.max
        };
        Some(value.clamp(self.min, self.max))
    }

    /// P10, P50 and P90 (`None` when empty).
    pub fn bands(&self) -> Option<Bands> {
        Some(Bands {
            p10: self.quantile(0.1)?,
            p50: self.quantile(0.5)?,
            p90: self.quantile(0.9)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Φ⁻¹(0.9).
    const Z90: f64 = 1.281_551_565_544_600_4;

    fn lower_order_statistic(sorted: &[f64], q: f64) -> f64 {
        sorted[(q * (sorted.len() - 1) as f64).floor() as usize]
    }

    #[test]
    fn draws_depend_only_on_their_key() {
        let seq: Vec<u64> = (0..50)
            .map(|k| DrawRng::for_draw(7, k).next_u64())
            .collect();
        // Out of order, and after other draws consumed words: the same values.
        for k in (0..50).rev() {
            let mut other = DrawRng::for_draw(7, k + 1000);
            for _ in 0..k {
                other.next_u64();
            }
            assert_eq!(DrawRng::for_draw(7, k).next_u64(), seq[k as usize]);
        }
        // Different draws, seeds, tails and packs give different streams.
        let mut all: Vec<u64> = seq.clone();
        for key in [
            StreamKey {
                draw: 0,
                tail: 1,
                pack: 0,
            },
            StreamKey {
                draw: 0,
                tail: 0,
                pack: 1,
            },
            StreamKey {
                draw: 1,
                tail: 1,
                pack: 0,
            },
        ] {
            all.push(DrawRng::new(7, key).next_u64());
        }
        all.push(DrawRng::for_draw(8, 0).next_u64());
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), n);
        // Fixed values pin the construction (key layout, ChaCha8, stream = draw): the first
        // word of block 0 as an independent ChaCha8 gives it (the RFC 8439 block function at 8
        // rounds, 64-bit block counter in words 12–13 and stream id in words 14–15, computed in
        // Python for these keys).
        assert_eq!(DrawRng::for_draw(0, 0).next_u64(), 0x8ddb_7c12_6c0f_b9fc);
        assert_eq!(DrawRng::for_draw(7, 3).next_u64(), 0x287a_5525_883b_5ce4);
        assert_eq!(
            DrawRng::new(0, StreamKey::default()).next_u64(),
            0x8ddb_7c12_6c0f_b9fc
        );
    }

    #[test]
    fn uniforms_and_normals_have_the_right_moments() {
        let n = 50_000;
        let (mut su, mut sz, mut szz) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let mut r = DrawRng::for_draw(42, k);
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            let o = r.open_uniform();
            assert!(o > 0.0 && o < 1.0);
            let z = r.standard_normal();
            su += u;
            sz += z;
            szz += z * z;
        }
        let nf = n as f64;
        // Standard errors: 0.29/√n for the uniform mean, 1/√n and √2/√n for the normal's.
        assert!((su / nf - 0.5).abs() < 5.0 * 0.289 / nf.sqrt());
        assert!((sz / nf).abs() < 5.0 / nf.sqrt());
        assert!((szz / nf - 1.0).abs() < 5.0 * 2f64.sqrt() / nf.sqrt());
    }

    #[test]
    fn bad_distributions_name_the_field() {
        let e = Distribution::Lognormal { sigma: -0.1 }
            .validate("fade[sqrt].uncertainty.alpha", "")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fade[sqrt].uncertainty.alpha.sigma = -0.1"),
            "{e}"
        );
        let e = Distribution::Normal { sd: f64::NAN }
            .validate("battery.uncertainty.capacity_ah", "Ah")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("battery.uncertainty.capacity_ah.sd = NaN Ah"),
            "{e}"
        );
        let e = Distribution::Uniform { lo: 2.0, hi: 1.0 }
            .validate("x", "m")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "invalid x.hi = 1 m: expected a finite number >= lo = 2");
        let e = Distribution::Uniform {
            lo: f64::NEG_INFINITY,
            hi: 1.0,
        }
        .validate("x", "m")
        .unwrap_err()
        .to_string();
        assert!(e.contains("x.lo"), "{e}");
        assert!(
            Distribution::Lognormal { sigma: 6.0 }
                .validate("x", "")
                .is_err()
        );
        assert!(
            Distribution::Uniform { lo: 1.0, hi: 1.0 }
                .validate("x", "")
                .is_ok()
        );
        assert!(
            Distribution::Lognormal { sigma: 0.0 }
                .validate("x", "")
                .is_ok()
        );
    }

    #[test]
    fn sketch_rejects_bad_relative_errors_and_mismatched_merges() {
        assert!(QuantileSketch::new(0.0).is_err());
        assert!(QuantileSketch::new(f64::NAN).is_err());
        assert!(QuantileSketch::new(0.5).is_err());
        let mut a = QuantileSketch::new(1e-3).unwrap();
        assert_eq!(a.quantile(0.5), None);
        assert_eq!(a.bands(), None);
        let b = QuantileSketch::new(1e-2).unwrap();
        assert!(a.merge(&b).is_err());
        a.add(1.0);
        assert_eq!(a.quantile(1.5), None);
        assert_eq!(a.quantile(f64::NAN), None);
        assert_eq!(a.quantile(0.5), Some(1.0));
    }

    #[test]
    fn lognormal_median_and_bands_match_the_analytic_values() {
        // α of a √n law, lognormal σ = 0.1: median α₀, P90/P10 = e^{±1.2816 σ}.
        let (alpha0, sigma, n) = (2.41e-3, 0.1, 100_000u64);
        let d = Distribution::Lognormal { sigma }
            .validate("alpha", "")
            .unwrap();
        let mut sketch = QuantileSketch::new(1e-4).unwrap();
        let mut xs = Vec::with_capacity(n as usize);
        for k in 0..n {
            let x = d.sample(alpha0, &mut DrawRng::for_draw(2026, k));
            sketch.add(x);
            xs.push(x);
        }
        xs.sort_by(f64::total_cmp);
        // The sketch is within α of the sample's order statistics.
        for q in [0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99] {
            let exact = lower_order_statistic(&xs, q);
            let got = sketch.quantile(q).unwrap();
            assert!((got / exact - 1.0).abs() <= 1e-4 * (1.0 + 1e-9), "q={q}");
        }
        // The sample quantiles are within 4 standard errors of the analytic ones:
        // sd(x̂_q) = √(q(1−q)/n) / f(x_q) with the lognormal density f.
        let bands = sketch.bands().unwrap();
        for (q, z, got) in [
            (0.1, -Z90, bands.p10),
            (0.5, 0.0, bands.p50),
            (0.9, Z90, bands.p90),
        ] {
            let x = alpha0 * (sigma * z).exp();
            let density = (-0.5 * z * z).exp() / (x * sigma * (2.0 * std::f64::consts::PI).sqrt());
            let se = (q * (1.0 - q) / n as f64).sqrt() / density;
            assert!(
                (got - x).abs() < 4.0 * se + 1e-4 * x,
                "q={q}: {got} vs {x} ± {se}"
            );
        }
        // Memory: buckets span ln(max/min)/ln γ, far below n.
        assert!(sketch.bucket_count() < 10_000, "{}", sketch.bucket_count());
    }

    #[test]
    fn p10_p90_covers_80_percent_of_fresh_draws() {
        // Bands from one run cover ≈ 80 % of an independent run (truth known: same law).
        let d = Distribution::Lognormal { sigma: 0.3 };
        let mut sketch = QuantileSketch::new(1e-3).unwrap();
        for k in 0..20_000 {
            sketch.add(d.sample(1.0, &mut DrawRng::for_draw(1, k)));
        }
        let b = sketch.bands().unwrap();
        let n = 20_000;
        let inside = (0..n)
            .map(|k| d.sample(1.0, &mut DrawRng::for_draw(2, k)))
            .filter(|x| (b.p10..=b.p90).contains(x))
            .count();
        let cover = inside as f64 / n as f64;
        // sd of the coverage ≈ √(0.8·0.2/n) ≈ 0.003, plus the bands' own sampling error.
        assert!((cover - 0.8).abs() < 0.02, "{cover}");
    }

    #[test]
    fn any_chunking_and_merge_order_gives_the_same_sketch() {
        let d = Distribution::Normal { sd: 1.0 };
        let xs: Vec<f64> = (0..10_000)
            .map(|k| d.sample(0.0, &mut DrawRng::for_draw(9, k)))
            .chain([0.0, -0.0, f64::NAN, f64::INFINITY])
            .collect();
        let mut one = QuantileSketch::new(1e-3).unwrap();
        xs.iter().for_each(|&x| one.add(x));
        for split in [1, 2, 3, 7, 1000] {
            let chunks: Vec<QuantileSketch> = xs
                .chunks(xs.len().div_ceil(split))
                .map(|c| {
                    let mut s = QuantileSketch::new(1e-3).unwrap();
                    c.iter().for_each(|&x| s.add(x));
                    s
                })
                .collect();
            let mut merged = QuantileSketch::new(1e-3).unwrap();
            for c in chunks.iter().rev() {
                merged.merge(c).unwrap();
            }
            assert_eq!(merged, one, "split {split}");
        }
        assert_eq!(one.count(), 10_002);
        assert_eq!(one.non_finite(), 2);
        // Negative values and zero: the normal's bands are symmetric about 0.
        let b = one.bands().unwrap();
        assert!(
            (b.p10 + Z90).abs() < 0.05 && (b.p90 - Z90).abs() < 0.05,
            "{b:?}"
        );
        assert!(b.p50.abs() < 0.05);
        assert_eq!(one.quantile(0.0), one.min());
        assert_eq!(one.quantile(1.0), one.max());
    }

    #[test]
    fn sketch_error_bound_holds_on_awkward_data() {
        // Values spanning 600 decades, both signs, repeated values.
        let mut xs: Vec<f64> = (0..3000)
            .map(|k| {
                let m = DrawRng::for_draw(5, k).uniform();
                let s = if k % 3 == 0 { -1.0 } else { 1.0 };
                s * 10f64.powf(600.0 * m - 300.0)
            })
            .chain(std::iter::repeat_n(42.0, 500))
            .collect();
        let mut sk = QuantileSketch::new(1e-2).unwrap();
        xs.iter().for_each(|&x| sk.add(x));
        xs.sort_by(f64::total_cmp);
        for i in 0..=100 {
            let q = i as f64 / 100.0;
            let exact = lower_order_statistic(&xs, q);
            let got = sk.quantile(q).unwrap();
            assert!(
                (got - exact).abs() <= 1e-2 * (1.0 + 1e-9) * exact.abs(),
                "q={q}"
            );
        }
    }

    #[test]
    fn distributions_read_from_toml() {
        #[derive(Deserialize)]
        struct Spec {
            alpha: Distribution,
        }
        let read = |t: &str| toml::from_str::<Spec>(t).map(|s| s.alpha);
        assert_eq!(
            read("alpha = { lognormal = { sigma = 0.1 } }").unwrap(),
            Distribution::Lognormal { sigma: 0.1 }
        );
        assert_eq!(
            read("alpha = { normal = { sd = 2e-4 } }").unwrap(),
            Distribution::Normal { sd: 2e-4 }
        );
        assert_eq!(
            read("[alpha.uniform]\nlo = 1\nhi = 2.5").unwrap(),
            Distribution::Uniform { lo: 1.0, hi: 2.5 }
        );
        let e = read("alpha = { lognormal = { sigma = 0.1, sd = 1 } }").unwrap_err();
        assert!(
            e.to_string().contains("unknown key `sd` of a lognormal"),
            "{e}"
        );
        let e = read("alpha = { beta = { a = 1 } }").unwrap_err();
        assert!(e.to_string().contains("unknown distribution `beta`"), "{e}");
        // The shorthand forms.
        assert_eq!(
            read("alpha = { lognormal = 0.1 }").unwrap(),
            Distribution::Lognormal { sigma: 0.1 }
        );
        assert_eq!(
            read("alpha = { normal = 2 }").unwrap(),
            Distribution::Normal { sd: 2.0 }
        );
        assert_eq!(
            read("alpha = { uniform = [1, 2.5] }").unwrap(),
            Distribution::Uniform { lo: 1.0, hi: 2.5 }
        );
        for (bad, says) in [
            ("alpha = { uniform = 1 }", "expected { uniform = [lo, hi] }"),
            ("alpha = { uniform = [1, 2, 3] }", "two bounds"),
            ("alpha = { uniform = { lo = 1 } }", "needs `hi`"),
            (
                "alpha = { lognormal = 0.1, normal = 1 }",
                "one distribution per",
            ),
            ("alpha = {}", "an empty distribution"),
            ("alpha = 0.1", "a distribution"),
        ] {
            let e = read(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        // Long form out, either form in.
        let back: Spec = toml::from_str(
            &toml::to_string(&std::collections::BTreeMap::from([(
                "alpha",
                Distribution::Uniform { lo: 1.0, hi: 2.0 },
            )]))
            .unwrap(),
        )
        .unwrap();
        assert_eq!(back.alpha, Distribution::Uniform { lo: 1.0, hi: 2.0 });
    }

    proptest! {
        #[test]
        fn sketch_quantiles_are_within_alpha_and_merges_are_exact(
            xs in prop::collection::vec(
                prop_oneof![-1e6f64..1e6, 1e-9f64..1e-3, Just(0.0), Just(7.5)], 1..400),
            log_alpha in -5.0f64..-1.0,
            cut in 0usize..400,
            q in 0.0f64..=1.0,
        ) {
            let alpha = 10f64.powf(log_alpha);
            let mut one = QuantileSketch::new(alpha).unwrap();
            xs.iter().for_each(|&x| one.add(x));
            let cut = cut.min(xs.len());
            let mut a = QuantileSketch::new(alpha).unwrap();
            let mut b = QuantileSketch::new(alpha).unwrap();
            xs[..cut].iter().for_each(|&x| a.add(x));
            xs[cut..].iter().for_each(|&x| b.add(x));
            b.merge(&a).unwrap();
            prop_assert_eq!(&b, &one);
            let mut sorted = xs.clone();
            sorted.sort_by(f64::total_cmp);
            let exact = lower_order_statistic(&sorted, q);
            let got = one.quantile(q).unwrap();
            prop_assert!((got - exact).abs() <= alpha * (1.0 + 1e-9) * exact.abs(),
                "q={} got {} exact {}", q, got, exact);
        }
    }
}
