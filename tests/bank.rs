//! The filter bank (`vesta_kalman::KalmanBank`) against `FixedKalman` run on each filter
//! alone: the same means, covariances and innovations to rounding (the bank fuses its
//! multiply-adds, `FixedKalman` does not), with shared and per-filter systems, random
//! masks, both covariance forms, tracks born and dying mid-run; the same bits whatever
//! the number of threads and however the steps are split into calls; and its failures,
//! each filter's own.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use vesta_kalman::small::{self, SMat, SVec};
use vesta_kalman::{
    BANK_LANES, CovarianceForm, FixedInnovation, FixedKalman, FixedSystem, KalmanBank, KalmanError,
    LinalgError,
};

const N: usize = 4;
const M: usize = 2;
const P: usize = 1;
type Sys = FixedSystem<N, M, P>;
type Kf = FixedKalman<N, M, P>;
type Bank = KalmanBank<N, M, P>;

fn spd<const K: usize>(rng: &mut StdRng, floor: f64) -> SMat<K, K> {
    let g: SMat<K, K> = std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
    let mut s = small::mul_t(&g, &g);
    for (i, row) in s.iter_mut().enumerate() {
        row[i] += floor;
    }
    s
}

/// A random stable system: `A` near `0.95 I`, random `B`, `C`, SPD covariances.
fn random_system(rng: &mut StdRng) -> Sys {
    let a: SMat<N, N> = std::array::from_fn(|i| {
        std::array::from_fn(|j| if i == j { 0.95 } else { 0.0 } + rng.random_range(-0.08..0.08))
    });
    let b: SMat<N, P> = std::array::from_fn(|_| [rng.random_range(-1.0..1.0)]);
    let c: SMat<M, N> = std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
    Sys::new(a, b, c, spd(rng, 0.01), spd(rng, 0.05)).unwrap()
}

fn random_filter(rng: &mut StdRng, form: CovarianceForm) -> Kf {
    let mean: SVec<N> = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
    Kf::new(mean, spd(rng, 0.1)).unwrap().with_form(form)
}

/// A mask with every pattern: all present most of the time, sometimes one or none.
fn random_mask(rng: &mut StdRng) -> [bool; M] {
    match rng.random_range(0..10) {
        0 => [false, true],
        1 => [true, false],
        2 => [false, false],
        _ => [true, true],
    }
}

fn assert_same_filter(bank: &Bank, i: usize, kf: &Kf, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&bank.mean(i).unwrap()), bits(kf.mean()), "{what}: mean of filter {i}");
    let cov = bank.cov(i).unwrap();
    assert_eq!(bits(cov.as_flattened()), bits(kf.cov().as_flattened()), "{what}: covariance of filter {i}");
}

/// The largest difference allowed between the bank and `FixedKalman`, in units of the
/// quantity's scale (for a covariance entry `sqrt(Σii Σjj)`, for a mean entry the
/// standard deviation): rounding only. Measured: about 3e-14 one step from the same
/// estimate (asserted below 1e-13 there), up to about 1e-13 after 60 steps apart.
const ROUNDING: f64 = 1e-12;

fn assert_close_filter(bank: &Bank, i: usize, kf: &Kf, what: &str) -> f64 {
    let (mean, cov) = (bank.mean(i).unwrap(), bank.cov(i).unwrap());
    let mut worst: f64 = 0.0;
    for a in 0..N {
        let sa = kf.cov()[a][a].sqrt();
        worst = worst.max((mean[a] - kf.mean()[a]).abs() / sa.max(1e-300));
        for b in 0..N {
            let scale = (kf.cov()[a][a] * kf.cov()[b][b]).sqrt();
            worst = worst.max((cov[a][b] - kf.cov()[a][b]).abs() / scale);
        }
    }
    assert!(worst <= ROUNDING, "{what}: filter {i} differs from FixedKalman by {worst:e} of its scale");
    worst
}

fn assert_close_innovation(got: Option<FixedInnovation<M>>, want: Option<FixedInnovation<M>>, what: &str) {
    match (got, want) {
        (None, None) => {}
        (Some(g), Some(w)) => {
            assert_eq!(g.present, w.present, "{what}");
            let near = |a: f64, b: f64| (a - b).abs() <= ROUNDING * (1.0 + b.abs());
            for a in 0..M {
                assert!(
                    near(g.residual[a], w.residual[a]),
                    "{what}: residual {:?} {:?}",
                    g.residual,
                    w.residual
                );
                assert_eq!(g.residual[a] == 0.0, w.residual[a] == 0.0, "{what}: absent components are 0");
            }
            assert!(near(g.nis, w.nis), "{what}: NIS {} {}", g.nis, w.nis);
            assert!(near(g.log_likelihood(), w.log_likelihood()), "{what}: log-likelihood");
        }
        (g, w) => panic!("{what}: bank {g:?}, alone {w:?}"),
    }
}

