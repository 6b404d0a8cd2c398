//! Problem 4: the Kalman filter.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::plot::{Chart, Kind, Series, colors};
use anyhow::Result;
use rand::SeedableRng;
use rand::rngs::StdRng;
use vesta_estimate::Gaussian;
use vesta_kalman::{
    ConstantVelocity, Control, KalmanFilter, LinearSystem, Observation, chi_square_quantile, filter,
    rts_smooth,
};
use vesta_linalg::faer::{Col, Mat, col, mat};

pub(crate) fn run(ctx: &mut Ctx) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Problem 4: the Kalman filter")];
    b.push(para(
        "The system of equations 17–19: $x_{k+1} = A x_k + B u_k + w_k$, $y_k = C x_k + v_k$, with independent \
         $w_k \\sim \\mathcal N(0, \\Sigma_w)$ and $v_k \\sim \\mathcal N(0, \\Sigma_v)$; $\\mu_{k|j}$ and \
         $\\Sigma_{k|j}$ are the mean and covariance of $X_k$ given $y_0, \\dots, y_j$ (equations 20 and 21).",
    ));
    proofs(ctx, &mut b)?;
    moving(ctx, &mut b)?;
    Ok(b)
}

/// Position and velocity along one axis, a force input, position measured.
fn cv1(dt: f64, q: f64, r: f64) -> Result<LinearSystem> {
    Ok(LinearSystem::new(
        mat![[1.0, dt], [0.0, 1.0]].as_ref(),
        Some((mat![[0.5 * dt * dt], [dt]]).as_ref()),
        mat![[1.0, 0.0]].as_ref(),
        (mat![[q * dt * dt * dt / 3.0, q * dt * dt / 2.0], [q * dt * dt / 2.0, q * dt]]).as_ref(),
        mat![[r]].as_ref(),
    )?)
}

