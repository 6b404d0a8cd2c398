//! The peer kit's Kalman scenario on the first 2,000 steps of the kit's own data, shipped
//! in `tests/fixtures/kalman_kit_2000.csv` with filterpy's filtered means and variances
//! (written by `tests/fixtures/make_fixtures.py` from the kit, never by vesta): both of
//! vesta's paths give filterpy's estimates step by step. A missing fixture fails the test.
//! With the kit's whole data on this machine, `cargo test -p vesta-tests -- --ignored`
//! also runs all 100,000 steps against filterpy's published RMSE.

use vesta_kalman::{
    ConstantVelocity, FixedKalman, FixedSystem, Gaussian, KalmanFilter, LinearSystem, faer, small,
};
use vesta_tests::{kit_file, read_csv};

fn kit_system() -> LinearSystem {
    LinearSystem::constant_velocity(&ConstantVelocity::default()).unwrap()
}

#[test]
fn both_paths_give_filterpys_estimates_on_the_kit_data() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kalman_kit_2000.csv");
    // columns: k, zx, zy, px, py, vx, vy, fx, fy, fvx, fvy, fpxx, fpyy (read_csv panics if absent)
    let rows = read_csv(&path, 0);
    assert_eq!(rows.len(), 2000, "{}: the fixture holds 2,000 steps", path.display());
    let sys = kit_system();
    let fsys = FixedSystem::<4, 2, 0>::try_from(&sys).unwrap();
    let mut fixed = FixedKalman::new([0.0, 0.0, 1.0, 0.5], small::identity()).unwrap();
    let prior =
        Gaussian::new(faer::col![0.0, 0.0, 1.0, 0.5].as_ref(), faer::Mat::<f64>::identity(4, 4).as_ref())
            .unwrap();
    let mut general = KalmanFilter::new(&prior);
    let (mut se, mut se_filterpy) = (0.0, 0.0);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64);
        if k > 0 {
            fixed.predict(&fsys, &[]).unwrap();
            general.predict(&sys, None).unwrap();
        }
        fixed.update(&fsys, &[row[1], row[2]]).unwrap();
        general.update(&sys, faer::col![row[1], row[2]].as_ref()).unwrap();
        for i in 0..4 {
            let want = row[7 + i];
            let tol = 1e-9 * (1.0 + want.abs());
            assert!(
                (fixed.mean()[i] - want).abs() < tol,
                "step {k}, fixed mean {i}: {} vs {want}",
                fixed.mean()[i]
            );
            assert!((general.mean()[i] - want).abs() < tol, "step {k}, general mean {i}");
        }
        for (i, want) in [(0, row[11]), (1, row[12])] {
            assert!((fixed.cov()[i][i] - want).abs() < 1e-12, "step {k}, variance {i}");
        }
        se += (fixed.mean()[0] - row[3]).powi(2) + (fixed.mean()[1] - row[4]).powi(2);
        se_filterpy += (row[7] - row[3]).powi(2) + (row[8] - row[4]).powi(2);
    }
    let n = rows.len() as f64;
    let (rmse, rmse_filterpy) = ((se / n).sqrt(), (se_filterpy / n).sqrt());
    assert!((rmse - rmse_filterpy).abs() < 1e-9, "RMSE {rmse} against filterpy's {rmse_filterpy}");
}

#[test]
#[ignore = "needs the peer kit's 100,000 steps (bash ../shared/peers/setup.sh)"]
fn all_kit_steps_give_filterpys_rmse() {
    let measured =
        kit_file("kalman_measurements.csv").expect("the kit's measurements (run the kit's setup.sh)");
    let truth = kit_file("kalman_truth.csv").expect("the kit's truth (run the kit's setup.sh)");
    let ys = read_csv(&measured, 2);
    let xs = read_csv(&truth, 2);
    assert_eq!(ys.len(), xs.len());
    let fsys = FixedSystem::<4, 2, 0>::try_from(&kit_system()).unwrap();
    let mut kf = FixedKalman::new([0.0, 0.0, 1.0, 0.5], small::identity()).unwrap();
    let (mut se, mut raw) = (0.0, 0.0);
    for (k, (y, x)) in ys.iter().zip(&xs).enumerate() {
        if k > 0 {
            kf.predict(&fsys, &[]).unwrap();
        }
        kf.update(&fsys, &[y[0], y[1]]).unwrap();
        se += (kf.mean()[0] - x[0]).powi(2) + (kf.mean()[1] - x[1]).powi(2);
        raw += (y[0] - x[0]).powi(2) + (y[1] - x[1]).powi(2);
    }
    let n = ys.len() as f64;
    let (rmse, raw) = ((se / n).sqrt(), (raw / n).sqrt());
    // filterpy's RMSE on the same data, as the kit's bench_peers.py prints it
    assert!((rmse - 0.3607).abs() < 5e-5, "RMSE {rmse}");
    assert!((raw - 0.709).abs() < 5e-4, "raw {raw}");
}