fn assert_same_innovation(got: Option<FixedInnovation<M>>, want: Option<FixedInnovation<M>>, what: &str) {
    let bits = |i: Option<FixedInnovation<M>>| {
        i.map(|i| (i.present, i.residual.map(f64::to_bits), i.nis.to_bits(), i.log_likelihood().to_bits()))
    };
    assert_eq!(bits(got), bits(want), "{what}");
}

/// One step of a lone filter as the bank defines it: update with the present components,
/// then predict.
fn fixed_step(
    kf: &mut Kf,
    sys: &Sys,
    y: &SVec<M>,
    mask: &[bool; M],
    u: &SVec<P>,
) -> Option<FixedInnovation<M>> {
    let yo: [Option<f64>; M] = std::array::from_fn(|a| mask[a].then_some(y[a]));
    let inn = if mask.iter().all(|&p| p) {
        Some(kf.update(sys, y).unwrap())
    } else {
        kf.update_partial(sys, &yo).unwrap()
    };
    kf.predict(sys, u).unwrap();
    inn
}

#[test]
fn every_filter_is_what_fixed_kalman_gives_alone() {
    let mut worst: f64 = 0.0;
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        for shared in [true, false] {
            let mut rng = StdRng::seed_from_u64(20261218 + u64::from(shared));
            let count = 3 * BANK_LANES + 5; // a partial last block
            let systems: Vec<Sys> = if shared {
                vec![random_system(&mut rng)]
            } else {
                (0..count).map(|_| random_system(&mut rng)).collect()
            };
            let sys_of = |i: usize| &systems[if shared { 0 } else { i }];
            let mut bank =
                if shared { Bank::shared(&systems[0]) } else { Bank::per_filter() }.with_form(form);
            let mut alone: Vec<Kf> = (0..count).map(|_| random_filter(&mut rng, form)).collect();
            for (i, kf) in alone.iter().enumerate() {
                let at = if shared { bank.push(kf) } else { bank.push_with_system(kf, sys_of(i)) };
                assert_eq!(at.unwrap(), i);
            }
            let what = format!("{form:?}, shared {shared}");
            for step in 0..60 {
                let ys: Vec<SVec<M>> =
                    (0..count).map(|_| [rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0)]).collect();
                // whole steps (the unmasked kernel) and masked ones alternate
                let masks: Option<Vec<[bool; M]>> =
                    (step % 3 != 0).then(|| (0..count).map(|_| random_mask(&mut rng)).collect());
                let us: Vec<SVec<P>> = (0..count).map(|_| [rng.random_range(-1.0..1.0)]).collect();
                bank.step(&ys, masks.as_deref(), Some(&us)).unwrap();
                for i in 0..count {
                    let mask = masks.as_ref().map_or([true; M], |m| m[i]);
                    let inn = fixed_step(&mut alone[i], sys_of(i), &ys[i], &mask, &us[i]);
                    let tag = format!("{what}, step {step}, filter {i}");
                    worst = worst.max(assert_close_filter(&bank, i, &alone[i], &tag));
                    assert_close_innovation(bank.innovation(i).unwrap(), inn, &tag);
                }
            }
        }
    }
    println!("bank vs FixedKalman: largest difference {worst:.2e} of the scale");
    // fused and unfused rounding differ: were they equal, this test would compare nothing
    assert!(worst > 0.0);
}

#[test]
fn predict_update_step_and_run_agree() {
    let mut rng = StdRng::seed_from_u64(7);
    let sys = random_system(&mut rng);
    let count = 2 * BANK_LANES + 3;
    let filters: Vec<Kf> = (0..count).map(|_| random_filter(&mut rng, CovarianceForm::Joseph)).collect();
    let steps = 25;
    let ys: Vec<SVec<M>> =
        (0..steps * count).map(|_| [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)]).collect();
    let masks: Vec<[bool; M]> = (0..steps * count).map(|_| random_mask(&mut rng)).collect();
    let us: Vec<SVec<P>> = (0..steps * count).map(|_| [rng.random_range(-1.0..1.0)]).collect();
    let fresh = || {
        let mut b = Bank::shared(&sys);
        for f in &filters {
            b.push(f).unwrap();
        }
        b
    };
    let (mut by_run, mut by_step, mut by_halves) = (fresh(), fresh(), fresh());
    by_run.run(&ys, Some(&masks), Some(&us)).unwrap();
    for t in 0..steps {
        let r = t * count..(t + 1) * count;
        by_step.step(&ys[r.clone()], Some(&masks[r.clone()]), Some(&us[r.clone()])).unwrap();
        by_halves.update(&ys[r.clone()], Some(&masks[r.clone()])).unwrap();
        by_halves.predict(Some(&us[r])).unwrap();
    }
    for i in 0..count {
        let want = by_run.filter(i).unwrap();
        assert_same_filter(&by_step, i, &want, "step");
        assert_same_filter(&by_halves, i, &want, "update then predict");
        assert_same_innovation(by_step.innovation(i).unwrap(), by_run.innovation(i).unwrap(), "innovation");
    }
    // no input is the same as zeros
    let (mut none, mut zeros) = (fresh(), fresh());
    none.predict(None).unwrap();
    zeros.predict(Some(&vec![[0.0]; count])).unwrap();
    for i in 0..count {
        assert_same_filter(&none, i, &zeros.filter(i).unwrap(), "no input");
    }
}

