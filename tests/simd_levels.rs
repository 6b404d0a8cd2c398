//! Every vectorised kernel gives the same bits on every SIMD level this machine supports
//! and on the baseline (`vesta_linalg::simd`): filters and their 1-D passes for every
//! border and every kernel path (3x3 and 5x5 unrolled, any size, symmetric and not,
//! separable), gradients, Harris and Shi–Tomasi responses, detected corners, RANSAC fits,
//! the slice kernels of `vesta-linalg` and the Kalman filter bank, on seeded random inputs whose widths fall on
//! and off the vector width.
//!
//! This is the only test that moves the process-wide level; the others run on whatever
//! level is active, which cannot change their results if this test passes.

use glam::{DVec2, DVec3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use vesta_conv::simd::{self, SimdLevel};
use vesta_conv::{Image, Kernel, SeparableKernel, convolve, correlate, filter_row, kernels};
use vesta_features::{
    CornerParams, HarrisParams, Window, detect_corners, gradient_magnitude, gradient_orientation,
};
use vesta_features::{Smoothing, gradients, harris_response, shi_tomasi_response, smooth};
use vesta_ransac::{LineEstimator, PlaneEstimator, RansacParams, ransac};
use vesta_tests::BORDERS;

/// Shapes around the vector widths (4, 8, 16 lanes) and the column strips.
const SHAPES: [(usize, usize); 7] = [(1, 1), (2, 3), (5, 7), (9, 16), (17, 33), (40, 71), (33, 300)];

/// One named result, as bits.
type Outputs = Vec<(String, Vec<u64>)>;

fn bits(img: &Image) -> Vec<u64> {
    img.data().iter().map(|v| u64::from(v.to_bits())).collect()
}

fn random_image(rng: &mut StdRng, rows: usize, cols: usize) -> Image {
    // a wide dynamic range, so that a changed rounding would show in the low bits
    Image::from_fn(rows, cols, |_, _| rng.random_range(-1.0f32..1.0) * 10f32.powi(rng.random_range(-3..3)))
}

/// Everything the test compares, computed on the level active now.
fn outputs() -> Outputs {
    let mut out = Outputs::new();
    let mut rng = StdRng::seed_from_u64(20261218);
    let k2d: Vec<Kernel> = [(3, 3), (5, 5), (3, 5), (7, 7), (1, 9), (11, 1)]
        .into_iter()
        .map(|(r, c)| {
            Kernel::new(r, c, (0..r * c).map(|_| rng.random_range(-1.0f32..1.0)).collect()).unwrap()
        })
        .collect();
    let separable = [
        kernels::gaussian(0.8).unwrap(),
        kernels::gaussian(2.0).unwrap(),
        kernels::gaussian(3.5).unwrap(), // 29 taps: past the unrolled symmetric sizes
        kernels::box_filter(5).unwrap(),
        SeparableKernel::new(vec![0.25, -0.5, 1.0], vec![1.0, 2.0, -3.0, 0.5, 0.125]).unwrap(),
    ];
    for (rows, cols) in SHAPES {
        let img = random_image(&mut rng, rows, cols);
        for border in BORDERS {
            let tag = |what: &str| format!("{what} {rows}x{cols} {border:?}");
            for k in &k2d {
                let (kr, kc) = (k.rows(), k.cols());
                out.push((tag(&format!("convolve {kr}x{kc}")), bits(&convolve(&img, k, border).unwrap())));
                out.push((tag(&format!("correlate {kr}x{kc}")), bits(&correlate(&img, k, border).unwrap())));
            }
            for (i, k) in separable.iter().enumerate() {
                out.push((tag(&format!("separable #{i}")), bits(&convolve(&img, k, border).unwrap())));
            }
            out.push((tag("smooth gaussian3"), bits(&smooth(&img, Smoothing::Gaussian3, border).unwrap())));
            let g = gradients(&img, border).unwrap();
            out.push((tag("gradient h"), bits(&g.h)));
            out.push((tag("gradient v"), bits(&g.v)));
            out.push((tag("magnitude"), bits(&gradient_magnitude(&img, border).unwrap())));
            out.push((tag("orientation"), bits(&gradient_orientation(&img, border).unwrap())));
            for window in [Window::Box { side: 3 }, Window::Gaussian { sigma: 1.0 }, Window::Box { side: 7 }]
            {
                let h = harris_response(&img, &HarrisParams::default().with_window(window), border).unwrap();
                out.push((tag(&format!("harris {window:?}")), bits(&h)));
                out.push((
                    tag(&format!("shi-tomasi {window:?}")),
                    bits(&shi_tomasi_response(&img, window, border).unwrap()),
                ));
            }
            let corners = detect_corners(&img, &CornerParams::default(), border).unwrap();
            let c = corners.iter().flat_map(|c| [c.row, c.col, c.response]).map(|v| u64::from(v.to_bits()));
            out.push((tag("corners"), c.collect()));
        }
        // the public 1-D pass, with odd and even tap counts
        for taps in [3usize, 4, 5, 8, 25, 26] {
            let w: Vec<f32> = (0..taps).map(|_| rng.random_range(-1.0f32..1.0)).collect();
            let src: Vec<f32> = (0..cols + taps - 1).map(|_| rng.random_range(-1.0f32..1.0)).collect();
            let mut row = vec![0.0; cols];
            filter_row(&src, &w, &mut row).unwrap();
            out.push((
                format!("filter_row {taps} taps {cols}"),
                row.iter().map(|v| u64::from(v.to_bits())).collect(),
            ));
        }
    }
    // RANSAC: a line and a plane with outliers; the fit holds every score in f64
    let line: Vec<DVec2> = (0..997)
        .map(|i| {
            let t = f64::from(i) * 0.1;
            if i % 3 == 0 {
                DVec2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0))
            } else {
                DVec2::new(t, 0.4 * t - 3.0 + rng.random_range(-0.05..0.05))
            }
        })
        .collect();
    let plane: Vec<DVec3> = (0..503)
        .map(|i| {
            let (x, y) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let z = if i % 4 == 0 { rng.random_range(-9.0..9.0) } else { 0.2 * x - 0.7 * y + 1.0 };
            DVec3::new(x, y, z)
        })
        .collect();
    let params = RansacParams::default().with_threshold(0.1);
    let fit = ransac(&LineEstimator, &line, &params, &mut StdRng::seed_from_u64(1)).unwrap();
    out.push(("ransac line".into(), format!("{fit:?}").bytes().map(u64::from).collect()));
    let fit = ransac(&PlaneEstimator, &plane, &params, &mut StdRng::seed_from_u64(2)).unwrap();
    out.push(("ransac plane".into(), format!("{fit:?}").bytes().map(u64::from).collect()));
    // the slice kernels, across the 32-lane blocks
    for n in [0usize, 1, 31, 32, 33, 100, 1000] {
        let u: Vec<f64> = (0..n).map(|_| rng.random_range(-1e3..1e3)).collect();
        let v: Vec<f64> = (0..n).map(|_| rng.random_range(-1e-3..1e-3)).collect();
        let w: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..2.0)).collect();
        let d = vesta_linalg::dot(&u, &v).unwrap().to_bits();
        let wd = vesta_linalg::weighted_dot(&w, &u, &v).unwrap().to_bits();
        let mut bad = u.clone();
        if n > 0 {
            bad[n / 2] = f64::NAN;
        }
        let nf = vesta_linalg::first_non_finite(&bad).map_or(u64::MAX, |i| i as u64);
        out.push((format!("dot products {n}"), vec![d, wd, nf]));
    }
    // the filter bank: a partial last block, masked and whole steps, both forms
    for form in [vesta_kalman::CovarianceForm::Joseph, vesta_kalman::CovarianceForm::Conditioning] {
        out.push((format!("filter bank {form:?}"), bank_bits(&mut rng, form)));
    }
    out
}

