//! The homework's equations against the normal form and a brute-force minimum; recovery
//! by construction with the success rate measured against the trial-count formula; the
//! homework's own 30-point case; invariances, determinism, the options, bad input.

use crate::*;
use glam::{DMat2, DVec2, DVec3};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

/// `inliers` points on the line `n·p + c = 0` (noise `sigma` across it) and `outliers`
/// uniform in the box `[-10, 10]²`, shuffled; returns the points and which are inliers.
fn line_points(
    line: Line2,
    inliers: usize,
    outliers: usize,
    sigma: f64,
    rng: &mut StdRng,
) -> (Vec<DVec2>, Vec<bool>) {
    let noise = Normal::new(0.0, sigma).unwrap();
    let mut pts: Vec<(DVec2, bool)> = Vec::new();
    let origin = line.project(DVec2::ZERO);
    for _ in 0..inliers {
        let t = rng.random_range(-8.0..8.0);
        let e = if sigma > 0.0 { noise.sample(rng) } else { 0.0 };
        pts.push((origin + t * line.direction() + e * line.normal(), true));
    }
    for _ in 0..outliers {
        pts.push((DVec2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0)), false));
    }
    for i in (1..pts.len()).rev() {
        pts.swap(i, rng.random_range(0..=i));
    }
    pts.into_iter().unzip()
}

fn same_line(a: &Line2, b: &Line2, angle: f64, offset: f64) -> bool {
    a.normal().dot(b.normal()).abs() >= 1.0 - 0.5 * angle * angle - 1e-15
        && (a.project(DVec2::ZERO) - b.project(DVec2::ZERO)).length() <= offset
}

