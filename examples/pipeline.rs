//! The homework's whole arc in one program, each crate used through its own re-exports
//! only: a photograph → Gaussian smoothing → Sobel gradient magnitude → Harris corners →
//! sequential RANSAC lines through the strongest edge pixels → a Kalman filter and an RTS
//! smoother over a simulated track.
//!
//! `cargo run --example pipeline [-- PHOTO]` (PNG; default `assets/camera.png`).

use std::error::Error;
use vesta_features::{
    Border, CornerParams, EdgeThreshold, Image, Smoothing, detect_corners, edge_points, gradient_magnitude,
    image, smooth,
};
use vesta_kalman::rand::{SeedableRng, rngs::StdRng};
use vesta_kalman::{
    ConstantVelocity, Gaussian, KalmanFilter, LinearSystem, Observation, faer, filter, rts_smooth,
};
use vesta_ransac::{LineEstimator, RansacParams, sequential};

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args().nth(1).map_or_else(
        || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/camera.png"),
        std::path::PathBuf::from,
    );
    let photo = Image::from_luma8(&image::open(&path)?.to_luma8());
    println!("photo: {} ({} rows x {} columns)", path.display(), photo.rows(), photo.cols());

    // Problem 1: smoothing, gradient magnitude (eq. 6), corners
    let smoothed = smooth(&photo, Smoothing::Gaussian { sigma: 1.0 }, Border::Reflect101)?;
    let magnitude = gradient_magnitude(&smoothed, Border::Reflect101)?;
    let corners = detect_corners(&photo, &CornerParams::default().with_max_corners(200), Border::default())?;
    println!("corners: {} (defaults, at most 200); the strongest five, as (row, col):", corners.len());
    for c in corners.iter().take(5) {
        let p = c.to_point();
        println!(
            "  ({:7.2}, {:7.2})  R = {:.4}  as a point (x, y) = ({:.2}, {:.2})",
            c.row, c.col, c.response, p.x, p.y
        );
    }

    // Problem 2: the strongest 4 % of edge pixels as (x = col, y = row) points, lines by RANSAC
    let edges = edge_points(magnitude.view(), EdgeThreshold::Quantile(0.96), 2)?;
    let params = RansacParams::new(1.0, 2000).with_refit(true).with_min_inliers((edges.len() / 60).max(30));
    let lines = sequential(&LineEstimator, &edges, &params, 4, &mut StdRng::seed_from_u64(7))?;
    println!("edge points: {}; straight lines found: {}", edges.len(), lines.len());
    for (i, fit) in lines.iter().enumerate() {
        let (n, d) = (fit.model.normal(), fit.model.direction());
        println!(
            "  line {i}: {} inliers, normal ({:.3}, {:.3}), offset {:.1}, direction ({:.3}, {:.3})",
            fit.inliers.len(),
            n.x,
            n.y,
            fit.model.offset(),
            d.x,
            d.y
        );
    }

    // Problems 3 and 4: a constant-velocity target, filtered and smoothed
    let sys = LinearSystem::constant_velocity(&ConstantVelocity::default())?;
    let mean = faer::col![0.0, 0.0, 1.0, 0.5];
    let prior = Gaussian::new(mean.as_ref(), faer::Mat::<f64>::identity(4, 4).as_ref())?;
    let sim = sys.simulate(&prior, 200, |_| None, &mut StdRng::seed_from_u64(2024))?;
    let obs: Vec<Observation> = sim.measurements.iter().cloned().map(Observation::Full).collect();
    let run = filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &obs)?;
    let smoothed = rts_smooth(&run, |_| &sys)?;
    let rmse = |est: &dyn Fn(usize) -> (f64, f64)| {
        let se: f64 = (0..obs.len())
            .map(|k| {
                let (x, y) = est(k);
                (x - sim.states[k][0]).powi(2) + (y - sim.states[k][1]).powi(2)
            })
            .sum();
        (se / obs.len() as f64).sqrt()
    };
    println!(
        "track of {} steps: position RMSE measured {:.3}, filtered {:.3}, smoothed {:.3}; log-likelihood {:.1}",
        obs.len(),
        rmse(&|k| (sim.measurements[k][0], sim.measurements[k][1])),
        rmse(&|k| (run.filtered[k].mean[0], run.filtered[k].mean[1])),
        rmse(&|k| (smoothed[k].mean[0], smoothed[k].mean[1])),
        run.log_likelihood
    );
    Ok(())
}
