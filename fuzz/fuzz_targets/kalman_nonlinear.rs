//! The extended and unscented filters, fixed and general, with arbitrary priors, sigma
//! points, landmarks, noises, inputs and measurements (some NaN, some missing, some
//! huge): never a panic or a hang, never `Ok` with a non-finite or asymmetric estimate,
//! and a failed call leaves the estimate as it was.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_kalman::faer::{Col, Mat};
use vesta_kalman::nonlinear::{
    AsDyn, DynAngles, Ekf, FixedEkf, FixedUkf, RangeBearing, SigmaPoints, Ukf, Unicycle, filter, rts_smooth,
};
use vesta_kalman::{Gaussian, SMat};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 32)? { f64::from_bits(u64::arbitrary(u)?) } else { f64::from(i16::arbitrary(u)?) / 1000.0 })
}

fn psd(u: &mut Unstructured<'_>) -> Result<SMat<3, 3>> {
    let g: Vec<f64> = (0..9).map(|_| value(u)).collect::<Result<_>>()?;
    let mut p = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            p[i][j] = (0..3).map(|k| g[3 * i + k] * g[3 * j + k]).sum::<f64>() + if i == j { 1e-3 } else { 0.0 };
        }
    }
    Ok(p)
}

fn good(mean: &[f64], cov: &SMat<3, 3>) -> bool {
    mean.iter().all(|v| v.is_finite())
        && (0..3).all(|i| (0..3).all(|j| cov[i][j].is_finite() && cov[i][j] == cov[j][i]))
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let mean = [value(u)?, value(u)?, value(u)?];
    let p0 = psd(u)?;
    let points = if bool::arbitrary(u)? {
        SigmaPoints::Merwe { alpha: value(u)?, beta: value(u)?, kappa: value(u)? }
    } else {
        SigmaPoints::Julier { kappa: value(u)? }
    };
    let motion = Unicycle { noise_density: [value(u)?.abs(), value(u)?.abs(), value(u)?.abs()] };
    let Ok(sensor) = RangeBearing::<2, 4>::new([[value(u)?, value(u)?], [value(u)?, value(u)?]], value(u)?, value(u)?)
    else {
        return Ok(());
    };
    let Ok(ekf) = FixedEkf::new(mean, p0) else { return Ok(()) };
    let mut ekf = ekf.with_space(Unicycle::POSE);
    let Ok(ukf) = FixedUkf::new(mean, p0, points) else { return Ok(()) };
    let mut ukf = ukf.with_space(Unicycle::POSE);
    let prior = Gaussian::new(Col::from_fn(3, |i| mean[i]).as_ref(), Mat::from_fn(3, 3, |i, j| p0[i][j]).as_ref());
    let (dm, ds) = (AsDyn::<_, 3, 2>::new(motion), AsDyn::<_, 3, 4>::new(sensor));
    let pose = DynAngles::new(vec![false, false, true]);
    let mut general = prior.ok().and_then(|p| {
        let ekf = Ekf::new(&p).with_space(pose.clone()).ok()?;
        Some((ekf, Ukf::new(&p, points).and_then(|f| f.with_space(pose.clone()))))
    });
    let steps = u.int_in_range(0..=20usize)?;
    let mut obs = Vec::new();
    for _ in 0..steps {
        let input = [value(u)?, value(u)?];
        let dt = value(u)?;
        let y: [Option<f64>; 4] =
            [u.ratio(3, 4)?.then(|| value(u)).transpose()?, u.ratio(3, 4)?.then(|| value(u)).transpose()?, None, None];
        obs.push(y);
        let before = (*ekf.mean(), *ekf.cov());
        if ekf.predict(&motion, &input, dt).is_err() || ekf.update_partial(&sensor, &y).is_err() {
            // a failed call changes nothing; a failed update follows a prediction that did
            assert!(good(ekf.mean(), ekf.cov()));
        } else {
            assert!(good(ekf.mean(), ekf.cov()), "Ok with a bad estimate: {:?} from {before:?}", ekf.mean());
        }
        let before = (*ukf.mean(), *ukf.cov());
        match ukf.predict(&motion, &input, dt) {
            Ok(()) => assert!(good(ukf.mean(), ukf.cov())),
            Err(_) => assert_eq!((*ukf.mean(), *ukf.cov()), before, "a failed predict changed the estimate"),
        }
        let before = (*ukf.mean(), *ukf.cov());
        match ukf.update_partial(&sensor, &y) {
            Ok(inn) => {
                assert!(good(ukf.mean(), ukf.cov()));
                if let Some(i) = inn {
                    assert!(i.nis.is_finite() && i.log_likelihood().is_finite());
                }
            }
            Err(_) => assert_eq!((*ukf.mean(), *ukf.cov()), before, "a failed update changed the estimate"),
        }
        if let Some((ge, gu)) = general.as_mut() {
            let uc = Col::from_fn(2, |i| input[i]);
            let step = ge.predict(&dm, Some(uc.as_ref()), dt).and_then(|()| ge.update_partial(&ds, &y));
            if step.is_ok() {
                assert!(ge.mean().iter().all(|v| v.is_finite()));
            }
            if let Ok(gu) = gu.as_mut() {
                let step = gu.predict(&dm, Some(uc.as_ref()), dt).and_then(|()| gu.update_partial(&ds, &y));
                if step.is_ok() {
                    assert!(gu.mean().iter().all(|v| v.is_finite()));
                }
            }
        }
    }
    // a whole sequence and its smoother: errors, or finite estimates
    if let (Ok(e), false) = (FixedEkf::new(mean, p0), obs.is_empty()) {
        if let Ok(run) = filter(e.with_space(Unicycle::POSE), &motion, &sensor, |_| [1.0, 0.1], 0.1, &obs) {
            if let Ok(s) = rts_smooth(&run, &Unicycle::POSE) {
                assert!(s.iter().all(|e| good(&e.mean, &e.cov)));
            }
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
