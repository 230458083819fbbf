//! ea-fit against problems with known answers.

use ea_fit::{FitError, LevenbergMarquardt, Problem, Stop, linear_least_squares};
use nalgebra::DMatrix;

/// y = a + b x as a nonlinear problem (analytic Jacobian).
struct Line {
    x: Vec<f64>,
    y: Vec<f64>,
}
impl Problem for Line {
    fn residual_count(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for ((r, x), y) in r.iter_mut().zip(&self.x).zip(&self.y) {
            *r = p[0] + p[1] * x - y;
        }
    }
    fn jacobian(&self, _p: &[f64], j: &mut DMatrix<f64>) -> bool {
        for (i, x) in self.x.iter().enumerate() {
            j[(i, 0)] = 1.0;
            j[(i, 1)] = *x;
        }
        true
    }
}

fn line_data() -> (Vec<f64>, Vec<f64>) {
    // deterministic "noise" around y = 2 + 0.5 x
    let x: Vec<f64> = (0..12).map(|k| k as f64).collect();
    let noise = [
        0.3, -0.2, 0.1, 0.05, -0.4, 0.25, -0.1, 0.2, -0.3, 0.15, 0.0, -0.05,
    ];
    let y = x
        .iter()
        .zip(noise)
        .map(|(x, e)| 2.0 + 0.5 * x + e)
        .collect();
    (x, y)
}

/// Textbook simple-regression estimates and standard errors.
fn analytic(x: &[f64], y: &[f64]) -> (f64, f64, f64, f64) {
    let m = x.len() as f64;
    let xb = x.iter().sum::<f64>() / m;
    let yb = y.iter().sum::<f64>() / m;
    let sxx: f64 = x.iter().map(|v| (v - xb) * (v - xb)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - xb) * (b - yb)).sum();
    let b = sxy / sxx;
    let a = yb - b * xb;
    let sse: f64 = x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum();
    let s2 = sse / (m - 2.0);
    (
        a,
        b,
        (s2 * (1.0 / m + xb * xb / sxx)).sqrt(),
        (s2 / sxx).sqrt(),
    )
}

#[test]
fn linear_regression_standard_errors_match_the_formula() {
    let (x, y) = line_data();
    let (a, b, se_a, se_b) = analytic(&x, &y);
    // nonlinear solver, analytic Jacobian
    let lm = LevenbergMarquardt::builder().build().unwrap();
    let f = lm
        .minimize(
            &Line {
                x: x.clone(),
                y: y.clone(),
            },
            &[0.0, 0.0],
        )
        .unwrap();
    assert!(f.stop.converged(), "{:?}", f.stop);
    let se = f.std_errors.as_ref().unwrap();
    // an iterative solver: converged to a millionth of a standard error
    assert!((f.params[0] - a).abs() < 1e-6 * se_a, "{f:?}");
    assert!((f.params[1] - b).abs() < 1e-6 * se_b, "{f:?}");
    assert!((se[0] - se_a).abs() < 1e-10 * se_a, "{se:?} vs {se_a}");
    assert!((se[1] - se_b).abs() < 1e-10 * se_b, "{se:?} vs {se_b}");
    // the covariance is symmetric and its off-diagonal is −x̄ σ²/Sxx
    let c = f.covariance.as_ref().unwrap();
    assert!((c[(0, 1)] - c[(1, 0)]).abs() < 1e-15);
    assert!(c[(0, 1)] < 0.0);
    // the linear solve gives the same
    let rows: Vec<Vec<f64>> = x.iter().map(|&v| vec![1.0, v]).collect();
    let l = linear_least_squares(&rows, &y).unwrap();
    assert!((l.params[0] - a).abs() < 1e-12 && (l.params[1] - b).abs() < 1e-12);
    let lse = l.std_errors.unwrap();
    assert!((lse[0] - se_a).abs() < 1e-12 * se_a && (lse[1] - se_b).abs() < 1e-12 * se_b);
    assert_eq!(l.rank, 2);
}

struct Decay {
    t: Vec<f64>,
    y: Vec<f64>,
}
impl Problem for Decay {
    fn residual_count(&self) -> usize {
        self.t.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for ((r, t), y) in r.iter_mut().zip(&self.t).zip(&self.y) {
            *r = p[0] * (-p[1] * t).exp() + p[2] - y;
        }
    }
}

