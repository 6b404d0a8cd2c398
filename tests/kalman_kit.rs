//! The peer kit's Kalman scenario on the kit's own data, when it is on this machine
//! (`bash ../shared/peers/setup.sh` writes it to `$PEERS_WORK/data`, by default
//! `~/.cache/vesta-peers/data`): the filtered position RMSE against the truth must be
//! filterpy's 0.3607 (and the raw measurements' 0.709). Without the data the test says
//! so and checks nothing more; the unit tests of vesta-kalman cover the same scenario on
//! a seeded simulation.

use vesta_kalman::{ConstantVelocity, FixedKalman, FixedSystem, LinearSystem, small};
use vesta_tests::{kit_file, read_csv};

#[test]
fn kit_data_gives_filterpys_rmse() {
    let (Some(measured), Some(truth)) = (kit_file("kalman_measurements.csv"), kit_file("kalman_truth.csv"))
    else {
        eprintln!("peer kit data not found: skipping the comparison with filterpy's RMSE");
        return;
    };
    let ys = read_csv(&measured, 2);
    let xs = read_csv(&truth, 2);
    assert_eq!(ys.len(), xs.len());
    let sys = LinearSystem::constant_velocity(&ConstantVelocity::default()).unwrap();
    let fsys = FixedSystem::<4, 2, 0>::try_from(&sys).unwrap();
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
    eprintln!("kit data: filtered RMSE {rmse:.6}, raw {raw:.6}");
    assert!((rmse - 0.3607).abs() < 5e-5, "RMSE {rmse}");
    assert!((raw - 0.709).abs() < 5e-4, "raw {raw}");
}