proptest! {
    #[test]
    fn equations_7_and_8_agree_with_the_normal_form_and_a_brute_force_minimum(
        x1 in -10.0f64..10.0, y1 in -10.0f64..10.0, dx in 0.1f64..10.0, dy in -10.0f64..10.0,
        px in -20.0f64..20.0, py in -20.0f64..20.0,
    ) {
        let (p1, p2, p) = (DVec2::new(x1, y1), DVec2::new(x1 + dx, y1 + dy), DVec2::new(px, py));
        let d2 = slope_form_squared_distance(p1, p2, p).unwrap();
        let line = Line2::through(p1, p2).unwrap();
        let normal = line.squared_residual(&p);
        prop_assert!((d2 - normal).abs() <= 1e-9 * (1.0 + normal));
        // equation 7 passes through both points, and every l(t) is on the line
        prop_assert!((slope_form_point(p1, p2, x1).unwrap() - p1).length() < 1e-9);
        prop_assert!((slope_form_point(p1, p2, x1 + dx).unwrap() - p2).length() < 1e-9 * (1.0 + dy.abs() / dx));
        prop_assert!(line.distance(slope_form_point(p1, p2, px).unwrap()) < 1e-9 * (1.0 + (dy / dx).abs() * 30.0));
        // brute force: ternary search of f(t) = |l(t) − p|², convex, over a wide bracket
        let f = |t: f64| (slope_form_point(p1, p2, t).unwrap() - p).length_squared();
        let (mut lo, mut hi) = (-100.0, 100.0);
        for _ in 0..200 {
            let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if f(a) < f(b) { hi = b } else { lo = a }
        }
        prop_assert!((f(0.5 * (lo + hi)) - d2).abs() <= 1e-7 * (1.0 + d2));
    }

    #[test]
    fn models_pass_through_their_defining_points(
        a in prop::array::uniform3(-5.0f64..5.0), b in prop::array::uniform3(-5.0f64..5.0),
        c in prop::array::uniform3(-5.0f64..5.0),
    ) {
        let (a3, b3, c3) = (DVec3::from_array(a), DVec3::from_array(b), DVec3::from_array(c));
        let (a2, b2, c2) = (a3.truncate(), b3.truncate(), c3.truncate());
        if let Some(l) = Line2::through(a2, b2) {
            let tol = 1e-12 * (1.0 + a2.length().max(b2.length()));
            prop_assert!(l.distance(a2) <= tol && l.distance(b2) <= tol);
        }
        if let Some(p) = Plane3::through(a3, b3, c3) {
            let scale = 1.0 + a3.length().max(b3.length()).max(c3.length());
            // a plane through nearly collinear points is ill-determined: scale by it
            let cond = (b3 - a3).length() * (c3 - a3).length() / (b3 - a3).cross(c3 - a3).length();
            for q in [a3, b3, c3] {
                prop_assert!(p.distance(q) <= 1e-12 * scale * cond);
            }
        }
        if let Some(k) = Circle2::through(a2, b2, c2) {
            for q in [a2, b2, c2] {
                prop_assert!(k.distance(q) <= 1e-9 * (1.0 + k.radius()));
            }
        }
    }

    #[test]
    fn the_fit_moves_with_the_points(seed in any::<u64>(), angle in -3.2f64..3.2, tx in -50.0f64..50.0, ty in -50.0f64..50.0) {
        // noise-free inliers and outliers at least 1 from the line: no point is near the
        // threshold, so rounding cannot move one across it
        let mut rng = StdRng::seed_from_u64(seed);
        let truth = Line2::new(DVec2::new(0.3, 1.0), -2.0).unwrap();
        let (pts, _) = line_points(truth, 40, 60, 0.0, &mut rng);
        let pts: Vec<DVec2> = pts.into_iter().filter(|p| truth.distance(*p) < 1e-9 || truth.distance(*p) > 1.0).collect();
        let rot = DMat2::from_angle(angle);
        let moved: Vec<DVec2> = pts.iter().map(|p| rot * *p + DVec2::new(tx, ty)).collect();
        let params = RansacParams::new(0.2, 30).with_refit(true);
        let a = ransac(&LineEstimator, &pts, &params, &mut StdRng::seed_from_u64(seed)).unwrap().unwrap();
        let b = ransac(&LineEstimator, &moved, &params, &mut StdRng::seed_from_u64(seed)).unwrap().unwrap();
        prop_assert_eq!(&a.inliers, &b.inliers);
        prop_assert_eq!(&a.hypothesis_inliers, &b.hypothesis_inliers);
        let mapped = Line2::from_point_direction(rot * a.model.project(DVec2::ZERO) + DVec2::new(tx, ty), rot * a.model.direction()).unwrap();
        prop_assert!(same_line(&mapped, &b.model, 1e-9, 1e-7), "{:?} vs {:?}", mapped, b.model);
    }

    #[test]
    fn a_seed_gives_the_same_fit(seed in any::<u64>()) {
        let (pts, _) = line_points(Line2::new(DVec2::new(1.0, -0.4), 0.5).unwrap(), 50, 70, 0.05, &mut StdRng::seed_from_u64(seed));
        let params = RansacParams::new(0.15, 100).with_confidence(0.99).with_scoring(Scoring::Msac).with_refit(true).with_local_optimization(true);
        let a = ransac(&LineEstimator, &pts, &params, &mut StdRng::seed_from_u64(seed ^ 1)).unwrap();
        let b = ransac(&LineEstimator, &pts, &params, &mut StdRng::seed_from_u64(seed ^ 1)).unwrap();
        prop_assert_eq!(a, b);
    }

    #[test]
    fn trial_count_is_monotone_and_never_panics(p in 0.0f64..=1.0, w in 0.0f64..=1.0, s in 0usize..100_000) {
        let n = trial_count(&TrialCount { confidence: p, inlier_ratio: w, sample_size: s }).unwrap();
        if p > 0.0 && s > 0 {
            prop_assert!(n >= 1);
            let surer = trial_count(&TrialCount { confidence: (p + 1.0) / 2.0, inlier_ratio: w, sample_size: s }).unwrap();
            let cleaner = trial_count(&TrialCount { confidence: p, inlier_ratio: (w + 1.0) / 2.0, sample_size: s }).unwrap();
            prop_assert!(surer >= n);
            prop_assert!(cleaner <= n);
            // N trials do reach the confidence (where N is finite)
            if n < usize::MAX {
                let miss = (n as f64 * (-w.powi(s as i32)).ln_1p()).exp();
                prop_assert!(1.0 - miss >= p - 1e-9, "p {} w {} s {}: N = {} gives {}", p, w, s, n, 1.0 - miss);
            }
        }
    }
}

