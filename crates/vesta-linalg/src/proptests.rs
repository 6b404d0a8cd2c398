//! Property tests: SPD matrices built by construction (`A Aᵀ + I`) solve back to their
//! right-hand side within the bound that the arithmetic gives.

use crate::{Cholesky, congruence, quad_form, sample_covariance, symmetrize};
use faer::{Col, Mat, Side};
use proptest::prelude::*;

/// `n`, then `n²` entries of `A`, then `n` entries of `x`, all in [-3, 3].
fn spd_case() -> impl Strategy<Value = (Mat<f64>, Col<f64>)> {
    (1usize..=10).prop_flat_map(|n| {
        (proptest::collection::vec(-3.0f64..3.0, n * n), proptest::collection::vec(-3.0f64..3.0, n)).prop_map(
            move |(a, x)| {
                let a = Mat::from_fn(n, n, |i, j| a[i * n + j]);
                let mut s = &a * a.transpose() + Mat::<f64>::identity(n, n);
                symmetrize(s.as_mut()).unwrap();
                (s, Col::from_fn(n, |i| x[i]))
            },
        )
    })
}

fn cond(s: &Mat<f64>) -> f64 {
    let ev = s.self_adjoint_eigenvalues(Side::Lower).unwrap();
    ev[ev.len() - 1] / ev[0]
}

proptest! {
    #[test]
    fn solve_recovers_x((s, x) in spd_case()) {
        let n = s.nrows();
        let b = &s * &x;
        let chol = Cholesky::new(s.as_ref()).unwrap();
        let got = chol.solve_vec(b.as_ref()).unwrap();
        let err = (&got - &x).norm_l2();
        // forward error of a backward-stable solve: ‖x̂ − x‖ ≤ c·n·ε·κ(S)·‖x‖,
        // with c = 4 covering the two triangular solves and the factorisation
        let bound = 4.0 * n as f64 * f64::EPSILON * cond(&s) * x.norm_l2().max(1e-300);
        prop_assert!(err <= bound, "err {err:e} > bound {bound:e}");
    }

    #[test]
    fn reconstruct_and_quad_forms((s, x) in spd_case()) {
        let n = s.nrows() as f64;
        let chol = Cholesky::new(s.as_ref()).unwrap();
        let r = chol.reconstruct();
        let scale = s.norm_max();
        prop_assert!((&r - &s).norm_max() <= 4.0 * n * f64::EPSILON * scale);
        // xᵀ S x > 0 and xᵀ S⁻¹ x · xᵀ S x ≥ ‖x‖⁴ (Cauchy–Schwarz)
        let q = quad_form(s.as_ref(), x.as_ref()).unwrap();
        let qi = chol.inv_quad_form(x.as_ref()).unwrap();
        let x2 = x.squared_norm_l2();
        prop_assert!(q >= 0.0 && qi >= 0.0);
        prop_assert!(q * qi >= x2 * x2 * (1.0 - 8.0 * n * f64::EPSILON * cond(&s)));
    }

    #[test]
    fn congruence_is_symmetric_psd((s, _x) in spd_case(), seed in any::<u64>()) {
        let n = s.nrows();
        let a = Mat::from_fn(2, n, |i, j| ((seed >> ((i * n + j) % 60)) & 7) as f64 - 3.5);
        let c = congruence(a.as_ref(), s.as_ref()).unwrap();
        prop_assert_eq!(c[(0, 1)], c[(1, 0)]);
        prop_assert!(c[(0, 0)] >= 0.0 && c[(1, 1)] >= 0.0);
    }

    #[test]
    fn sample_covariance_is_symmetric_and_shift_invariant(
        data in proptest::collection::vec(-5.0f64..5.0, 3 * 8),
        shift in -100.0f64..100.0,
    ) {
        let x = Mat::from_fn(8, 3, |i, j| data[i * 3 + j]);
        let y = Mat::from_fn(8, 3, |i, j| data[i * 3 + j] + shift);
        let sx = sample_covariance(x.as_ref()).unwrap();
        let sy = sample_covariance(y.as_ref()).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                prop_assert_eq!(sx[(i, j)], sx[(j, i)]);
                // centring removes the shift up to the rounding of x + shift: |shift|·ε per entry
                prop_assert!((sx[(i, j)] - sy[(i, j)]).abs() <= 64.0 * (shift.abs() + 5.0) * 5.0 * f64::EPSILON);
            }
        }
    }
}