/// Means and covariances of a bank of 21 filters after 30 steps.
fn bank_bits(rng: &mut StdRng, form: vesta_kalman::CovarianceForm) -> Vec<u64> {
    use vesta_kalman::{FixedKalman, FixedSystem, KalmanBank, small};
    let dt = 0.1;
    let sys = FixedSystem::<4, 2, 1>::new(
        [[1.0, 0.0, dt, 0.0], [0.0, 1.0, 0.0, dt], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        [[0.0], [0.0], [dt], [0.5 * dt]],
        [[1.0, 0.0, 0.0, 0.0], [0.3, 1.0, 0.0, 0.0]],
        [[1e-3, 0.0, 2e-4, 0.0], [0.0, 1e-3, 0.0, 2e-4], [2e-4, 0.0, 1e-2, 0.0], [0.0, 2e-4, 0.0, 1e-2]],
        [[0.25, 0.05], [0.05, 0.3]],
    )
    .unwrap();
    let mut bank = KalmanBank::shared(&sys).with_form(form);
    for i in 0..21 {
        let prior =
            FixedKalman::new([f64::from(i), -1.0, 0.5, 0.0], small::identity()).unwrap().with_form(form);
        bank.push(&prior).unwrap();
    }
    for t in 0..30 {
        let ys: Vec<[f64; 2]> =
            (0..21).map(|_| [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)]).collect();
        let masks: Vec<[bool; 2]> = (0..21).map(|i| [(i + t) % 5 != 0, (i * t) % 7 != 3]).collect();
        let us: Vec<[f64; 1]> = (0..21).map(|_| [rng.random_range(-1.0..1.0)]).collect();
        bank.step(&ys, (t % 2 == 1).then_some(&masks[..]), Some(&us)).unwrap();
    }
    (0..21)
        .flat_map(|i| {
            let (m, c) = (bank.mean(i).unwrap(), bank.cov(i).unwrap());
            m.into_iter().chain(c.into_iter().flatten()).map(f64::to_bits).collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn every_simd_level_gives_the_baseline_bits() {
    let before = simd::set_max_simd_level(Some(SimdLevel::Baseline));
    assert_eq!(simd::simd_level(), SimdLevel::Baseline);
    let reference = outputs();
    let levels = SimdLevel::supported();
    eprintln!("comparing {} results on {:?}", reference.len(), levels);
    for &level in &levels[1..] {
        simd::set_max_simd_level(Some(level));
        assert_eq!(simd::simd_level(), level, "the cap must take effect");
        let got = outputs();
        assert_eq!(got.len(), reference.len());
        for ((name, want), (_, have)) in reference.iter().zip(&got) {
            if want != have {
                let at = want.iter().zip(have).position(|(a, b)| a != b);
                panic!("{name}: {level} differs from the baseline (first at {at:?})");
            }
        }
    }
    simd::set_max_simd_level(before);
    // on x86-64 this machine has at least x86-64-v2, so the test compared two levels or more
    #[cfg(target_arch = "x86_64")]
    assert!(levels.len() >= 2, "only the baseline is supported: {levels:?}");
}