#[test]
fn trial_count_edges() {
    assert_eq!(trial_count(&TrialCount { confidence: 0.99, inlier_ratio: 0.5, sample_size: 2 }).unwrap(), 17);
    assert_eq!(
        trial_count(&TrialCount { confidence: 0.99, inlier_ratio: 0.0, sample_size: 2 }).unwrap(),
        usize::MAX
    );
    assert_eq!(trial_count(&TrialCount { confidence: 0.99, inlier_ratio: 1.0, sample_size: 2 }).unwrap(), 1);
    assert_eq!(
        trial_count(&TrialCount { confidence: 1.0, inlier_ratio: 0.5, sample_size: 2 }).unwrap(),
        usize::MAX
    );
    assert_eq!(trial_count(&TrialCount { confidence: 1.0, inlier_ratio: 1.0, sample_size: 2 }).unwrap(), 1);
    assert_eq!(trial_count(&TrialCount { confidence: 0.0, inlier_ratio: 0.5, sample_size: 2 }).unwrap(), 0);
    assert_eq!(
        trial_count(&TrialCount { confidence: 0.99, inlier_ratio: 0.5, sample_size: usize::MAX }).unwrap(),
        usize::MAX
    );
    // tiny wˢ: log1p keeps it finite and right, N ≈ log(100)/wˢ
    let n = trial_count(&TrialCount { confidence: 0.99, inlier_ratio: 0.5, sample_size: 40 }).unwrap();
    let expected = 100f64.ln() * 2f64.powi(40);
    assert!((n as f64 - expected).abs() / expected < 1e-9, "{n}");
    for bad in [f64::NAN, -0.1, 1.1] {
        assert!(
            trial_count(&TrialCount { confidence: bad, inlier_ratio: 0.5, sample_size: 2 }).is_err()
                && trial_count(&TrialCount { confidence: 0.5, inlier_ratio: bad, sample_size: 2 }).is_err()
        );
    }
}

/// Runs `trials` seeded problems and returns the fraction recovered.
fn success_rate<F: FnMut(&mut StdRng) -> bool>(trials: usize, seed: u64, mut one: F) -> f64 {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..trials).filter(|_| one(&mut rng)).count() as f64 / trials as f64
}

/// Asserts a measured success rate against `1 − (1 − wˢ)^K` within four binomial
/// standard errors (the formula counts all-inlier samples; an outlier lying near the
/// model can also give a success, so the measured rate may exceed it a little).
fn check_rate(what: &str, measured: f64, w: f64, s: i32, k: i32, trials: usize) {
    let predicted = 1.0 - (1.0 - w.powi(s)).powi(k);
    let se = (predicted * (1.0 - predicted) / trials as f64).sqrt();
    eprintln!("{what}: measured {measured:.3}, predicted {predicted:.3} (K = {k}, w = {w}, s = {s})");
    assert!(measured >= predicted - 4.0 * se, "{what}: measured {measured} below predicted {predicted}");
    assert!(
        measured <= predicted + 4.0 * se + 0.05,
        "{what}: measured {measured} far above predicted {predicted}"
    );
}

#[test]
fn lines_are_recovered_as_often_as_the_formula_predicts() {
    let trials = 400;
    for (w, k) in [(0.5, 5), (0.4, 8), (0.3, 16)] {
        for (name, truth) in [
            ("oblique", Line2::new(DVec2::new(0.6, -0.8), 1.5).unwrap()),
            ("vertical", Line2::new(DVec2::new(1.0, 0.0), -2.0).unwrap()),
            ("horizontal", Line2::new(DVec2::new(0.0, 1.0), 3.0).unwrap()),
        ] {
            let n = 200;
            let inl = (w * n as f64) as usize;
            let rate = success_rate(trials, 11, |rng| {
                let (pts, _) = line_points(truth, inl, n - inl, 0.03, rng);
                let params = RansacParams::new(0.1, k as usize).with_refit(true);
                let fit = ransac(&LineEstimator, &pts, &params, rng).unwrap().unwrap();
                same_line(&fit.model, &truth, 0.02, 0.15)
            });
            check_rate(&format!("line {name}, {:.0} % outliers", 100.0 * (1.0 - w)), rate, w, 2, k, trials);
        }
    }
}

