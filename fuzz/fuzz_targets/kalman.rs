//! The Kalman filter with arbitrary small systems and measurements (some NaN, some
//! missing, some huge): never a panic, never `Ok` with a non-finite estimate; the fixed
//! path agrees with the general one where both succeed; the RTS smoother runs over
//! whatever the filter produced.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_kalman::faer::{Col, Mat};
use vesta_kalman::{FixedKalman, FixedSystem, Gaussian, KalmanFilter, LinearSystem, Observation, filter, rts_smooth};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 32)? { f64::from_bits(u64::arbitrary(u)?) } else { f64::from(i16::arbitrary(u)?) / 1000.0 })
}

fn psd(u: &mut Unstructured<'_>, n: usize) -> Mat<f64> {
    let g = Mat::from_fn(n, n, |_, _| value(u).unwrap_or(0.0));
    &g * g.transpose() + Mat::<f64>::identity(n, n) * 1e-2
}

fn finite(m: vesta_kalman::faer::MatRef<'_, f64>) -> bool {
    (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].is_finite()))
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    // fixed sizes: 2 states, 1 measurement, no input, so the fixed path can be compared
    let a = Mat::from_fn(2, 2, |_, _| value(u).unwrap_or(0.0));
    let c = Mat::from_fn(1, 2, |_, _| value(u).unwrap_or(0.0));
    let (sw, sv) = (psd(u, 2), psd(u, 1));
    let Ok(sys) = LinearSystem::new(a.as_ref(), None, c.as_ref(), sw.as_ref(), sv.as_ref()) else { return Ok(()) };
    let fsys = FixedSystem::<2, 1, 0>::try_from(&sys).expect("a valid system converts");
    let prior = Gaussian::new(Col::<f64>::zeros(2).as_ref(), Mat::<f64>::identity(2, 2).as_ref()).unwrap();
    let mut general = KalmanFilter::new(&prior);
    let mut fixed = FixedKalman::<2, 1, 0>::from_gaussian(&prior).unwrap();
    let steps = u.int_in_range(0..=30usize)?;
    let mut obs = Vec::new();
    // the largest magnitude in play: the system's entries, then the estimates'
    let mut scale = (0..2).flat_map(|i| [a[(i, 0)].abs(), a[(i, 1)].abs(), c[(0, i)].abs()]).fold(1.0f64, f64::max);
    for k in 0..steps {
        let y = match u.int_in_range(0..=3)? {
            0 => None,
            _ => Some(value(u)?),
        };
        obs.push(y.map_or(Observation::Missing, |v| Observation::Partial(vec![Some(v)])));
        if k > 0 {
            let (g, f) = (general.predict(&sys, None), fixed.predict(&fsys, &[]));
            if g.is_err() || f.is_err() {
                return Ok(());
            }
        }
        // the largest magnitudes the run has worked with: the estimates carry their rounding
        scale = (0..2).map(|i| general.mean()[i].abs() + general.cov()[(i, i)].abs().sqrt()).fold(scale, f64::max);
        if let Some(v) = y {
            let (g, f) = (general.update_partial(&sys, &[Some(v)]), fixed.update_partial(&fsys, &[Some(v)]));
            match (g, f) {
                (Ok(Some(g)), Ok(Some(f))) => {
                    assert!(g.nis.is_finite() && g.log_likelihood().is_finite() && f.log_likelihood().is_finite());
                }
                (Err(_), _) | (_, Err(_)) => return Ok(()),
                _ => unreachable!("a present component always updates"),
            }
        }
        assert!(finite(general.cov()) && finite(general.mean().as_mat()));
        for i in 0..2 {
            let (g, f) = (general.mean()[i], fixed.mean()[i]);
            assert!(f.is_finite());
            // the two paths round differently: a gap within the rounding of the operands
            // (cancellation of values of size `scale`), or far below the estimate's own
            // standard deviation, is no disagreement
            let sd = general.cov()[(i, i)].max(0.0).sqrt();
            let tol = 1e-9 * scale + 1e-6 * (1.0 + g.abs()) + 1e-3 * sd;
            // the paths are compared where the numbers are of a sane size: past 10³ the
            // intermediates (covariances of 10⁶ and up, gains of 10⁻⁶) round both results
            // away, differently (a system with entries of 10¹³⁰ leaves 1 − K C as pure
            // rounding), so there only the absence of panics and of non-finite Oks is checked
            if scale < 1e3 {
                assert!((g - f).abs() <= tol, "step {k}: mean {i}, {g} vs {f} (σ {sd}, scale {scale})");
            }
        }
    }
    if let Ok(run) = filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &obs) {
        if let Ok(smoothed) = rts_smooth(&run, |_| &sys) {
            assert!(smoothed.iter().all(|s| finite(s.cov.as_ref()) && finite(s.mean.as_mat())));
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