#[test]
fn tracks_are_born_and_die_mid_run() {
    let mut worst: f64 = 0.0;
    for shared in [false, true] {
        let mut rng = StdRng::seed_from_u64(99 + u64::from(shared));
        let common = random_system(&mut rng);
        let mut bank = if shared { Bank::shared(&common) } else { Bank::per_filter() };
        // the bank's index i holds the track alone[i], as swap_remove moves them, with
        // its last innovation
        let mut alone: Vec<(Kf, Sys, Option<FixedInnovation<M>>)> = Vec::new();
        for step in 0..120 {
            // births
            for _ in 0..rng.random_range(0..4) {
                let kf = random_filter(&mut rng, CovarianceForm::Joseph);
                let sys = if shared { common } else { random_system(&mut rng) };
                let at = if shared { bank.push(&kf) } else { bank.push_with_system(&kf, &sys) };
                assert_eq!(at.unwrap(), alone.len());
                alone.push((kf, sys, None));
            }
            // deaths, anywhere, the last too
            for _ in 0..rng.random_range(0..3) {
                if alone.is_empty() {
                    break;
                }
                let i = rng.random_range(0..alone.len());
                let gone = bank.swap_remove(i).unwrap();
                let (want, ..) = alone.swap_remove(i);
                assert_eq!(gone.mean(), want.mean());
                assert_eq!(gone.cov(), want.cov());
            }
            assert_eq!(bank.len(), alone.len());
            // the innovations moved with their tracks
            for (i, (.., inn)) in alone.iter().enumerate() {
                assert_same_innovation(
                    bank.innovation(i).unwrap(),
                    *inn,
                    &format!("innovation {i} after removals"),
                );
            }
            let ys: Vec<SVec<M>> = (0..alone.len())
                .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)])
                .collect();
            let masks: Vec<[bool; M]> = (0..alone.len()).map(|_| random_mask(&mut rng)).collect();
            bank.step(&ys, Some(&masks), None).unwrap();
            for (i, (kf, sys, inn)) in alone.iter_mut().enumerate() {
                let want = fixed_step(kf, sys, &ys[i], &masks[i], &[0.0]);
                worst = worst.max(assert_close_filter(&bank, i, kf, &format!("step {step}")));
                assert_close_innovation(bank.innovation(i).unwrap(), want, &format!("step {step}"));
                // the lone filter follows the bank, so that rounding does not drift apart
                *kf = bank.filter(i).unwrap();
                *inn = bank.innovation(i).unwrap();
                assert_eq!(bank.system(i).unwrap(), *sys);
            }
        }
        assert!(bank.len() > 20, "the run ends with a crowd: {}", bank.len());
        // the setters: a filter and a system replaced, then stepped as FixedKalman steps them
        let (kf, sys) = (random_filter(&mut rng, CovarianceForm::Joseph), random_system(&mut rng));
        bank.set_filter(5, &kf).unwrap();
        assert_eq!(bank.innovation(5).unwrap(), None);
        if shared {
            bank.set_shared_system(&sys).unwrap();
        } else {
            bank.set_system(5, &sys).unwrap();
        }
        let ys = vec![[0.3, -0.4]; bank.len()];
        bank.step(&ys, None, None).unwrap();
        let mut lone = kf;
        let want = fixed_step(&mut lone, &sys, &ys[5], &[true; M], &[0.0]);
        assert_close_filter(&bank, 5, &lone, "after set_filter and set_system");
        assert_close_innovation(bank.innovation(5).unwrap(), want, "after set_filter");
        assert_eq!(bank.innovations().len(), bank.len());
        bank.clear();
        assert!(bank.is_empty() && bank.step(&[], None, None).is_ok());
    }
    println!(
        "bank vs FixedKalman, one step from the same estimate: largest difference {worst:.2e} of the scale"
    );
    // one step apart, the two paths differ by their rounding only
    assert!(worst < 1e-13, "{worst:e}");
}

/// A bank honours its covariance form: the Joseph and the conditioning forms round
/// differently, so their banks, given the same steps, differ in the bits (and agree to
/// rounding).
#[test]
fn the_covariance_form_is_honoured() {
    let mut rng = StdRng::seed_from_u64(17);
    let sys = random_system(&mut rng);
    let filters: Vec<Kf> = (0..12).map(|_| random_filter(&mut rng, CovarianceForm::Joseph)).collect();
    let mut joseph = Bank::shared(&sys);
    let mut cond = Bank::shared(&sys).with_form(CovarianceForm::Conditioning);
    for f in &filters {
        joseph.push(f).unwrap();
        cond.push(&f.with_form(CovarianceForm::Conditioning)).unwrap();
    }
    let ys: Vec<SVec<M>> =
        (0..12 * 20).map(|_| [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)]).collect();
    joseph.run(&ys, None, None).unwrap();
    cond.run(&ys, None, None).unwrap();
    let differ = (0..12).any(|i| joseph.cov(i).unwrap() != cond.cov(i).unwrap());
    assert!(differ, "the two forms gave the same bits");
    for i in 0..12 {
        assert_close_filter(&cond, i, &joseph.filter(i).unwrap(), "the two forms");
    }
}