#[test]
fn exponential_decay_by_finite_differences() {
    let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.2).collect();
    let y: Vec<f64> = t.iter().map(|t| 5.0 * (-0.8 * t).exp() + 1.5).collect();
    let lm = LevenbergMarquardt::builder().build().unwrap();
    let f = lm
        .minimize(&Decay { t: t.clone(), y }, &[1.0, 0.1, 0.0])
        .unwrap();
    assert!(f.stop.converged(), "{:?}", f.stop);
    for (got, want) in f.params.iter().zip([5.0, 0.8, 1.5]) {
        assert!((got - want).abs() < 1e-7, "{:?}", f.params);
    }
    assert!(f.rms < 1e-8, "{}", f.rms);
    assert_eq!(f.rank, 3);
    // with noise, the true value lies within a few standard errors
    let noisy: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(k, t)| 5.0 * (-0.8 * t).exp() + 1.5 + 0.01 * ((k * 7919 % 13) as f64 - 6.0) / 6.0)
        .collect();
    let f = lm
        .minimize(&Decay { t, y: noisy }, &[1.0, 0.1, 0.0])
        .unwrap();
    let se = f.std_errors.unwrap();
    for ((got, want), s) in f.params.iter().zip([5.0, 0.8, 1.5]).zip(&se) {
        assert!(*s > 0.0 && (got - want).abs() < 5.0 * s, "{got} {want} {s}");
    }
}

#[test]
fn bounds_are_respected() {
    let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.2).collect();
    let y: Vec<f64> = t.iter().map(|t| 5.0 * (-0.8 * t).exp() + 1.5).collect();
    let lm = LevenbergMarquardt::builder()
        .bounds(vec![0.0, 0.0, 0.0], vec![10.0, 0.5, 10.0])
        .build()
        .unwrap();
    let f = lm.minimize(&Decay { t, y }, &[1.0, 0.1, 0.0]).unwrap();
    assert!(f.params[1] <= 0.5 && f.params[1] >= 0.0, "{:?}", f.params);
    assert!(
        (f.params[1] - 0.5).abs() < 1e-9,
        "the rate sits on its bound: {:?}",
        f.params
    );
    // a start outside the bounds is refused
    let e = lm.minimize(
        &Decay {
            t: vec![0.0; 5],
            y: vec![0.0; 5],
        },
        &[1.0, 0.9, 0.0],
    );
    assert!(matches!(e, Err(FitError::Problem(_))), "{e:?}");
}

/// y = (a + b) x: a and b are not separately determined.
struct Degenerate;
impl Problem for Degenerate {
    fn residual_count(&self) -> usize {
        10
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for (k, r) in r.iter_mut().enumerate() {
            let x = k as f64;
            *r = (p[0] + p[1]) * x - 3.0 * x - 0.01 * (k % 3) as f64;
        }
    }
}

#[test]
fn rank_deficient_problem_is_reported_not_nan() {
    let lm = LevenbergMarquardt::builder().build().unwrap();
    let f = lm.minimize(&Degenerate, &[0.0, 0.0]).unwrap();
    assert!(f.params.iter().all(|v| v.is_finite()), "{f:?}");
    assert!(((f.params[0] + f.params[1]) - 3.0).abs() < 1e-2, "{f:?}");
    assert_eq!(f.rank, 1);
    assert!(f.covariance.is_none() && f.std_errors.is_none());
    let e = f.require_full_rank().unwrap_err();
    assert_eq!(e, FitError::RankDeficient { rank: 1, params: 2 });
    assert!(e.to_string().contains("rank 1"), "{e}");
    // the linear solve refuses it too
    let rows: Vec<Vec<f64>> = (0..5).map(|k| vec![k as f64, 2.0 * k as f64]).collect();
    let e = linear_least_squares(&rows, &[0.0, 1.0, 2.0, 3.0, 4.0]).unwrap_err();
    assert!(
        matches!(e, FitError::RankDeficient { rank: 1, params: 2 }),
        "{e:?}"
    );
}

#[test]
fn exact_fit_has_zero_residual_and_no_variance_when_square() {
    let lm = LevenbergMarquardt::builder().build().unwrap();
    let f = lm
        .minimize(
            &Line {
                x: vec![0.0, 1.0],
                y: vec![1.0, 3.0],
            },
            &[0.0, 0.0],
        )
        .unwrap();
    assert!((f.params[0] - 1.0).abs() < 1e-12 && (f.params[1] - 2.0).abs() < 1e-12);
    assert!(matches!(
        f.stop,
        Stop::ZeroResidual | Stop::CostConverged | Stop::GradientConverged
    ));
    assert!(f.sigma2.is_none() && f.covariance.is_none());
}