fn proofs(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q1. The predicted mean (equation 22)"));
    b.push(para(
        "$X_1 = A X_0 + B u_0 + w_0$, with $u_0$ known. This step assumes what the filter's model assumes (the \
         homework states the weaker uncorrelatedness only in Q2): the process noise $w_0$ is independent of $X_0$ and \
         of the measurement noise $v_0$, hence of $y_0 = C X_0 + v_0$, so that learning $y_0$ says nothing about it: \
         $\\mathbb{E}[w_0 \\mid y_0] = \\mathbb{E}[w_0] = 0$. By linearity of conditional expectation:",
    ));
    b.push(math("\\mu_{1|0} = \\mathbb{E}[X_1 \\mid y_0] = A\\,\\mathbb{E}[X_0 \\mid y_0] + B u_0 + \\mathbb{E}[w_0 \\mid y_0] = A \\mu_{0|0} + B u_0"));
    b.push(heading(3, "Q2. The predicted covariance (equation 25)"));
    b.push(para(
        "Write $e = X_0 - \\mu_{0|0}$ for the error of the estimate at step 0 (the expectations below are unconditional, as the homework \
         writes equations 23 and 24 and its hypothesis; for jointly Gaussian variables they equal the conditional ones \
         given $y_0$, whose covariance does not depend on the value of $y_0$). Subtracting equation 22 from $X_1 = A X_0 + B u_0 + w_0$, the known input \
         cancels:",
    ));
    b.push(math("X_1 - \\mu_{1|0} = A X_0 + B u_0 + w_0 - (A \\mu_{0|0} + B u_0) = A e + w_0"));
    b.push(para("The outer product has four terms, two of them the cross terms between $e$ and $w_0$:"));
    b.push(math("(X_1 - \\mu_{1|0})(X_1 - \\mu_{1|0})^T = (A e + w_0)(A e + w_0)^T = A e e^T A^T + A e\\, w_0^T + w_0 e^T A^T + w_0 w_0^T"));
    b.push(para(
        "Take the expectation term by term; the constant $A$ comes out on either side. The first term gives \
         $A\\,\\mathbb{E}[e e^T]\\,A^T = A \\Sigma_{0|0} A^T$ (equation 23), the last $\\mathbb{E}[w_0 w_0^T] = \\Sigma_w$, and \
         the homework's hypothesis that $X_0$ and $w_k$ are uncorrelated, $\\mathbb{E}[e\\, w_0^T] = \\mathbb{E}[w_0 e^T] = 0$, \
         removes both cross terms:",
    ));
    b.push(math("\\Sigma_{1|0} = A\\,\\mathbb{E}[e e^T]\\,A^T + A\\,\\underbrace{\\mathbb{E}[e\\, w_0^T]}_{0} + \\underbrace{\\mathbb{E}[w_0 e^T]}_{0}\\,A^T + \\mathbb{E}[w_0 w_0^T] = A \\Sigma_{0|0} A^T + \\Sigma_w"));
    b.push(para(
        "Only second moments enter, so uncorrelated is all the proof needs (independence, which the simulation below \
         uses, implies it). The same two steps at any $k$, with the update in between, give the Kalman filter the \
         homework states as equations 26 to 29 and vesta implements (`KalmanFilter::predict` and `update`):",
    ));
    b.push(math("\\mu_{k+1|k} = A \\mu_{k|k} + B u_k \\quad (26), \\qquad \\Sigma_{k+1|k} = A \\Sigma_{k|k} A^T + \\Sigma_w \\quad (27)"));
    b.push(math("\\mu_{k+1|k+1} = \\mu_{k+1|k} + \\Sigma_{k+1|k} C^T (C \\Sigma_{k+1|k} C^T + \\Sigma_v)^{-1} (y_{k+1} - C \\mu_{k+1|k}) \\quad (28)"));
    b.push(math("\\Sigma_{k+1|k+1} = \\Sigma_{k+1|k} - \\Sigma_{k+1|k} C^T (C \\Sigma_{k+1|k} C^T + \\Sigma_v)^{-1} C \\Sigma_{k+1|k} \\quad (29)"));
    b.push(para(
        "The update (28 and 29) is Problem 3's equation 16 applied to $X_{k+1}$ and $y_{k+1}$, whose joint has \
         $\\Sigma_{xy} = \\Sigma_{k+1|k} C^T$ and $\\Sigma_{yy} = C \\Sigma_{k+1|k} C^T + \\Sigma_v$: in vesta the Kalman update \
         calls the same conditioning code, and by default forms the covariance in the Joseph form \
         $(I - K C) \\Sigma_{k+1|k} (I - K C)^T + K \\Sigma_v K^T$, equal to equation 29 in exact arithmetic and positive \
         semi-definite under rounding. (vesta-kalman's tests check the filter against conditioning the stacked joint \
         Gaussian of a whole trajectory.)",
    ));
    // Monte Carlo of 22 and 25
    let sys = cv1(0.5, 0.6, 0.4)?;
    let prior = Gaussian::new(col![0.5, 1.0].as_ref(), mat![[1.0, 0.2], [0.2, 0.5]].as_ref())?;
    let mut kf = KalmanFilter::new(&prior);
    kf.update(&sys, col![0.8].as_ref())?;
    let post = kf.state().to_gaussian()?;
    let u = col![0.3];
    kf.predict(&sys, Some(u.as_ref()))?;
    let noise = Gaussian::new(Col::zeros(2).as_ref(), sys.process_cov().to_owned().as_ref())?;
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x41);
    let n: usize = 200_000;
    let xs = Mat::from_fn(n, 2, |_, _| 0.0);
    let mut xs = xs;
    for s in 0..n {
        let x1 = sys.a() * post.sample(&mut rng) + sys.b() * &u + noise.sample(&mut rng);
        xs[(s, 0)] = x1[0];
        xs[(s, 1)] = x1[1];
    }
    let mean = vesta_linalg::sample_mean(xs.as_ref())?;
    let cov = vesta_linalg::sample_covariance(xs.as_ref())?;
    let p = kf.cov();
    let mut worst = 0.0f64;
    let mut rows = Vec::new();
    for i in 0..2 {
        let se = (p[(i, i)] / n as f64).sqrt();
        worst = worst.max((mean[i] - kf.mean()[i]).abs() / se);
        rows.push(vec![
            format!("$\\mu_{{1|0}}[{i}]$"),
            format!("{:.5}", kf.mean()[i]),
            format!("{:.5} ± {se:.5}", mean[i]),
        ]);
    }
    for (i, j) in [(0, 0), (0, 1), (1, 1)] {
        let se = ((p[(i, i)] * p[(j, j)] + p[(i, j)] * p[(i, j)]) / n as f64).sqrt();
        worst = worst.max((cov[(i, j)] - p[(i, j)]).abs() / se);
        rows.push(vec![
            format!("$\\Sigma_{{1|0}}[{i},{j}]$"),
            format!("{:.5}", p[(i, j)]),
            format!("{:.5} ± {se:.5}", cov[(i, j)]),
        ]);
    }
    b.push(para(format!(
        "Monte Carlo check: the position/velocity system $A = [[1, 0.5], [0, 1]]$, $B = [0.125; 0.5]$, $C = [1, 0]$, \
         $\\Sigma_w = 0.6\\,[[dt^3/3, dt^2/2], [dt^2/2, dt]]$ with $dt = 0.5$, $\\Sigma_v = 0.4$, from the prior \
         $\\mathcal N((0.5, 1), [[1, 0.2], [0.2, 0.5]])$, updated with $y_0 = 0.8$; then $X_0$ drawn {n} times from \
         $\\mathcal N(\\mu_{{0|0}}, \\Sigma_{{0|0}})$ and pushed through $A X_0 + B u_0 + w_0$ with $u_0 = 0.3$:",
    )));
    b.push(Block::Table(
        vec![
            "".into(),
            "equations 22 and 25 (`predict`)".into(),
            "Monte Carlo (± one standard error)".into(),
        ],
        rows,
    ));
    ctx.at_most("P4 Q1/Q2: equations 22 and 25 by Monte Carlo (worst gap in standard errors)", worst, 5.0);
    Ok(())
}