/// Below the smallest normal pivot, `1/d` overflows though `1/√d` does not: the vector
/// path gives up on the lane and FixedKalman steps it (found in review).
#[test]
fn a_lane_the_vectors_cannot_step_is_stepped_by_fixed_kalman() {
    let sys = FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1e-160]], [[0.0]], [[0.0]]).unwrap();
    let prior = FixedKalman::<1, 1, 0>::new([0.0], [[1.0]]).unwrap();
    let mut bank = KalmanBank::shared(&sys);
    bank.push(&prior).unwrap();
    bank.update(&[[1e-160]], None).unwrap();
    let mut lone = prior;
    let inn = lone.update(&sys, &[1e-160]).unwrap();
    assert_eq!(bank.mean(0).unwrap().map(f64::to_bits), lone.mean().map(f64::to_bits));
    assert_eq!(bank.cov(0).unwrap()[0][0].to_bits(), lone.cov()[0][0].to_bits());
    let got = bank.innovation(0).unwrap().unwrap();
    assert_eq!(
        (got.nis.to_bits(), got.residual[0].to_bits()),
        (inn.nis.to_bits(), inn.residual[0].to_bits())
    );
    assert_eq!(got.log_likelihood().to_bits(), inn.log_likelihood().to_bits());
}

/// In a run, a filter that fails a step keeps its estimate and takes the next steps; the
/// failures come in the order of steps, then filters, on one thread or two.
#[test]
fn a_run_reports_every_failing_step_in_order() {
    let mut rng = StdRng::seed_from_u64(23);
    let good = random_system(&mut rng);
    // C = 0, Σv = 0: every update of this filter fails
    let singular = Sys::new(*good.a(), *good.b(), [[0.0; N]; M], *good.process_cov(), [[0.0; M]; M]).unwrap();
    let count = 3 * BANK_LANES + 1;
    let mut bank = Bank::per_filter();
    for i in 0..count {
        let sys = if i == 2 || i == count - 1 { singular } else { good };
        bank.push_with_system(&random_filter(&mut rng, CovarianceForm::Joseph), &sys).unwrap();
    }
    let steps = 4;
    let ys: Vec<SVec<M>> =
        (0..steps * count).map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect();
    let before = bank.clone();
    let mut par = bank.clone();
    let e = bank.run(&ys, None, None).unwrap_err();
    let KalmanError::FiltersFailed { failures } = &e else { panic!("{e}") };
    let got: Vec<(usize, usize)> = failures.iter().map(|f| (f.step, f.filter)).collect();
    let want: Vec<(usize, usize)> = (0..steps).flat_map(|t| [(t, 2), (t, count - 1)]).collect();
    assert_eq!(got, want);
    let pe = par.par_run(&ys, None, None).unwrap_err();
    assert_eq!(pe, e, "two threads report the same failures");
    for i in [2, count - 1] {
        assert_same_filter(&bank, i, &before.filter(i).unwrap(), "a failing filter keeps its estimate");
    }
    for i in 0..count {
        assert_same_filter(&par, i, &bank.filter(i).unwrap(), "two threads");
    }
}

#[test]
fn threads_change_no_bit() {
    let mut rng = StdRng::seed_from_u64(5);
    let sys = random_system(&mut rng);
    let count = 61 * BANK_LANES + 3;
    let filters: Vec<Kf> = (0..count).map(|_| random_filter(&mut rng, CovarianceForm::Joseph)).collect();
    let steps = 8;
    let ys: Vec<SVec<M>> =
        (0..steps * count).map(|_| [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)]).collect();
    let masks: Vec<[bool; M]> = (0..steps * count).map(|_| random_mask(&mut rng)).collect();
    let mut one = Bank::shared(&sys);
    for f in &filters {
        one.push(f).unwrap();
    }
    let (mut many_run, mut many_step) = (one.clone(), one.clone());
    one.run(&ys, Some(&masks), None).unwrap();
    for threads in [2, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut r = many_run.clone();
            r.par_run(&ys, Some(&masks), None).unwrap();
            let mut s = many_step.clone();
            for t in 0..steps {
                let rg = t * count..(t + 1) * count;
                s.par_step(&ys[rg.clone()], Some(&masks[rg]), None).unwrap();
            }
            for i in 0..count {
                let want = one.filter(i).unwrap();
                assert_same_filter(&r, i, &want, &format!("par_run, {threads} threads"));
                assert_same_filter(&s, i, &want, &format!("par_step, {threads} threads"));
            }
        });
    }
    many_run.par_update(&ys[..count], Some(&masks[..count])).unwrap();
    many_run.par_predict(None).unwrap();
    many_step.step(&ys[..count], Some(&masks[..count]), None).unwrap();
    for i in 0..count {
        assert_same_filter(&many_run, i, &many_step.filter(i).unwrap(), "par_update, par_predict");
    }
}

