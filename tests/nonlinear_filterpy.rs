//! vesta's extended and unscented filters against filterpy's on the same data:
//! `fixtures/nonlinear_robot.csv` (a unicycle crossing ±π, range and bearing to two
//! landmarks) and `fixtures/nonlinear_radar.csv` (Labbe's radar), written by
//! `fixtures/make_nonlinear_fixtures.py` with filterpy 2.0, never by vesta. Where the
//! formulas are the same (filterpy given residual, mean and state-add functions for the
//! angles; both draw the update's sigma points from the predicted estimate) the means and
//! covariances agree within 1e-9 at every step; filterpy without the angle functions loses
//! the heading at the ±π crossing and vesta does not. A missing fixture fails the tests.

use vesta_kalman::SMat;
use vesta_kalman::nonlinear::{
    Angles, FixedEkf, FixedUkf, Manifold, MeasurementModel, ProcessModel, RangeBearing, Real, SigmaPoints,
    Unicycle,
};

const DT: f64 = 0.1;
const LANDMARKS: [[f64; 2]; 2] = [[-2.0, 3.0], [3.0, -2.0]];
const POSE: Angles<3> = Unicycle::POSE;

/// The fixture's robot, with vesta's ready-made models (filterpy's script writes its own).
fn robot_models() -> (Unicycle, RangeBearing<2, 4>) {
    (Unicycle { noise_density: [1e-3, 1e-3, 2e-4] }, RangeBearing::new(LANDMARKS, 0.01, 1e-3).unwrap())
}

fn fixture(name: &str) -> Vec<Vec<f64>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name);
    vesta_tests::read_csv(&path, 0)
}

/// The largest `|a − b|` over a vector, relative to `max(1, max |b|)`.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// The upper triangle of a 3 x 3 covariance, as the fixtures hold it.
fn upper(p: &SMat<3, 3>) -> [f64; 6] {
    [p[0][0], p[0][1], p[0][2], p[1][1], p[1][2], p[2][2]]
}