#[test]
fn planes_and_circles_are_recovered_as_often_as_the_formula_predicts() {
    let trials = 300;
    let (w, k) = (0.5, 12);
    let truth = Plane3::new(DVec3::new(0.2, -0.3, 1.0), -1.0).unwrap();
    let rate = success_rate(trials, 12, |rng| {
        let noise = Normal::new(0.0, 0.02).unwrap();
        let (u, v) = (truth.normal().any_orthonormal_pair().0, truth.normal().any_orthonormal_pair().1);
        let base = -truth.offset() * truth.normal();
        let mut pts: Vec<DVec3> = (0..100)
            .map(|_| {
                base + rng.random_range(-5.0..5.0) * u
                    + rng.random_range(-5.0..5.0) * v
                    + noise.sample(rng) * truth.normal()
            })
            .collect();
        pts.extend((0..100).map(|_| {
            DVec3::new(rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0))
        }));
        let fit = ransac(&PlaneEstimator, &pts, &RansacParams::new(0.06, k).with_refit(true), rng)
            .unwrap()
            .unwrap();
        fit.model.normal().dot(truth.normal()) > 0.0f64.cos() - 0.002
            && (fit.model.offset() - truth.offset()).abs() < 0.15
    });
    check_rate("plane, 50 % outliers", rate, w, 3, k as i32, trials);
    let truth = Circle2::new(DVec2::new(1.0, -2.0), 4.0).unwrap();
    let rate = success_rate(trials, 13, |rng| {
        let noise = Normal::new(0.0, 0.02).unwrap();
        let mut pts: Vec<DVec2> = (0..100)
            .map(|_| {
                let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                truth.center() + (truth.radius() + noise.sample(rng)) * DVec2::new(a.cos(), a.sin())
            })
            .collect();
        pts.extend((0..100).map(|_| DVec2::new(rng.random_range(-6.0..8.0), rng.random_range(-9.0..5.0))));
        let fit = ransac(&CircleEstimator, &pts, &RansacParams::new(0.06, k).with_refit(true), rng)
            .unwrap()
            .unwrap();
        (fit.model.center() - truth.center()).length() < 0.2
            && (fit.model.radius() - truth.radius()).abs() < 0.2
    });
    check_rate("circle, 50 % outliers", rate, w, 3, k as i32, trials);
}

#[test]
fn homework_case_thirty_points_and_k_tuned_until_fifteen_inliers() {
    // 20 noisy points on y = 0.5 x + 1 and 10 outliers; raise K until the inlier set
    // has at least 15 points
    let mut rng = StdRng::seed_from_u64(2024);
    let truth = Line2::new(DVec2::new(-0.5, 1.0), -1.0).unwrap();
    let (pts, is_inlier) = line_points(truth, 20, 10, 0.05, &mut rng);
    let mut found = None;
    for k in 1..=100 {
        let fit =
            ransac(&LineEstimator, &pts, &RansacParams::new(0.2, k), &mut StdRng::seed_from_u64(7)).unwrap();
        if let Some(fit) = fit.filter(|f| f.inliers.len() >= 15) {
            found = Some((k, fit));
            break;
        }
    }
    let (k, fit) = found.expect("some K up to 100 reaches 15 inliers");
    assert!(k <= 20, "K = {k}");
    assert!(fit.inliers.iter().filter(|&&i| is_inlier[i]).count() >= 15);
    assert!((fit.model.slope().unwrap() - 0.5).abs() < 0.05, "{:?}", fit.model);
}