/// A slice of any length (so that every tail length of the lane blocks occurs).
fn slice() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-1e3f64..1e3, 0..200)
}

proptest! {
    #[test]
    fn dot_kernels_match_the_naive_sums(u in slice(), v in slice(), w in slice()) {
        // slices of one length (the common prefix): the kernels' result against the naive sum
        let n = u.len().min(v.len()).min(w.len());
        let (u, v, w) = (&u[..n], &v[..n], &w[..n]);
        let naive: f64 = (0..n).map(|i| u[i] * v[i]).sum();
        let scale: f64 = (0..n).map(|i| (u[i] * v[i]).abs()).sum::<f64>() + 1.0;
        prop_assert!((crate::dot(u, v).unwrap() - naive).abs() <= 4.0 * n as f64 * f64::EPSILON * scale);
        let naive: f64 = (0..n).map(|i| w[i] * u[i] * v[i]).sum();
        let scale: f64 = (0..n).map(|i| (w[i] * u[i] * v[i]).abs()).sum::<f64>() + 1.0;
        prop_assert!((crate::weighted_dot(w, u, v).unwrap() - naive).abs() <= 4.0 * n as f64 * f64::EPSILON * scale);
    }

    #[test]
    fn dot_refuses_unequal_lengths(u in slice(), v in slice()) {
        prop_assert_eq!(crate::dot(&u, &v).is_ok(), u.len() == v.len());
    }

    #[test]
    fn first_non_finite_finds_the_first(mut x in slice(), at in 0usize..200, which in 0usize..3, again in 0usize..200) {
        prop_assert_eq!(crate::first_non_finite(&x), None);
        if !x.is_empty() {
            let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][which];
            let (at, again) = (at % x.len(), again % x.len());
            x[at] = bad;
            x[again] = bad;
            prop_assert_eq!(crate::first_non_finite(&x), Some(at.min(again)));
        }
    }
}

#[test]
fn check_finite_reports_the_first_entry_in_row_major_order() {
    let mut a = Mat::<f64>::zeros(40, 3);
    a[(30, 0)] = f64::NAN;
    a[(2, 2)] = f64::INFINITY;
    assert_eq!(
        crate::check_finite(a.as_ref()),
        Err(crate::LinalgError::NonFinite { what: "matrix", row: 2, col: 2 })
    );
    // a strided view (a transpose) takes the copying path
    assert_eq!(
        crate::check_finite(a.transpose()),
        Err(crate::LinalgError::NonFinite { what: "matrix", row: 0, col: 30 })
    );
}

proptest! {
    #[test]
    fn the_factor_is_lower_triangular_and_reconstructs(n in 1usize..80, seed in any::<u64>()) {
        // sizes past faer's block size, where its blocked factorisation uses the upper
        // triangle as workspace
        let mut state = seed | 1;
        let mut next = move || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5 };
        let a = Mat::from_fn(n, n, |_, _| next());
        let mut s = &a * a.transpose() + Mat::<f64>::identity(n, n);
        symmetrize(s.as_mut()).unwrap();
        let chol = Cholesky::new(s.as_ref()).unwrap();
        for j in 0..n {
            for i in 0..j {
                prop_assert_eq!(chol.l()[(i, j)], 0.0, "entry ({}, {}) above the diagonal", i, j);
            }
        }
        let err = (chol.reconstruct() - &s).norm_max();
        prop_assert!(err <= 8.0 * n as f64 * f64::EPSILON * s.norm_max(), "‖L Lᵀ − S‖ = {err:e}");
    }
}
