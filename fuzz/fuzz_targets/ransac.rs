//! RANSAC with arbitrary points (NaN, infinities and huge values included) and
//! parameters, for lines, planes and circles: never a panic; a fit's inliers are sorted,
//! in range, and within the threshold of its model; the same seed gives the same fit.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_ransac::rand::{SeedableRng, rngs::StdRng};
use vesta_ransac::{
    CircleEstimator, DVec2, DVec3, Estimator, LineEstimator, Model, PlaneEstimator, RansacParams, Scoring, ransac,
    sequential,
};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 16)? { f64::from_bits(u64::arbitrary(u)?) } else { f64::from(i16::arbitrary(u)?) / 100.0 })
}

fn check<E: Estimator>(est: &E, pts: &[E::Point], params: &RansacParams, seed: u64)
where
    E::Model: std::fmt::Debug + PartialEq,
{
    let a = ransac(est, pts, params, &mut StdRng::seed_from_u64(seed));
    let b = ransac(est, pts, params, &mut StdRng::seed_from_u64(seed));
    // compared as text: a NaN in an error's value is not equal to itself
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "one seed, one result");
    if let Ok(Some(fit)) = a {
        assert!(fit.inliers.windows(2).all(|w| w[0] < w[1]));
        assert!(fit.inliers.iter().all(|&i| i < pts.len()));
        let t2 = params.threshold * params.threshold;
        assert!(fit.inliers.iter().all(|&i| fit.model.squared_residual(&pts[i]) <= t2));
        assert!(fit.inliers.len() >= params.min_inliers);
    }
    let _ = sequential(est, pts, params, 3, &mut StdRng::seed_from_u64(seed));
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=60usize)?;
    let params = RansacParams::new(value(u)?.abs(), u.int_in_range(0..=300usize)?)
        .with_refit(bool::arbitrary(u)?)
        .with_local_optimization(bool::arbitrary(u)?)
        .with_min_inliers(u.int_in_range(0..=10usize)?)
        .with_scoring(if bool::arbitrary(u)? { Scoring::Msac } else { Scoring::InlierCount });
    let params = if bool::arbitrary(u)? { params.with_confidence(value(u)?) } else { params };
    let seed = u64::arbitrary(u)?;
    match u.int_in_range(0..=2)? {
        0 => {
            let mut pts = Vec::new();
            for _ in 0..n {
                pts.push(DVec2::new(value(u)?, value(u)?));
            }
            check(&LineEstimator, &pts, &params, seed);
        }
        1 => {
            let mut pts = Vec::new();
            for _ in 0..n {
                pts.push(DVec2::new(value(u)?, value(u)?));
            }
            check(&CircleEstimator, &pts, &params, seed);
        }
        _ => {
            let mut pts = Vec::new();
            for _ in 0..n {
                pts.push(DVec3::new(value(u)?, value(u)?, value(u)?));
            }
            check(&PlaneEstimator, &pts, &params, seed);
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