#[test]
fn options_do_what_they_say() {
    let truth = Line2::new(DVec2::new(0.7, -1.0), 3.0).unwrap();
    let (pts, is_inlier) = line_points(truth, 400, 600, 0.05, &mut StdRng::seed_from_u64(5));
    // adaptive termination stops long before the cap, near N(0.99, w ≈ 0.4, 2) ≈ 26
    let fit = ransac(
        &LineEstimator,
        &pts,
        &RansacParams::new(0.15, 10_000).with_confidence(0.99),
        &mut StdRng::seed_from_u64(1),
    )
    .unwrap()
    .unwrap();
    assert!(fit.iterations < 200, "{}", fit.iterations);
    let w = fit.hypothesis_inliers.len() as f64 / pts.len() as f64;
    assert!(
        fit.iterations
            >= trial_count(&TrialCount { confidence: 0.99, inlier_ratio: w, sample_size: 2 })
                .unwrap()
                .min(10_000)
    );
    // the refit: fitted to the inliers, closer to the truth than a two-point hypothesis
    // on average, and both inlier sets reported
    let plain = RansacParams::new(0.15, 200);
    let h = ransac(&LineEstimator, &pts, &plain, &mut StdRng::seed_from_u64(2)).unwrap().unwrap();
    let r = ransac(&LineEstimator, &pts, &plain.with_refit(true), &mut StdRng::seed_from_u64(2))
        .unwrap()
        .unwrap();
    assert_eq!(h.hypothesis, r.hypothesis);
    assert_eq!(h.inliers, r.hypothesis_inliers);
    let sse = |l: &Line2| {
        (0..pts.len()).filter(|&i| is_inlier[i]).map(|i| l.squared_residual(&pts[i])).sum::<f64>()
    };
    assert!(sse(&r.model) <= sse(&r.hypothesis));
    // MSAC: its score is the hypothesis' truncated cost
    let m = ransac(&LineEstimator, &pts, &plain.with_scoring(Scoring::Msac), &mut StdRng::seed_from_u64(3))
        .unwrap()
        .unwrap();
    let t2 = 0.15f64 * 0.15;
    let cost: f64 = pts.iter().map(|p| m.hypothesis.squared_residual(p).min(t2)).sum();
    assert!((m.score - cost).abs() < 1e-9 * cost);
    // local optimisation never ends worse than the same run without it
    for seed in 0..20 {
        let base =
            ransac(&LineEstimator, &pts, &RansacParams::new(0.15, 20), &mut StdRng::seed_from_u64(seed))
                .unwrap()
                .unwrap();
        let lo = ransac(
            &LineEstimator,
            &pts,
            &RansacParams::new(0.15, 20).with_local_optimization(true),
            &mut StdRng::seed_from_u64(seed),
        )
        .unwrap()
        .unwrap();
        assert!(lo.score >= base.score, "seed {seed}: {} < {}", lo.score, base.score);
    }
}

#[test]
fn sequential_ransac_extracts_the_sides_of_a_triangle() {
    let corners = [DVec2::new(-6.0, -4.0), DVec2::new(6.0, -4.0), DVec2::new(0.0, 6.0)];
    let mut rng = StdRng::seed_from_u64(77);
    let noise = Normal::new(0.0, 0.02).unwrap();
    let mut pts = Vec::new();
    let mut truths = Vec::new();
    for i in 0..3 {
        let (a, b) = (corners[i], corners[(i + 1) % 3]);
        truths.push(Line2::through(a, b).unwrap());
        for _ in 0..80 {
            let t: f64 = rng.random_range(0.05..0.95);
            let n = truths[i].normal();
            pts.push(a.lerp(b, t) + noise.sample(&mut rng) * n);
        }
    }
    pts.extend((0..60).map(|_| DVec2::new(rng.random_range(-8.0..8.0), rng.random_range(-6.0..8.0))));
    let params = RansacParams::new(0.08, 200).with_refit(true).with_min_inliers(40);
    let fits = sequential(&LineEstimator, &pts, &params, 10, &mut rng).unwrap();
    assert_eq!(fits.len(), 3, "{:?}", fits.iter().map(|f| f.inliers.len()).collect::<Vec<_>>());
    for truth in &truths {
        assert!(fits.iter().any(|f| same_line(&f.model, truth, 0.01, 0.05)), "{truth:?} not found");
    }
    let mut all: Vec<usize> = fits.iter().flat_map(|f| f.inliers.iter().copied()).collect();
    let total = all.len();
    all.sort_unstable();
    all.dedup();
    assert_eq!(all.len(), total, "inlier sets overlap");
}

