//! The filter bank with arbitrary small systems (dense and kinematic), arbitrary
//! operations (filters pushed and removed, steps with arbitrary measurements, masks and
//! inputs: some NaN, some huge) and arbitrary thread splits: never a panic; a refused call
//! changes nothing; a filter that fails a step keeps its estimate and the others step;
//! every filter left is finite and agrees with `FixedKalman` run on it alone, step by
//! step, where the numbers are sane.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_kalman::{FixedKalman, FixedSystem, KalmanBank, KalmanError};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 32)? { f64::from_bits(u64::arbitrary(u)?) } else { f64::from(i16::arbitrary(u)?) / 1000.0 })
}

fn system(u: &mut Unstructured<'_>) -> Result<Option<FixedSystem<2, 2, 1>>> {
    // a third of the systems are kinematic for 2 states and 2 measurements (A and C
    // diagonal): the bank's kernel that skips the zeros
    let kinematic = u.ratio(1, 3)?;
    let mut m = || value(u);
    let mut a = [[m()?, m()?], [m()?, m()?]];
    let b = [[m()?], [m()?]];
    let mut c = [[m()?, m()?], [m()?, m()?]];
    let g = [[m()?, m()?], [m()?, m()?]];
    let h = [[m()?, m()?], [m()?, m()?]];
    if kinematic {
        (a[0][1], a[1][0], c[0][1], c[1][0]) = (0.0, 0.0, 0.0, 0.0);
    }
    let psd = |g: [[f64; 2]; 2]| {
        let mut s = vesta_kalman::small::mul_t(&g, &g);
        s[0][0] += 1e-3;
        s[1][1] += 1e-3;
        s
    };
    Ok(FixedSystem::new(a, b, c, psd(g), psd(h)).ok())
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let Some(shared) = system(u)? else { return Ok(()) };
    let per_filter = u.arbitrary::<bool>()?;
    let mut bank = if per_filter { KalmanBank::per_filter() } else { KalmanBank::shared(&shared) };
    // the lone twins: the bank's filter i is alone[i]
    let mut alone: Vec<(FixedKalman<2, 2, 1>, FixedSystem<2, 2, 1>)> = Vec::new();
    for _ in 0..u.int_in_range(0..=40usize)? {
        match u.int_in_range(0..=4)? {
            0 => {
                let mean = [value(u)?, value(u)?];
                let d = value(u)?.abs();
                let Ok(kf) = FixedKalman::new(mean, [[1.0 + d, 0.5], [0.5, 1.0 + d]]) else { continue };
                let sys = if per_filter { system(u)?.unwrap_or(shared) } else { shared };
                let at = if per_filter { bank.push_with_system(&kf, &sys) } else { bank.push(&kf) };
                assert_eq!(at.unwrap(), alone.len());
                alone.push((kf, sys));
            }
            1 if !alone.is_empty() => {
                let i = u.int_in_range(0..=alone.len() - 1)?;
                let gone = bank.swap_remove(i).unwrap();
                assert_eq!(gone.mean(), alone.swap_remove(i).0.mean());
            }
            _ => {
                let n = alone.len();
                let ys: Vec<[f64; 2]> = (0..n).map(|_| Ok([value(u)?, value(u)?])).collect::<Result<_>>()?;
                let masks: Vec<[bool; 2]> = (0..n).map(|_| u.arbitrary()).collect::<Result<_>>()?;
                let us: Vec<[f64; 1]> = (0..n).map(|_| Ok([value(u)?])).collect::<Result<_>>()?;
                let use_masks = u.arbitrary::<bool>()?;
                let before = bank.clone();
                // one step, by any of the four calls that take one
                let (ms, us_) = (use_masks.then_some(&masks[..]), Some(&us[..]));
                let got = match u.int_in_range(0..=3)? {
                    0 => bank.par_step(&ys, ms, us_),
                    1 => bank.run(&ys, ms, us_),
                    2 => bank.par_run(&ys, ms, us_),
                    _ => bank.step(&ys, ms, us_),
                };
                let failed: Vec<usize> = match &got {
                    Ok(()) => Vec::new(),
                    Err(KalmanError::FiltersFailed { failures }) => failures.iter().map(|f| f.filter).collect(),
                    Err(KalmanError::InFilter { filter, .. }) => {
                        assert!(*filter < n);
                        for i in 0..n {
                            assert_eq!(bank.mean(i).unwrap().map(f64::to_bits), before.mean(i).unwrap().map(f64::to_bits));
                            assert_eq!(bank.cov(i).unwrap(), before.cov(i).unwrap());
                        }
                        continue;
                    }
                    Err(e) => panic!("unexpected {e}"),
                };
                for (i, (kf, sys)) in alone.iter_mut().enumerate() {
                    let mask = if use_masks { masks[i] } else { [true; 2] };
                    let yo = [mask[0].then_some(ys[i][0]), mask[1].then_some(ys[i][1])];
                    let mut lone = *kf;
                    let lone_ok = lone.update_partial(sys, &yo).and_then(|_| lone.predict(sys, &us[i])).is_ok();
                    if failed.contains(&i) {
                        // a failure is FixedKalman's own: it fails the same step too
                        assert!(!lone_ok, "filter {i}: the bank failed a step FixedKalman takes");
                        assert_eq!(bank.mean(i).unwrap().map(f64::to_bits), before.mean(i).unwrap().map(f64::to_bits));
                        assert_eq!(bank.cov(i).unwrap(), before.cov(i).unwrap());
                    } else {
                        let (m, c) = (bank.mean(i).unwrap(), bank.cov(i).unwrap());
                        assert!(m.iter().chain(c.iter().flatten()).all(|v| v.is_finite()), "filter {i}: {m:?} {c:?}");
                        // where both step and the numbers are of a sane size, they agree to
                        // their rounding, which an ill-conditioned S amplifies (found by
                        // fuzzing: 1e-8 relative with S of condition ~1e9): the tolerance of
                        // the `kalman` target, relative to the mean and to its deviation
                        // (found by fuzzing, too: a prior variance of 1e17 leaves both paths
                        // with errors of a fraction of a deviation, different ones; the
                        // scale in play includes the system and the estimate before the
                        // step, as in the `kalman` target)
                        let before = m.iter().chain(c.iter().flatten()).copied().chain(kf.mean().iter().copied());
                        let system = sys.a().iter().chain(sys.c().iter()).flatten().copied();
                        let sane = before.chain(system).all(|v| v.abs() < 1e3)
                            && kf.cov().iter().flatten().all(|v| v.abs() < 1e6)
                            && lone.mean().iter().all(|v| v.abs() < 1e3);
                        if lone_ok && sane {
                            for a in 0..2 {
                                for b in 0..2 {
                                    let scale = (c[a][a] * c[b][b]).abs().sqrt();
                                    let tol = 1e-6 * (1.0 + c[a][b].abs()) + 1e-3 * scale;
                                    assert!((c[a][b] - lone.cov()[a][b]).abs() <= tol, "filter {i}: {c:?} vs {:?}", lone.cov());
                                }
                                let tol = 1e-6 * (1.0 + m[a].abs()) + 1e-3 * c[a][a].abs().sqrt();
                                assert!(
                                    (m[a] - lone.mean()[a]).abs() <= tol,
                                    "filter {i}: {m:?} vs {:?}; before {:?} {:?}; {sys:?}",
                                    lone.mean(),
                                    kf.mean(),
                                    kf.cov()
                                );
                            }
                        }
                    }
                    // the twin follows the bank, so that rounding does not drift apart
                    *kf = bank.filter(i).unwrap();
                }
            }
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
