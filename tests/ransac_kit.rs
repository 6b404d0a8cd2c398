//! RANSAC on the peer kit's own 10,000 points (`ransac_points.csv`), when the kit's data
//! is on this machine (see `kalman_kit`): 1,000 iterations at threshold 0.15 with the
//! refit must find `y = 0.7 x + 3` and about the 3,997 + 70 points the kit's manifest
//! counts within 0.15 of the true line.

use glam::DVec2;
use rand::SeedableRng;
use rand::rngs::StdRng;
use vesta_ransac::{LineEstimator, RansacParams, ransac};
use vesta_tests::kit_file;

#[test]
fn kit_points_give_the_true_line() {
    let Some(path) = kit_file("ransac_points.csv") else {
        eprintln!("peer kit data not found: skipping the kit's RANSAC points");
        return;
    };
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
    assert!(true_inliers >= 3990 && fit.inliers.len() <= 3997 + 70 + 20);
}