#[test]
fn bad_input_names_the_filter_and_changes_nothing() {
    let mut rng = StdRng::seed_from_u64(11);
    let sys = random_system(&mut rng);
    let mut bank = Bank::shared(&sys);
    for _ in 0..20 {
        bank.push(&random_filter(&mut rng, CovarianceForm::Joseph)).unwrap();
    }
    let before = bank.clone();
    let unchanged = |bank: &Bank| {
        for i in 0..20 {
            assert_same_filter(bank, i, &before.filter(i).unwrap(), "after a refused call");
        }
    };
    let mut ys = vec![[1.0, 2.0]; 20];
    ys[13][1] = f64::NAN;
    let e = bank.step(&ys, None, None).unwrap_err();
    assert_eq!(
        e,
        KalmanError::InFilter {
            filter: 13,
            step: 0,
            error: Box::new(LinalgError::NonFinite { what: "measurement y", row: 1, col: 0 }.into())
        }
    );
    assert_eq!(e.to_string(), "filter 13 at step 0: measurement y entry (1, 0) is not finite");
    unchanged(&bank);
    // a NaN in an absent component is no measurement at all
    let mut masks = vec![[true; M]; 20];
    masks[13] = [true, false];
    bank.clone().update(&ys, Some(&masks)).unwrap();
    // inputs: the step is named in a run
    let mut us = vec![[0.5]; 40];
    us[27] = [f64::INFINITY];
    let e = bank.run(&[[1.0, 1.0]; 40], None, Some(&us)).unwrap_err();
    assert!(matches!(e, KalmanError::InFilter { filter: 7, step: 1, .. }), "{e}");
    unchanged(&bank);
    // lengths
    let short = bank.update(&ys[..19], None).unwrap_err();
    assert!(
        matches!(short, KalmanError::Linalg(LinalgError::DimensionMismatch { expected: 20, got: 19, .. })),
        "{short}"
    );
    assert!(bank.update(&ys, Some(&masks[..3])).is_err());
    assert!(bank.predict(Some(&[[0.0]; 21])).is_err());
    assert!(matches!(bank.run(&[[0.0; 2]; 30], None, None), Err(KalmanError::Sequence { .. })));
    assert!(matches!(bank.run(&[], None, None), Err(KalmanError::Sequence { .. })));
    unchanged(&bank);
    // misuse
    assert!(matches!(bank.push_with_system(&before.filter(0).unwrap(), &sys), Err(KalmanError::Bank { .. })));
    assert!(matches!(bank.set_system(0, &sys), Err(KalmanError::Bank { .. })));
    assert!(matches!(Bank::per_filter().push(&before.filter(0).unwrap()), Err(KalmanError::Bank { .. })));
    let other = before.filter(0).unwrap().with_form(CovarianceForm::Conditioning);
    assert!(matches!(bank.push(&other), Err(KalmanError::Bank { .. })));
    assert_eq!(bank.mean(20), Err(KalmanError::NoSuchFilter { index: 20, len: 20 }));
    assert!(
        bank.swap_remove(20).is_err() && bank.innovation(99).is_err() && bank.set_filter(20, &other).is_err()
    );
    unchanged(&bank);
}

#[test]
fn a_failing_filter_keeps_its_estimate_and_the_others_step() {
    let mut rng = StdRng::seed_from_u64(3);
    let good = random_system(&mut rng);
    // C = 0 and Σv = 0: S = 0 is not positive definite
    let singular = Sys::new(*good.a(), *good.b(), [[0.0; N]; M], *good.process_cov(), [[0.0; M]; M]).unwrap();
    // A = 1e200 I: the prediction overflows
    let huge = Sys::new(
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1e200 } else { 0.0 })),
        *good.b(),
        *good.c(),
        *good.process_cov(),
        *good.measurement_cov(),
    )
    .unwrap();
    let count = 19;
    let mut bank = Bank::per_filter();
    let mut alone = Vec::new();
    for i in 0..count {
        let sys = match i {
            4 => singular,
            9 | 17 => huge,
            _ => good,
        };
        let kf = random_filter(&mut rng, CovarianceForm::Joseph);
        bank.push_with_system(&kf, &sys).unwrap();
        alone.push((kf, sys));
    }
    let ys = vec![[0.5, -0.5]; count];
    let e = bank.step(&ys, None, None).unwrap_err();
    let KalmanError::FiltersFailed { failures } = &e else { panic!("{e}") };
    assert_eq!(failures.iter().map(|f| f.filter).collect::<Vec<_>>(), [4, 9, 17]);
    for (i, (kf, sys)) in alone.iter_mut().enumerate() {
        // what FixedKalman says for the same step, and where it leaves the filter
        let mut lone = *kf;
        let got = lone.update(sys, &ys[i]).and_then(|_| lone.predict(sys, &[0.0]));
        match failures.iter().find(|f| f.filter == i) {
            Some(f) => {
                assert_eq!(Err(f.error.clone()), got, "filter {i}");
                assert_same_filter(&bank, i, kf, "a failed filter keeps its estimate");
                assert_eq!(bank.innovation(i).unwrap(), None);
            }
            None => {
                got.unwrap();
                assert_close_filter(&bank, i, &lone, "the others step");
            }
        }
    }
    assert!(
        e.to_string().starts_with("3 filter step(s) failed and kept their estimate, the others stepped; the first: filter 4 at step 0: innovation covariance S is not positive definite"),
        "{e}"
    );
    assert!(matches!(
        failures[1].error,
        KalmanError::Linalg(LinalgError::Overflow { what: "predicted covariance" })
    ));
}

