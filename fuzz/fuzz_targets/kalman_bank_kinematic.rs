//! The filter bank's kinematic kernel against its dense kernel on the same bank: arbitrary
//! kinematic systems of 4 states and 2 measurements (`A` nonzero only on its diagonal and
//! at `(i, i + 2)`, `C` only at `(a, a)`), arbitrary priors, measurements, masks, inputs
//! and calls, in both covariance forms. Never a panic; a filter the kinematic kernel fails
//! is failed by the dense one too; where both step a filter, the values are equal (`==`:
//! a zero's sign may differ). The one documented difference: where a product only skipped
//! terms read would overflow, the dense kernel fails and the kinematic one does not.
#![no_main]

use arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_kalman::{BankStructure, CovarianceForm, FixedKalman, FixedSystem, KalmanBank, KalmanError};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 32)? { f64::from_bits(u.arbitrary::<u64>()?) } else { f64::from(u.arbitrary::<i16>()?) / 1000.0 })
}

fn failed(r: &vesta_kalman::Result<()>) -> Option<Vec<usize>> {
    match r {
        Ok(()) => Some(Vec::new()),
        Err(KalmanError::FiltersFailed { failures }) => Some(failures.iter().map(|f| f.filter).collect()),
        Err(_) => None,
    }
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let mut a = [[0.0; 4]; 4];
    for i in 0..4 {
        a[i][i] = value(u)?;
        if i + 2 < 4 {
            a[i][i + 2] = value(u)?;
        }
    }
    let c = [[value(u)?, 0.0, 0.0, 0.0], [0.0, value(u)?, 0.0, 0.0]];
    let b = [[value(u)?], [value(u)?], [value(u)?], [value(u)?]];
    let q = [value(u)?.abs() + 1e-3, value(u)?.abs() + 1e-3, value(u)?.abs() + 1e-3, value(u)?.abs() + 1e-3];
    let sw = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { q[i] } else { 0.0 }));
    let sv = [[value(u)?.abs() + 1e-3, 0.0], [0.0, value(u)?.abs() + 1e-3]];
    let Ok(sys) = FixedSystem::<4, 2, 1>::new(a, b, c, sw, sv) else { return Ok(()) };
    let form = if u.arbitrary()? { CovarianceForm::Joseph } else { CovarianceForm::Conditioning };
    let mut fast = KalmanBank::shared(&sys).with_form(form);
    assert_eq!(fast.structure(), BankStructure::Kinematic);
    for _ in 0..u.int_in_range(1..=20usize)? {
        let mean = [value(u)?, value(u)?, value(u)?, value(u)?];
        let d = value(u)?.abs();
        let cov = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 + d } else { 0.1 }));
        if let Ok(kf) = FixedKalman::new(mean, cov) {
            fast.push(&kf.with_form(form)).unwrap();
        }
    }
    let n = fast.len();
    let mut dense = fast.clone().with_dense_kernel();
    assert_eq!(dense.structure(), BankStructure::Dense);
    for _ in 0..u.int_in_range(0..=12usize)? {
        let ys: Vec<[f64; 2]> = (0..n).map(|_| Ok([value(u)?, value(u)?])).collect::<Result<_>>()?;
        let masks: Vec<[bool; 2]> = (0..n).map(|_| u.arbitrary()).collect::<Result<_>>()?;
        let us: Vec<[f64; 1]> = (0..n).map(|_| Ok([value(u)?])).collect::<Result<_>>()?;
        let ms = if u.arbitrary()? { Some(&masks[..]) } else { None };
        let call = u.int_in_range(0..=3)?;
        let mut go = |bank: &mut KalmanBank<4, 2, 1>| match call {
            0 => bank.step(&ys, ms, Some(&us)),
            1 => bank.update(&ys, ms),
            2 => bank.predict(Some(&us)),
            _ => bank.par_step(&ys, ms, Some(&us)),
        };
        let (rf, rd) = (go(&mut fast), go(&mut dense));
        let (Some(ff), Some(fd)) = (failed(&rf), failed(&rd)) else {
            // refused input: refused by both, nothing changed
            assert_eq!(rf.is_err(), rd.is_err());
            continue;
        };
        for i in 0..n {
            let (x, y) = (fast.filter(i).unwrap(), dense.filter(i).unwrap());
            if ff.contains(&i) {
                assert!(fd.contains(&i), "filter {i}: the kinematic kernel failed a step the dense one took");
            } else if !fd.contains(&i) {
                assert_eq!(x.mean(), y.mean(), "filter {i}: mean");
                assert_eq!(x.cov(), y.cov(), "filter {i}: covariance");
            }
            // keep the two banks on the same estimates
            dense.set_filter(i, &x).unwrap();
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