#[test]
fn builder_validates_settings_and_problems() {
    assert!(
        LevenbergMarquardt::builder()
            .ftol(f64::NAN)
            .build()
            .is_err()
    );
    assert!(LevenbergMarquardt::builder().ftol(1.0).build().is_err());
    assert!(
        LevenbergMarquardt::builder()
            .max_iterations(0)
            .build()
            .is_err()
    );
    assert!(
        LevenbergMarquardt::builder()
            .initial_lambda(0.0)
            .build()
            .is_err()
    );
    assert!(LevenbergMarquardt::builder().rank_tol(0.0).build().is_err());
    assert!(
        LevenbergMarquardt::builder()
            .bounds(vec![1.0], vec![0.0])
            .build()
            .is_err()
    );
    assert!(
        LevenbergMarquardt::builder()
            .bounds(vec![0.0], vec![1.0, 2.0])
            .build()
            .is_err()
    );
    let lm = LevenbergMarquardt::builder().build().unwrap();
    let one = Line {
        x: vec![1.0],
        y: vec![1.0],
    };
    assert!(
        lm.minimize(&one, &[0.0, 0.0]).is_err(),
        "fewer residuals than parameters"
    );
    assert!(lm.minimize(&one, &[]).is_err(), "no parameters");
    let nan = Line {
        x: vec![f64::NAN, 1.0, 2.0],
        y: vec![1.0; 3],
    };
    assert!(
        lm.minimize(&nan, &[0.0, 0.0]).is_err(),
        "non-finite start residuals"
    );
}

#[test]
fn max_iterations_is_a_stop_reason() {
    let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.2).collect();
    let y: Vec<f64> = t.iter().map(|t| 5.0 * (-0.8 * t).exp() + 1.5).collect();
    let lm = LevenbergMarquardt::builder()
        .max_iterations(1)
        .build()
        .unwrap();
    let f = lm.minimize(&Decay { t, y }, &[1.0, 0.1, 0.0]).unwrap();
    assert_eq!(f.stop, Stop::MaxIterations);
    assert!(!f.stop.converged());
    assert_eq!(f.iterations, 1);
}

proptest::proptest! {
    /// Any straight line is recovered exactly, whatever the start.
    #[test]
    fn lines_are_recovered(a in -100.0f64..100.0, b in -10.0f64..10.0,
                           a0 in -50.0f64..50.0, b0 in -5.0f64..5.0) {
        let x: Vec<f64> = (0..8).map(|k| k as f64).collect();
        let y = x.iter().map(|x| a + b * x).collect();
        let f = LevenbergMarquardt::builder().build().unwrap()
            .minimize(&Line { x, y }, &[a0, b0]).unwrap();
        proptest::prop_assert!((f.params[0] - a).abs() < 1e-8 * (1.0 + a.abs()));
        proptest::prop_assert!((f.params[1] - b).abs() < 1e-8 * (1.0 + b.abs()));
    }
}

/// Residuals that are finite while their slopes are not (`√|p|` at 0): the solver stops, it
/// does not sweep a singular value decomposition of infinities forever (audit G4: a flight
/// count of 1e300 hung `fade fit`).
#[test]
fn g4_a_non_finite_jacobian_stops_the_solver() {
    struct Cusp;
    impl Problem for Cusp {
        fn residual_count(&self) -> usize {
            3
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            for (k, r) in r.iter_mut().enumerate() {
                *r = p[0].abs().sqrt() - k as f64;
            }
        }
        fn jacobian(&self, p: &[f64], jac: &mut ea_fit::DMatrix<f64>) -> bool {
            for k in 0..3 {
                jac[(k, 0)] = 0.5 / p[0].abs().sqrt();
            }
            true
        }
    }
    let fit = LevenbergMarquardt::builder()
        .build()
        .unwrap()
        .minimize(&Cusp, &[0.0])
        .unwrap();
    assert_eq!(fit.stop, Stop::NoProgress);
    assert!(fit.covariance.is_none() && fit.rank == 0, "{fit:?}");
}