/// A mean whose third component is an angle: the difference wrapped.
fn rel_pose(a: &[f64; 3], b: &[f64]) -> f64 {
    let d = POSE.difference(a, &[b[0], b[1], b[2]]);
    d.iter().fold(0.0f64, |m, v| m.max(v.abs())) / b[..2].iter().fold(1.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn robot_across_pi_matches_filterpy() {
    let rows = fixture("nonlinear_robot.csv");
    assert_eq!(rows.len(), 300, "the fixture holds 300 steps");
    let x0 = [0.0, 0.0, std::f64::consts::PI - 0.5];
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let (motion, sensor) = robot_models();
    let mut ekf = FixedEkf::new(x0, p0).unwrap().with_space(POSE);
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut ukf = FixedUkf::new(x0, p0, points).unwrap().with_space(POSE);
    let (mut worst, mut heading, mut naive_heading) = ([0.0f64; 4], [0.0f64; 2], 0.0f64);
    for r in &rows {
        let (u, truth, z) = ([r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8], r[9]]);
        ekf.predict(&motion, &u, DT).unwrap();
        ekf.update(&sensor, &z).unwrap();
        ukf.predict(&motion, &u, DT).unwrap();
        ukf.update(&sensor, &z).unwrap();
        worst[0] = worst[0].max(rel_pose(ekf.mean(), &r[10..13]));
        worst[1] = worst[1].max(rel(&upper(ekf.cov()), &r[13..19]));
        worst[2] = worst[2].max(rel_pose(ukf.mean(), &r[19..22]));
        worst[3] = worst[3].max(rel(&upper(ukf.cov()), &r[22..28]));
        heading[0] = heading[0].max(POSE.difference(ekf.mean(), &truth)[2].abs());
        heading[1] = heading[1].max(POSE.difference(ukf.mean(), &truth)[2].abs());
        naive_heading = naive_heading.max(POSE.difference(&[r[28], r[29], r[30]], &truth)[2].abs());
    }
    println!(
        "robot, 300 steps against filterpy: EKF mean {:.1e} cov {:.1e}, UKF mean {:.1e} cov {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    println!(
        "largest heading error: vesta EKF {:.3}, UKF {:.3}; filterpy's UKF without angle functions {:.3} rad",
        heading[0], heading[1], naive_heading
    );
    assert!(worst.iter().all(|&w| w < 1e-9), "{worst:?}");
    let crossings = rows.windows(2).filter(|w| (w[0][5] - w[1][5]).abs() > std::f64::consts::PI).count();
    assert!(crossings >= 2, "the true heading crosses ±π ({crossings} times)");
    assert!(heading[0] < 0.1 && heading[1] < 0.1, "{heading:?}");
    assert!(naive_heading > 1.0, "plain arithmetic on angles fails at the crossing: {naive_heading}");
}

const RDT: f64 = 0.05;

/// The radar's aircraft: constant velocity along x, constant altitude.
struct Aircraft;

impl ProcessModel<3, 0> for Aircraft {
    fn f<S: Real>(&self, x: &[S; 3], _u: &[f64; 0], dt: f64) -> [S; 3] {
        [x[0] + x[1] * dt, x[1], x[2]]
    }
    fn noise(&self, _x: &[f64; 3], _u: &[f64; 0], dt: f64) -> SMat<3, 3> {
        // filterpy's Q_discrete_white_noise(2, dt, var = 0.1), and 0.1 on the altitude
        let v = 0.1;
        [
            [v * dt.powi(4) / 4.0, v * dt.powi(3) / 2.0, 0.0],
            [v * dt.powi(3) / 2.0, v * dt * dt, 0.0],
            [0.0, 0.0, 0.1],
        ]
    }
}

/// The slant range from a radar at the origin.
struct SlantRange;

impl MeasurementModel<3, 1> for SlantRange {
    fn h<S: Real>(&self, x: &[S; 3]) -> [S; 1] {
        [(x[0] * x[0] + x[2] * x[2]).sqrt()]
    }
    fn noise(&self, _x: &[f64; 3]) -> SMat<1, 1> {
        [[25.0]]
    }
}

#[test]
fn radar_matches_filterpy() {
    let rows = fixture("nonlinear_radar.csv");
    assert_eq!(rows.len(), 200, "the fixture holds 200 steps");
    let x0 = [-100.0, 200.0, 1100.0];
    let p0 = [[1e4, 0.0, 0.0], [0.0, 1e4, 0.0], [0.0, 0.0, 1e4]];
    let mut ekf = FixedEkf::new(x0, p0).unwrap();
    let mut ukf = FixedUkf::new(x0, p0, SigmaPoints::Merwe { alpha: 0.1, beta: 2.0, kappa: 0.0 }).unwrap();
    let mut worst = [0.0f64; 4];
    for r in &rows {
        ekf.predict(&Aircraft, &[], RDT).unwrap();
        ekf.update(&SlantRange, &[r[4]]).unwrap();
        ukf.predict(&Aircraft, &[], RDT).unwrap();
        ukf.update(&SlantRange, &[r[4]]).unwrap();
        worst[0] = worst[0].max(rel(ekf.mean(), &r[5..8]));
        worst[1] = worst[1].max(rel(&upper(ekf.cov()), &r[8..14]));
        worst[2] = worst[2].max(rel(ukf.mean(), &r[14..17]));
        worst[3] = worst[3].max(rel(&upper(ukf.cov()), &r[17..23]));
    }
    println!(
        "radar, 200 steps against filterpy: EKF mean {:.1e} cov {:.1e}, UKF mean {:.1e} cov {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst.iter().all(|&w| w < 1e-9), "{worst:?}");
    // and both track the aircraft: the true state within 3 of each filter's standard
    // deviations at the end (the altitude, seen only through the slant range, is the
    // least certain)
    let last = rows.last().unwrap();
    for (name, mean, cov) in [("EKF", ekf.mean(), ekf.cov()), ("UKF", ukf.mean(), ukf.cov())] {
        for i in 0..3 {
            let z = (mean[i] - last[1 + i]) / cov[i][i].sqrt();
            println!("{name} state {i}: error {:.2} = {z:.2} sd", mean[i] - last[1 + i]);
            assert!(z.abs() < 3.0, "{name} state {i}: {z} standard deviations off");
        }
    }
}