/// Found by fuzzing (`fuzz/fuzz_targets/kalman_bank.rs`): a prior variance of 1.4e17 with
/// a measurement that pins that direction down. The Joseph form as products damps the
/// rounding of its left factor; the expanded form `Σ − KΣxyᵀ + (KS − Σxy)Kᵀ` the bank once
/// used did not, and gave a predicted variance of 35.7 where it is 0.028. The expected
/// values are the step in exact rational arithmetic (Python's `fractions` on the same
/// doubles: K = Σ Cᵀ S⁻¹ with S inverted exactly, Σ⁺ = Σ − K C Σ, then A Σ⁺ Aᵀ + Σw).
/// Both paths lose digits to the 1e17: FixedKalman's mean is off by up to 40 % of a
/// standard deviation and its covariance by 0.1 % of its scale; the bank's mean by up to
/// 7 %, its covariance by up to 8 %. Neither loses the estimate, which is what is checked
/// (the expanded form was off by 1,000 times the scale).
#[test]
fn an_ill_conditioned_prior_keeps_the_joseph_forms_robustness() {
    let sys = FixedSystem::<2, 2, 1>::new(
        [[6.168, 11.302], [-10.538, -10.538]],
        [[-0.042], [-10.538]],
        [[-10.538, -10.538], [-0.001, -0.001]],
        [[0.001002, 2e-6], [2e-6, 0.001002]],
        [[0.001002, 0.019534000000000003], [0.019534000000000003, 191.97846]],
    )
    .unwrap();
    let prior = FixedKalman::new(
        [35.42239008818669, 134.831278183758],
        [[1.4290471487369875e17, 21.2399441875], [21.2399441875, 0.0010020000000009882]],
    )
    .unwrap();
    let exact_mean: [f64; 2] = [682.1546654348567, 19.303772124310377];
    let exact_cov: [[f64; 2]; 2] =
        [[0.027755264319075393, -0.0005833175723675455], [-0.0005833175723675455, 0.0020020124153062894]];
    let mut bank = KalmanBank::shared(&sys);
    bank.push(&prior).unwrap();
    bank.step(&[[17.219, 17.219]], None, Some(&[[-0.198]])).unwrap();
    let mut lone = prior;
    lone.update(&sys, &[17.219, 17.219]).unwrap();
    lone.predict(&sys, &[-0.198]).unwrap();
    for (what, m, c) in
        [("bank", bank.mean(0).unwrap(), bank.cov(0).unwrap()), ("FixedKalman", *lone.mean(), *lone.cov())]
    {
        println!("{what}: {m:?} {c:?}");
        for a in 0..2 {
            let sd = exact_cov[a][a].sqrt();
            assert!((m[a] - exact_mean[a]).abs() <= 0.5 * sd, "{what}: mean {m:?}");
            for b in 0..2 {
                let scale = (exact_cov[a][a] * exact_cov[b][b]).sqrt();
                assert!((c[a][b] - exact_cov[a][b]).abs() <= 0.15 * scale, "{what}: covariance {c:?}");
            }
        }
    }
}