#[test]
fn bad_input_is_typed_and_no_consensus_is_none() {
    let p = RansacParams::new(0.1, 10);
    let rng = &mut StdRng::seed_from_u64(0);
    assert_eq!(
        ransac(&LineEstimator, &[DVec2::ZERO], &p, rng).unwrap_err(),
        RansacError::TooFewPoints { needed: 2, got: 1 }
    );
    assert_eq!(
        ransac(&PlaneEstimator, &[DVec3::ZERO, DVec3::X], &p, rng).unwrap_err(),
        RansacError::TooFewPoints { needed: 3, got: 2 }
    );
    let nan = [DVec2::ZERO, DVec2::X, DVec2::new(f64::NAN, 1.0)];
    assert_eq!(ransac(&LineEstimator, &nan, &p, rng).unwrap_err(), RansacError::NonFinite { index: 2 });
    let ok = [DVec2::ZERO, DVec2::X, DVec2::Y];
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            ransac(&LineEstimator, &ok, &RansacParams::new(t, 10), rng),
            Err(RansacError::InvalidParameter { .. })
        ));
    }
    assert!(ransac(&LineEstimator, &ok, &RansacParams::new(0.1, 0), rng).is_err());
    assert!(ransac(&LineEstimator, &ok, &p.with_confidence(1.5), rng).is_err());
    // every sample degenerate (all points equal): no consensus, not an error
    assert_eq!(ransac(&LineEstimator, &[DVec2::ONE; 5], &p, rng).unwrap(), None);
    assert_eq!(
        ransac(&CircleEstimator, &[DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0)], &p, rng).unwrap(),
        None
    );
    // a consensus too small for min_inliers is none as well
    assert_eq!(ransac(&LineEstimator, &ok, &p.with_min_inliers(3), rng).unwrap(), None);
    assert!(sequential(&LineEstimator, &[DVec2::ZERO], &p, 3, rng).is_err());
}

#[test]
fn refits_recover_exact_models() {
    let line = Line2::new(DVec2::new(0.3, 0.9), -1.0).unwrap();
    let pts: Vec<DVec2> =
        (0..10).map(|i| line.project(DVec2::ZERO) + (f64::from(i) - 4.0) * line.direction()).collect();
    assert!(same_line(&LineEstimator.refit(&pts).unwrap(), &line, 1e-12, 1e-12));
    let plane = Plane3::new(DVec3::new(1.0, 2.0, -0.5), 0.7).unwrap();
    let (u, v) = plane.normal().any_orthonormal_pair();
    let base = -plane.offset() * plane.normal();
    let pts: Vec<DVec3> = (0..12).map(|i| base + f64::from(i % 4) * u + f64::from(i / 4) * v).collect();
    let fit = PlaneEstimator.refit(&pts).unwrap();
    assert!(
        (fit.normal() - plane.normal()).length() < 1e-12 && (fit.offset() - plane.offset()).abs() < 1e-12
    );
    assert!(PlaneEstimator.refit(&[DVec3::ZERO, DVec3::X, 2.0 * DVec3::X, 3.0 * DVec3::X]).is_none());
    let circle = Circle2::new(DVec2::new(-3.0, 2.0), 2.5).unwrap();
    let pts: Vec<DVec2> =
        (0..9).map(|i| circle.center() + circle.radius() * DVec2::from_angle(f64::from(i) * 0.7)).collect();
    let fit = CircleEstimator.refit(&pts).unwrap();
    assert!(
        (fit.center() - circle.center()).length() < 1e-12 && (fit.radius() - circle.radius()).abs() < 1e-12
    );
}
