//! Isotonic regression: the non-increasing sequence closest to data in weighted least squares,
//! by pool-adjacent-violators (Ayer et al., *Ann. Math. Statist.* 26 (1955) 641–647).
//!
//! ```text
//! minimise Σ w_k (x_k − y_k)²   subject to   x_1 ≥ x_2 ≥ … ≥ x_n
//! ```
//!
//! Adjacent values that violate the order are pooled into their weighted mean until none does;
//! O(n). Used for a collapsed discharge curve `F(D)`, which must not rise with `D`.

/// The non-increasing weighted least-squares fit of `y` with weights `w` (same length; a
/// shorter `w` truncates `y`). Weights should be positive.
///
/// ```
/// let x = ea_fit::isotonic::non_increasing(&[3.0, 1.0, 2.0, 0.0], &[1.0; 4]);
/// assert_eq!(x, vec![3.0, 1.5, 1.5, 0.0]);
/// ```
pub fn non_increasing(y: &[f64], w: &[f64]) -> Vec<f64> {
    // Blocks of (Σ w y, Σ w, count): the mean is formed once per block at the end.
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(y.len().min(w.len()));
    for (&v, &wt) in y.iter().zip(w) {
        blocks.push((v * wt, wt, 1));
        while let [.., a, b] = blocks[..] {
            if b.0 / b.1 <= a.0 / a.1 {
                break;
            }
            blocks.pop();
            let last = blocks.last_mut().expect("two blocks");
            last.0 += b.0;
            last.1 += b.1;
            last.2 += b.2;
        }
    }
    blocks
        .into_iter()
        .flat_map(|(s, wt, k)| std::iter::repeat_n(s / wt, k))
        .collect()
}

/// [`non_increasing`] with unit weights: the closest non-increasing sequence in plain least
/// squares.
///
/// ```
/// assert_eq!(ea_fit::isotonic::non_increasing_unweighted(&[1.0, 3.0]), vec![2.0, 2.0]);
/// ```
pub fn non_increasing_unweighted(y: &[f64]) -> Vec<f64> {
    non_increasing(y, &vec![1.0; y.len()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_fit_is_non_increasing_and_keeps_the_weighted_mean(
            y in prop::collection::vec(-10.0f64..10.0, 1..60),
        ) {
            let w: Vec<f64> = (0..y.len()).map(|k| 1.0 + (k % 3) as f64).collect();
            let x = non_increasing(&y, &w);
            prop_assert_eq!(x.len(), y.len());
            prop_assert!(x.windows(2).all(|p| p[0] >= p[1]));
            let m = |v: &[f64]| v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>();
            prop_assert!((m(&x) - m(&y)).abs() <= 1e-9 * (1.0 + m(&y).abs()));
        }

        #[test]
        fn a_non_increasing_sequence_is_its_own_fit(
            mut y in prop::collection::vec(-10.0f64..10.0, 1..60),
        ) {
            y.sort_by(|a, b| b.total_cmp(a));
            prop_assert_eq!(non_increasing_unweighted(&y), y);
        }
    }
}