/// A kinematic system (`A` nonzero only on its diagonal and at `(i, i + M)`, `C = [D 0]`):
/// the bank's kernel skips the products with the zeros, and gives the dense kernel's values
/// (the same numbers, a zero's sign aside) and `FixedKalman`'s to rounding, with masks and
/// both forms; the structure is found on the values, and a shared system only.
#[test]
fn a_kinematic_system_skips_its_zeros_and_changes_no_value() {
    use vesta_kalman::{BankStructure, ConstantVelocity, LinearSystem};
    let mut rng = StdRng::seed_from_u64(31);
    let kinematic = |rng: &mut StdRng| -> Sys {
        let a: SMat<N, N> = std::array::from_fn(|i| {
            std::array::from_fn(|k| {
                if k == i {
                    0.95 + rng.random_range(-0.05..0.05)
                } else if k == i + M {
                    rng.random_range(-0.5..0.5)
                } else {
                    0.0
                }
            })
        });
        let b: SMat<N, P> = std::array::from_fn(|_| [rng.random_range(-1.0..1.0)]);
        let c: SMat<M, N> = std::array::from_fn(|a| {
            std::array::from_fn(|k| if k == a { rng.random_range(0.5..2.0) } else { 0.0 })
        });
        Sys::new(a, b, c, spd(rng, 0.01), spd(rng, 0.05)).unwrap()
    };
    // the structure, found on the values
    let cv = FixedSystem::<4, 2, 0>::try_from(
        &LinearSystem::constant_velocity(&ConstantVelocity::default()).unwrap(),
    )
    .unwrap();
    assert_eq!(KalmanBank::shared(&cv).structure(), BankStructure::Kinematic, "the constant-velocity model");
    let sys = kinematic(&mut rng);
    assert_eq!(Bank::shared(&sys).structure(), BankStructure::Kinematic);
    assert_eq!(Bank::shared(&sys).with_dense_kernel().structure(), BankStructure::Dense);
    assert_eq!(Bank::shared(&random_system(&mut rng)).structure(), BankStructure::Dense);
    assert_eq!(Bank::per_filter().structure(), BankStructure::Dense, "per-filter systems are dense");
    let mut off = *sys.a();
    off[2][0] = 1e-300; // one nonzero off the pattern
    let off = Sys::new(off, *sys.b(), *sys.c(), *sys.process_cov(), *sys.measurement_cov()).unwrap();
    assert_eq!(Bank::shared(&off).structure(), BankStructure::Dense);
    let mut cz = *sys.c();
    cz[1][0] = -0.25;
    let cz = Sys::new(*sys.a(), *sys.b(), cz, *sys.process_cov(), *sys.measurement_cov()).unwrap();
    assert_eq!(Bank::shared(&cz).structure(), BankStructure::Dense);
    let mut zero_on = *sys.a();
    zero_on[1][1 + M] = 0.0; // a zero on the pattern: still kinematic
    let zero_on = Sys::new(zero_on, *sys.b(), *sys.c(), *sys.process_cov(), *sys.measurement_cov()).unwrap();
    assert_eq!(Bank::shared(&zero_on).structure(), BankStructure::Kinematic);
    let mut set = Bank::shared(&sys);
    set.set_shared_system(&off).unwrap();
    assert_eq!(set.structure(), BankStructure::Dense, "checked again when the system changes");

    let mut worst: f64 = 0.0;
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        let count = 3 * BANK_LANES + 5;
        let mut fast = Bank::shared(&sys).with_form(form);
        let mut dense = Bank::shared(&sys).with_form(form).with_dense_kernel();
        let mut alone: Vec<Kf> = (0..count).map(|_| random_filter(&mut rng, form)).collect();
        for kf in &alone {
            fast.push(kf).unwrap();
            dense.push(kf).unwrap();
        }
        for step in 0..60 {
            let ys: Vec<SVec<M>> =
                (0..count).map(|_| [rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0)]).collect();
            let masks: Option<Vec<[bool; M]>> =
                (step % 3 != 0).then(|| (0..count).map(|_| random_mask(&mut rng)).collect());
            let us: Vec<SVec<P>> = (0..count).map(|_| [rng.random_range(-1.0..1.0)]).collect();
            match step % 4 {
                // every entry point: a step, or an update then a prediction
                0 | 1 => {
                    fast.step(&ys, masks.as_deref(), Some(&us)).unwrap();
                    dense.step(&ys, masks.as_deref(), Some(&us)).unwrap();
                }
                _ => {
                    fast.update(&ys, masks.as_deref()).unwrap();
                    fast.predict(Some(&us)).unwrap();
                    dense.update(&ys, masks.as_deref()).unwrap();
                    dense.predict(Some(&us)).unwrap();
                }
            }
            for i in 0..count {
                let tag = format!("{form:?}, step {step}, filter {i}");
                let (f, d) = (fast.filter(i).unwrap(), dense.filter(i).unwrap());
                // `==`, not the bits: a skipped `+ 0·y` can turn a −0 into the +0 it is equal to
                assert_eq!(f.mean(), d.mean(), "{tag}: mean, kinematic vs dense kernel");
                assert_eq!(f.cov(), d.cov(), "{tag}: covariance, kinematic vs dense kernel");
                let mask = masks.as_ref().map_or([true; M], |m| m[i]);
                let inn = fixed_step(&mut alone[i], &sys, &ys[i], &mask, &us[i]);
                worst = worst.max(assert_close_filter(&fast, i, &alone[i], &tag));
                assert_close_innovation(fast.innovation(i).unwrap(), inn, &tag);
                let (fi, di) = (fast.innovation(i).unwrap(), dense.innovation(i).unwrap());
                assert_eq!(fi.map(|x| x.nis), di.map(|x| x.nis), "{tag}: NIS");
            }
        }
    }
    println!("kinematic bank vs FixedKalman: largest difference {worst:.2e} of the scale");
}