fn moving(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q3. The filter on a moving target"));
    let (dt, q, r) = (0.1, 0.5, 0.3);
    let sys = LinearSystem::constant_velocity(&ConstantVelocity {
        axes: 2,
        dt,
        accel_psd: q,
        meas_var: r * r,
        control: Control::Acceleration,
    })?;
    let steps = 300usize;
    let input = |k: usize| Some(col![0.8 * (0.04 * k as f64).cos(), 0.8 * (0.025 * k as f64).sin()]);
    let prior = Gaussian::new(col![0.0, 0.0, 1.0, 0.0].as_ref(), (Mat::<f64>::identity(4, 4)).as_ref())?;
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x42);
    let sim = sys.simulate(&prior, steps, input, &mut rng)?;
    // some readings missing altogether, a stretch with only x measured
    let observe = |k: usize, y: &Col<f64>| -> Observation {
        if k % 25 == 24 {
            Observation::Missing
        } else if (150..160).contains(&k) {
            Observation::Partial(vec![Some(y[0]), None])
        } else {
            Observation::Full(y.clone())
        }
    };
    let obs: Vec<Observation> = sim.measurements.iter().enumerate().map(|(k, y)| observe(k, y)).collect();
    let run = filter(KalmanFilter::new(&prior), |_| &sys, input, &obs)?;
    let smoothed = rts_smooth(&run, |_| &sys)?;
    // over the steps where both coordinates were read (the raw measurement exists there)
    let full: Vec<usize> = (0..steps).filter(|&k| matches!(obs[k], Observation::Full(_))).collect();
    let rmse = |est: &dyn Fn(usize) -> (f64, f64)| {
        let s: f64 = full
            .iter()
            .map(|&k| (est(k).0 - sim.states[k][0]).powi(2) + (est(k).1 - sim.states[k][1]).powi(2))
            .sum();
        (s / full.len() as f64).sqrt()
    };
    let raw = rmse(&|k| (sim.measurements[k][0], sim.measurements[k][1]));
    let filt = rmse(&|k| (run.filtered[k].mean[0], run.filtered[k].mean[1]));
    let smo = rmse(&|k| (smoothed[k].mean[0], smoothed[k].mean[1]));
    // trajectory
    let path = |f: &dyn Fn(usize) -> (f64, f64)| (0..steps).map(f).collect::<Vec<_>>();
    let chart = Chart {
        equal_aspect: true,
        size: (900, 700),
        ..Chart::new(
            "Moving target: true, measured, filtered and smoothed paths",
            "x position (m)",
            "y position (m)",
        )
    }
    .with(Series::new(
        "measurements",
        colors::MEASURED,
        Kind::Points(path(&|k| (sim.measurements[k][0], sim.measurements[k][1])), 2),
    ))
    // wide and underneath, so that it shows around the estimates drawn on it
    .with(
        Series::new(
            "truth (wide, underneath)",
            colors::TRUTH,
            Kind::Line(path(&|k| (sim.states[k][0], sim.states[k][1]))),
        )
        .width(6),
    )
    .with(Series::new(
        "filtered",
        colors::ESTIMATE,
        Kind::Line(path(&|k| (run.filtered[k].mean[0], run.filtered[k].mean[1]))),
    ))
    .with(Series::new(
        "smoothed (RTS)",
        colors::SMOOTHED,
        Kind::Line(path(&|k| (smoothed[k].mean[0], smoothed[k].mean[1]))),
    ));
    let traj = ctx.chart(&chart, "p4q3_trajectory")?;
    // error with its 2σ band
    let t = |k: usize| k as f64 * dt;
    let band: Vec<(f64, f64, f64)> = (0..steps)
        .map(|k| {
            let s = run.filtered[k].cov[(0, 0)].sqrt();
            (t(k), -2.0 * s, 2.0 * s)
        })
        .collect();
    let chart =
        Chart::new("Error in x position with the filter's ±2σ bounds", "time (s)", "estimate − truth (m)")
            .with(Series::new("filter ±2σ", colors::ESTIMATE, Kind::Band(band)))
            .with(Series::new(
                "filtered error",
                colors::ESTIMATE,
                Kind::Line((0..steps).map(|k| (t(k), run.filtered[k].mean[0] - sim.states[k][0])).collect()),
            ))
            .with(Series::new(
                "smoothed error",
                colors::SMOOTHED,
                Kind::Line((0..steps).map(|k| (t(k), smoothed[k].mean[0] - sim.states[k][0])).collect()),
            ));
    let err = ctx.chart(&chart, "p4q3_error")?;
    let inside2: usize = (0..steps)
        .filter(|&k| {
            (run.filtered[k].mean[0] - sim.states[k][0]).abs() <= 2.0 * run.filtered[k].cov[(0, 0)].sqrt()
        })
        .count();
    // NIS with its chi-square bounds
    let (mut nis_pts, mut nis_pts_1) = (Vec::new(), Vec::new());
    let mut nis_inside = 0;
    let mut nis_count = 0usize;
    let (mut first_1, mut last_1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, inn) in run.innovations.iter().enumerate() {
        if let Some(inn) = inn {
            let d = inn.dim();
            let (lo, hi) = (chi_square_quantile(d, 0.025)?, chi_square_quantile(d, 0.975)?);
            nis_count += 1;
            nis_inside += usize::from((lo..=hi).contains(&inn.nis));
            if d == 2 {
                nis_pts.push((t(k), inn.nis));
            } else {
                nis_pts_1.push((t(k), inn.nis));
                (first_1, last_1) = (first_1.min(t(k)), last_1.max(t(k)));
            }
        }
    }
    let (lo2, hi2) = (chi_square_quantile(2, 0.025)?, chi_square_quantile(2, 0.975)?);
    let (lo1, hi1) = (chi_square_quantile(1, 0.025)?, chi_square_quantile(1, 0.975)?);
    let end = t(steps - 1);
    let mut chart = Chart::new("Normalised innovation squared", "time (s)", "NIS (dimensionless)")
        .with(Series::new("NIS, both coordinates read", colors::ESTIMATE, Kind::Points(nis_pts, 2)))
        .with(Series::new(
            &format!("χ²(2) 2.5 % and 97.5 % quantiles ({lo2:.3}, {hi2:.2})"),
            colors::BOUND,
            Kind::Dashed(vec![(0.0, hi2), (end, hi2)]),
        ))
        // the lower bound, unlabelled: the legend entry above names both
        .with(Series::new("", colors::BOUND, Kind::Dashed(vec![(0.0, lo2), (end, lo2)])))
        .with(Series::new("mean of χ²(2)", colors::TRUTH, Kind::Dashed(vec![(0.0, 2.0), (end, 2.0)])));
    if !nis_pts_1.is_empty() {
        chart = chart
            .with(Series::new("NIS, x only (1-D)", colors::SMOOTHED, Kind::Points(nis_pts_1, 3)))
            .with(Series::new(
                &format!("χ²(1) 97.5 % quantile ({hi1:.2}) while only x is read; its 2.5 % quantile, {lo1:.4}, is on the axis"),
                colors::SMOOTHED,
                Kind::Dashed(vec![(first_1, hi1), (last_1, hi1)]),
            ));
    }
    let nis = ctx.chart(&chart, "p4q3_nis")?;
    // NEES over independent runs
    let runs = 50usize;
    let mut nees = vec![0.0; steps];
    for _ in 0..runs {
        let sim = sys.simulate(&prior, steps, input, &mut rng)?;
        let obs: Vec<Observation> = sim.measurements.iter().enumerate().map(|(k, y)| observe(k, y)).collect();
        let run = filter(KalmanFilter::new(&prior), |_| &sys, input, &obs)?;
        for k in 0..steps {
            nees[k] += run.filtered[k].nees(sim.states[k].as_ref())? / runs as f64;
        }
    }
    let dof = 4 * runs;
    let (lo, hi) =
        (chi_square_quantile(dof, 0.025)? / runs as f64, chi_square_quantile(dof, 0.975)? / runs as f64);
    let nees_inside = nees.iter().filter(|&&v| (lo..=hi).contains(&v)).count();
    let nees_mean = nees.iter().sum::<f64>() / steps as f64;
    let chart = Chart::new(
        &format!("Average NEES over {runs} runs with its 95 % bounds"),
        "time (s)",
        "average NEES",
    )
    .with(Series::new(
        "average NEES",
        colors::ESTIMATE,
        Kind::Line((0..steps).map(|k| (t(k), nees[k])).collect()),
    ))
    .with(Series::new("95 % bounds", colors::BOUND, Kind::Dashed(vec![(0.0, lo), (t(steps - 1), lo)])))
    .with(Series::new("", colors::BOUND, Kind::Dashed(vec![(0.0, hi), (t(steps - 1), hi)])));
    let nees_png = ctx.chart(&chart, "p4q3_nees")?;
    b.push(para(format!(
        "A target moving in the plane with constant velocity between pushes: state $(p_x, p_y, v_x, v_y)$, $dt = {dt}$, \
         a known acceleration input $u_k = 0.8\\,(\\cos(0.04 k), \\sin(0.025 k))$ through $B$, white acceleration noise \
         of spectral density $q = {q}$ (so $\\Sigma_w = q\\,[[dt^3/3, dt^2/2], [dt^2/2, dt]]$ per axis), and the position measured with noise σ = {r}. Every 25th reading is missing (predict only), and \
         for 1 s only the $x$ coordinate is read (the update uses the rows of $C$ and the block of $\\Sigma_v$ that are \
         present). The filter starts from $\\mathcal N((0, 0, 1, 0), I)$, updates with $y_0$, then predicts and updates; \
         the Rauch–Tung–Striebel smoother then runs back over the result. The model, with $I$ the 2x2 identity:"
    )));
    b.push(math(format!(
        "A = \\begin{{bmatrix}} I & {dt}\\, I \\\\ 0 & I \\end{{bmatrix}}, \\qquad \
         B = \\begin{{bmatrix}} {half:.3}\\, I \\\\ {dt}\\, I \\end{{bmatrix}}, \\qquad \
         C = \\begin{{bmatrix}} I & 0 \\end{{bmatrix}}, \\qquad \\Sigma_v = {rr:.2}\\, I",
        half = dt * dt / 2.0,
        rr = r * r
    )));
    // the system vesta built against the matrices written above, entry by entry
    let h = dt * dt / 2.0;
    let want_a = mat![[1.0, 0.0, dt, 0.0], [0.0, 1.0, 0.0, dt], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let want_b = mat![[h, 0.0], [0.0, h], [dt, 0.0], [0.0, dt]];
    let want_c = mat![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
    let gap = |got: vesta_linalg::faer::MatRef<'_, f64>, want: &Mat<f64>| {
        if (got.nrows(), got.ncols()) != (want.nrows(), want.ncols()) {
            return f64::INFINITY;
        }
        (0..want.nrows())
            .flat_map(|i| (0..want.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| (got[(i, j)] - want[(i, j)]).abs())
            .fold(0.0f64, f64::max)
    };
    let model_gap = gap(sys.a(), &want_a).max(gap(sys.b(), &want_b)).max(gap(sys.c(), &want_c));
    ctx.at_most("P4 Q3: the model's A, B, C are the matrices written (max abs difference)", model_gap, 1e-15);
    b.push(Block::Table(
        vec![
            format!("position RMSE against the truth ({} fully measured steps)", full.len()),
            "value".into(),
        ],
        vec![
            vec!["raw measurements".into(), format!("{raw:.4}")],
            vec!["filtered".into(), format!("{filt:.4}")],
            vec!["smoothed".into(), format!("{smo:.4}")],
        ],
    ));
    b.push(figure(&traj, "The paths: truth, measurements (grey), filtered, smoothed"));
    b.push(figure(
        &err,
        format!(
            "The x error stays inside the ±2σ band {:.0} % of the time (about 95 % expected)",
            100.0 * inside2 as f64 / steps as f64
        ),
    ));
    // one per row: side by side their legends would be too small to read
    b.push(figure(&nis, format!("NIS per update: {:.0} % inside the two-sided 95 % χ² bounds of its dimension (2.5 % and 97.5 % quantiles; χ²(2) for both coordinates, χ²(1) while only x is read)", 100.0 * nis_inside as f64 / nis_count as f64)));
    b.push(figure(&nees_png, format!("NEES averaged over {runs} runs: {nees_inside} of {steps} steps inside the 95 % bounds [{lo:.2}, {hi:.2}], mean {nees_mean:.3} (4 expected)")));
    b.push(para(format!(
        "The filter is consistent: its errors are as large as its covariance says (mean NEES {nees_mean:.3} against the \
         state dimension 4), and its innovations as large as their covariance says. The total log-likelihood of the \
         measurements under the model is {:.2}.",
        run.log_likelihood
    )));
    ctx.check("P4 Q3: filtered RMSE below the raw measurements'", raw - filt, "> 0", filt < raw);
    ctx.check("P4 Q3: smoothed RMSE below the filtered", filt - smo, "> 0", smo < filt);
    ctx.at_least("P4 Q3: x error inside ±2σ (fraction of steps)", inside2 as f64 / steps as f64, 0.88);
    ctx.at_least("P4 Q3: NIS inside the 95 % bounds (fraction)", nis_inside as f64 / nis_count as f64, 0.88);
    ctx.at_least(
        "P4 Q3: average NEES inside its 95 % bounds (fraction of steps)",
        nees_inside as f64 / steps as f64,
        0.85,
    );
    ctx.check(
        "P4 Q3: mean NEES vs the state dimension 4",
        nees_mean,
        "within 4 ± 0.4",
        (nees_mean - 4.0).abs() <= 0.4,
    );
    Ok(())
}
