//! RANSAC on the peer kit's own 10,000 points, shipped in `tests/fixtures/ransac_points.csv`
//! (a copy of the kit's `ransac_points.csv`, by `tests/fixtures/make_fixtures.py`): 1,000
//! iterations at threshold 0.15 with the refit must find `y = 0.7 x + 3` and the points
//! within 0.15 of it, which the test counts itself from the true line (the kit's manifest
//! says 3,997 inliers and 70 outliers). A missing fixture fails the test.

use glam::DVec2;
use rand::SeedableRng;
use rand::rngs::StdRng;
use vesta_ransac::{LineEstimator, RansacParams, ransac};

#[test]
fn kit_points_give_the_true_line() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/ransac_points.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows: Vec<(DVec2, bool)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (DVec2::new(v[0].parse().unwrap(), v[1].parse().unwrap()), v[2] == "1")
        })
        .collect();
    let pts: Vec<DVec2> = rows.iter().map(|r| r.0).collect();
    let params = RansacParams::new(0.15, 1000).with_refit(true);
    let fit = ransac(&LineEstimator, &pts, &params, &mut StdRng::seed_from_u64(0)).unwrap().unwrap();
    let slope = fit.model.slope().unwrap();
    let intercept = fit.model.y_at(0.0).unwrap();
    let true_inliers = fit.inliers.iter().filter(|&&i| rows[i].1).count();
    eprintln!(
        "kit points: slope {slope:.4}, intercept {intercept:.4}, {} inliers ({true_inliers} true)",
        fit.inliers.len()
    );
    assert!((slope - 0.7).abs() < 0.005 && (intercept - 3.0).abs() < 0.02);
    // the points within 0.15 of the true line, counted here from the line itself (the
    // perpendicular distance |0.7 x − y + 3| / √1.49), split by the kit's inlier flag
    let truth = |p: DVec2| (0.7 * p.x - p.y + 3.0).abs() / 1.49f64.sqrt();
    let near = |flag: bool| rows.iter().filter(|r| r.1 == flag && truth(r.0) <= 0.15).count();
    assert_eq!((near(true), near(false)), (3997, 70), "the manifest's counts");
    // the fit's inlier set is the true line's, to a handful of points at the threshold
    assert!(true_inliers >= 3990, "{true_inliers} true inliers found");
    assert!(fit.inliers.len().abs_diff(3997 + 70) <= 20, "{} inliers", fit.inliers.len());
    let on_true_line = fit.inliers.iter().filter(|&&i| truth(rows[i].0) <= 0.15).count();
    assert!(
        on_true_line + 20 >= fit.inliers.len(),
        "{on_true_line} of the fit's inliers are near the true line"
    );
}