/// The kinematic kernel is the one that runs: skipping `+ 0·y` keeps a `−0` that the dense
/// kernel's `0·x + (−0)` turns into `+0` (equal values, told apart by their sign).
#[test]
fn the_kinematic_kernel_is_the_one_that_runs() {
    use vesta_kalman::{ConstantVelocity, LinearSystem};
    let cv = FixedSystem::<4, 2, 0>::try_from(
        &LinearSystem::constant_velocity(&ConstantVelocity::default()).unwrap(),
    )
    .unwrap();
    let kf = FixedKalman::<4, 2, 0>::new([1.0, -0.0, 0.0, -0.0], small::identity()).unwrap();
    let mut fast = KalmanBank::shared(&cv);
    fast.push(&kf).unwrap();
    let mut dense = fast.clone().with_dense_kernel();
    fast.predict(None).unwrap();
    dense.predict(None).unwrap();
    let (f, d) = (fast.mean(0).unwrap()[1], dense.mean(0).unwrap()[1]);
    // μ₁ = A₁₀ μ₀ + A₁₁ μ₁ + A₁₃ μ₃: densely (0·1 = +0) + (−0) + 0.1·(−0) = +0; kept terms only: −0
    assert!(f == 0.0 && d == 0.0 && f.is_sign_negative() && d.is_sign_positive(), "{f:?} {d:?}");
    let mut lone = kf;
    lone.predict(&cv, &[]).unwrap();
    assert_eq!(fast.mean(0).unwrap(), *lone.mean());
}

/// SORT's box model (state `[u, v, s, r, u', v', s']`, the first four measured, `r`
/// without a rate) is kinematic for 7 states and 4 measurements: the kernel gives the
/// dense kernel's values and `FixedKalman`'s to rounding.
#[test]
fn sorts_box_model_is_kinematic() {
    use vesta_kalman::BankStructure;
    let mut a = small::identity::<7>();
    for i in 0..3 {
        a[i][i + 4] = 1.0;
    }
    let c: SMat<4, 7> = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }));
    let q: SMat<7, 7> = std::array::from_fn(|i| {
        std::array::from_fn(|j| if i == j { [1.0, 1.0, 1.0, 1.0, 0.01, 0.01, 1e-4][i] } else { 0.0 })
    });
    let r: SMat<4, 4> = std::array::from_fn(|i| {
        std::array::from_fn(|j| if i == j { [1.0, 1.0, 10.0, 10.0][i] } else { 0.0 })
    });
    let sys = FixedSystem::<7, 4, 0>::new(a, [[]; 7], c, q, r).unwrap();
    let mut fast = KalmanBank::shared(&sys);
    assert_eq!(fast.structure(), BankStructure::Kinematic);
    let mut rng = StdRng::seed_from_u64(77);
    let count = 2 * BANK_LANES + 3;
    let mut alone: Vec<FixedKalman<7, 4, 0>> = (0..count)
        .map(|_| {
            let mean: SVec<7> = std::array::from_fn(|_| rng.random_range(-50.0..50.0));
            FixedKalman::new(mean, spd(&mut rng, 1.0)).unwrap()
        })
        .collect();
    for kf in &alone {
        fast.push(kf).unwrap();
    }
    let mut dense = fast.clone().with_dense_kernel();
    for step in 0..40 {
        let ys: Vec<SVec<4>> =
            (0..count).map(|_| std::array::from_fn(|_| rng.random_range(-60.0..60.0))).collect();
        let masks: Option<Vec<[bool; 4]>> = (step % 2 == 1)
            .then(|| (0..count).map(|_| std::array::from_fn(|_| rng.random_range(0..4) > 0)).collect());
        fast.step(&ys, masks.as_deref(), None).unwrap();
        dense.step(&ys, masks.as_deref(), None).unwrap();
        for i in 0..count {
            let (f, d) = (fast.filter(i).unwrap(), dense.filter(i).unwrap());
            assert_eq!(f.mean(), d.mean(), "step {step}, filter {i}: mean");
            assert_eq!(f.cov(), d.cov(), "step {step}, filter {i}: covariance");
            let mask = masks.as_ref().map_or([true; 4], |m| m[i]);
            let yo: [Option<f64>; 4] = std::array::from_fn(|a| mask[a].then_some(ys[i][a]));
            alone[i].update_partial(&sys, &yo).unwrap();
            alone[i].predict(&sys, &[]).unwrap();
            let (m, p) = (f.mean(), f.cov());
            for a in 0..7 {
                let sa = alone[i].cov()[a][a].sqrt();
                assert!(
                    (m[a] - alone[i].mean()[a]).abs() <= ROUNDING * sa,
                    "step {step}, filter {i}: mean {a}"
                );
                for b in 0..7 {
                    let scale = (alone[i].cov()[a][a] * alone[i].cov()[b][b]).sqrt();
                    assert!(
                        (p[a][b] - alone[i].cov()[a][b]).abs() <= ROUNDING * scale,
                        "step {step}, filter {i}"
                    );
                }
            }
        }
    }
}
