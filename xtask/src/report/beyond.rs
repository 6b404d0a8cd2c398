//! Appendix (beyond the homework): a robot localised by the extended and unscented
//! filters of `vesta_kalman::nonlinear`.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::plot::{Chart, Kind, Series, colors};
use anyhow::Result;
use plotters::style::RGBColor;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use vesta_kalman::SMat;
use vesta_kalman::chi_square_quantile;
use vesta_kalman::nonlinear::{
    FixedEkf, FixedEstimate, FixedUkf, Manifold, MeasurementModel, NonlinearRun, ProcessModel, RangeBearing,
    Real, SigmaPoints, Unicycle, Vector, WeightedPoints, filter, rts_smooth, wrap_angle,
};

const DT: f64 = 0.1;
const STEPS: usize = 400;
const LANDMARKS: [[f64; 2]; 2] = [[-2.0, 3.0], [3.0, -2.0]];
const UKF_COLOR: RGBColor = RGBColor(44, 160, 44);

/// The sensor seen through plain vector arithmetic: what a filter computes when nobody
/// told it the bearings are angles (filterpy without its `residual_z` and `z_mean_fn`).
struct PlainBearings(RangeBearing<2, 4>);

impl MeasurementModel<3, 4> for PlainBearings {
    fn h<S: Real>(&self, x: &[S; 3]) -> [S; 4] {
        self.0.h(x)
    }
    fn noise(&self, x: &[f64; 3]) -> SMat<4, 4> {
        self.0.noise(x)
    }
    fn residual(&self, y: &[f64; 4], p: &[f64; 4]) -> [f64; 4] {
        Vector.difference(y, p)
    }
    fn mean(&self, p: &WeightedPoints<'_, 4>) -> [f64; 4] {
        Vector.mean(p)
    }
}

fn input(k: usize) -> [f64; 2] {
    let k = k as f64;
    [1.0 + 0.3 * (0.03 * k).sin(), 0.45 + 0.25 * (0.011 * k).sin()]
}

/// How much the ellipses are enlarged: a 2σ of a few centimetres would not show.
const ENLARGE: f64 = 10.0;

/// Points of the 2σ ellipse of a position covariance around `(x, y)`, enlarged
/// [`ENLARGE`] times.
fn ellipse(x: f64, y: f64, cov: &SMat<3, 3>) -> Vec<(f64, f64)> {
    let (a, b, c) = (cov[0][0], cov[0][1], cov[1][1]);
    // eigenvalues of [[a, b], [b, c]] and the angle of the first axis
    let mid = 0.5 * (a + c);
    let rad = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = ((mid + rad).max(0.0), (mid - rad).max(0.0));
    let phi = 0.5 * (2.0 * b).atan2(a - c);
    let (s, co) = phi.sin_cos();
    (0..=48)
        .map(|i| {
            let t = f64::from(i) / 48.0 * std::f64::consts::TAU;
            let (u, v) = (ENLARGE * 2.0 * l1.sqrt() * t.cos(), ENLARGE * 2.0 * l2.sqrt() * t.sin());
            (x + co * u - s * v, y + s * u + co * v)
        })
        .collect()
}

/// The true states (the first drawn from the prior around `start`) and the
/// measurements of each, bearings wrapped as a sensor reports them.
fn simulate(
    rng: &mut StdRng,
    motion: &Unicycle,
    sensor: &RangeBearing<2, 4>,
    start: [f64; 3],
) -> (Vec<[f64; 3]>, Vec<[Option<f64>; 4]>) {
    let mut gauss = || -> f64 { StandardNormal.sample(rng) };
    let mut x = [start[0] + 0.1 * gauss(), start[1] + 0.1 * gauss(), start[2] + 0.005f64.sqrt() * gauss()];
    let mut states = Vec::with_capacity(STEPS);
    let mut obs = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        states.push(x);
        let mut z = sensor.h(&x);
        for (i, v) in z.iter_mut().enumerate() {
            *v += if i % 2 == 0 { 0.1 } else { 1e-3f64.sqrt() } * gauss();
        }
        z[1] = wrap_angle(z[1]);
        z[3] = wrap_angle(z[3]);
        obs.push(z.map(Some));
        x = motion.f(&x, &input(k), DT);
        for (v, q) in x.iter_mut().zip(motion.noise_density) {
            *v += (q * DT).sqrt() * gauss();
        }
        x[2] = wrap_angle(x[2]);
    }
    (states, obs)
}

/// `(x ⊖ μ)ᵀ Σ⁻¹ (x ⊖ μ)` for each step of a run against its true states.
fn nees_of(est: &[FixedEstimate<3>], states: &[[f64; 3]]) -> Result<Vec<f64>> {
    est.iter()
        .zip(states)
        .map(|(e, x)| {
            let d = Unicycle::POSE.difference(x, &e.mean);
            let cov = vesta_kalman::faer::Mat::from_fn(3, 3, |i, j| e.cov[i][j]);
            let chol = vesta_kalman::Cholesky::new(cov.as_ref())?;
            Ok(chol.inv_quad_form(vesta_kalman::faer::Col::from_fn(3, |i| d[i]).as_ref())?)
        })
        .collect()
}

pub(crate) fn run(ctx: &mut Ctx) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Appendix (beyond the homework): a robot localised by nonlinear filters")];
    b.push(para(
        "The homework stops at the linear filter. A ground robot's motion and its sensors are not linear: this \
         appendix runs `vesta_kalman::nonlinear`'s extended (EKF) and unscented (UKF) filters on a unicycle robot \
         measuring range and bearing to two landmarks at known places. It is not part of the homework's answers.",
    ));
    let motion = Unicycle { noise_density: [1e-3, 1e-3, 2e-4] };
    let sensor = RangeBearing::<2, 4>::new(LANDMARKS, 0.01, 1e-3)?;
    b.push(para(
        "State $(x, y, \\theta)$, input $(v, \\omega)$ (speed and turn rate), one Euler step of $dt$ per step, and for each \
         landmark $p_l$ a range and a bearing relative to the heading:",
    ));
    b.push(math(
        "x_{k+1} = x_k + v_k\\,dt\\cos\\theta_k, \\quad y_{k+1} = y_k + v_k\\,dt \\sin\\theta_k, \\quad \\theta_{k+1} = \\theta_k + \\omega_k\\,dt, \\qquad r_l = |p_l - (x, y)|, \\quad \\varphi_l = \\mathrm{atan2}(p_{l,y} - y, p_{l,x} - x) - \\theta",
    ));
    b.push(para(format!(
        "with white process noise $Q = \\mathrm{{diag}}(10^{{-3}}, 10^{{-3}}, 2\\cdot 10^{{-4}})\\,dt$ and measurement noise variances \
         0.01 m² (range) and $10^{{-3}}$ rad² (bearing), $dt = {DT}$, {STEPS} steps. The EKF linearises both models at \
         the estimate, with Jacobians by automatic differentiation (dual numbers); the UKF carries Merwe's scaled \
         sigma points ($\\alpha = 0.5$, $\\beta = 2$, $\\kappa = 0$) through them. The heading and the bearings are \
         angles: their differences are wrapped to $(-\\pi, \\pi]$ and their averages are circular means, so the robot can \
         turn through $\\pm\\pi$, which it does several times here."
    )));
    // the truth and the measurements
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0xA1);
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let start = [0.0, 0.0, 2.5];
    let (states, obs) = simulate(&mut rng, &motion, &sensor, start);
    let crossings = states.windows(2).filter(|w| (w[0][2] - w[1][2]).abs() > std::f64::consts::PI).count();
    let pose = Unicycle::POSE;
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let ekf = filter(FixedEkf::new(start, p0)?.with_space(pose), &motion, &sensor, input, DT, &obs)?;
    let ukf = filter(FixedUkf::new(start, p0, points)?.with_space(pose), &motion, &sensor, input, DT, &obs)?;
    let ekf_s = rts_smooth(&ekf, &pose)?;
    let ukf_s = rts_smooth(&ukf, &pose)?;
    // the same EKF told nothing about angles: it fails at the first crossing or soon after
    let naive = filter(FixedEkf::new(start, p0)?, &motion, &PlainBearings(sensor), input, DT, &obs);

    let pos_rmse = |est: &[FixedEstimate<3>]| {
        let s: f64 = est
            .iter()
            .zip(&states)
            .map(|(e, x)| (e.mean[0] - x[0]).powi(2) + (e.mean[1] - x[1]).powi(2))
            .sum();
        (s / STEPS as f64).sqrt()
    };
    let heading_err = |e: &FixedEstimate<3>, x: &[f64; 3]| pose.difference(&e.mean, x)[2];
    let head_rmse = |est: &[FixedEstimate<3>]| {
        (est.iter().zip(&states).map(|(e, x)| heading_err(e, x).powi(2)).sum::<f64>() / STEPS as f64).sqrt()
    };
    // consistency over independent runs: the average NEES of each step
    let runs = 50usize;
    let (mut nees_e, mut nees_u) = (vec![0.0; STEPS], vec![0.0; STEPS]);
    for _ in 0..runs {
        let (st, ob) = simulate(&mut rng, &motion, &sensor, start);
        let e = filter(FixedEkf::new(start, p0)?.with_space(pose), &motion, &sensor, input, DT, &ob)?;
        let u = filter(FixedUkf::new(start, p0, points)?.with_space(pose), &motion, &sensor, input, DT, &ob)?;
        for (k, (a, b)) in nees_of(&e.filtered, &st)?.into_iter().zip(nees_of(&u.filtered, &st)?).enumerate()
        {
            nees_e[k] += a / runs as f64;
            nees_u[k] += b / runs as f64;
        }
    }
    let (lo, hi) = (
        chi_square_quantile(3 * runs, 0.025)? / runs as f64,
        chi_square_quantile(3 * runs, 0.975)? / runs as f64,
    );
    let inside_nees = |v: &[f64]| v.iter().filter(|x| (lo..=hi).contains(*x)).count() as f64 / STEPS as f64;
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / STEPS as f64;
    let (mean_e, mean_u) = (mean_of(&nees_e), mean_of(&nees_u));
    let (naive_text, naive_worst) = match &naive {
        Ok(run) => {
            let worst = run
                .filtered
                .iter()
                .zip(&states)
                .map(|(e, x)| wrap_angle(e.mean[2] - x[2]).abs())
                .fold(0.0f64, f64::max);
            let text = if worst > 1.0 {
                format!(
                    "diverges (its heading error reaches {worst:.2} rad; π, half a turn, is the most a wrapped \
                     angle can be off)"
                )
            } else {
                format!("keeps its heading here, largest error {worst:.2} rad")
            };
            (text, worst)
        }
        Err(e) => (format!("stops with an error ({e})"), f64::INFINITY),
    };

    // the paths with 2σ ellipses
    let path = |est: &[FixedEstimate<3>]| est.iter().map(|e| (e.mean[0], e.mean[1])).collect::<Vec<_>>();
    let mut chart = Chart {
        equal_aspect: true,
        size: (900, 760),
        ..Chart::new(
            "Robot localisation: true path, EKF and UKF; 2σ ellipses every 50 steps, drawn 10× enlarged",
            "x (m)",
            "y (m)",
        )
    }
    .with(
        Series::new(
            "truth (wide, underneath)",
            colors::TRUTH,
            Kind::Line(states.iter().map(|x| (x[0], x[1])).collect()),
        )
        .width(6),
    )
    .with(Series::new("EKF", colors::ESTIMATE, Kind::Line(path(&ekf.filtered))))
    .with(Series::new("UKF", UKF_COLOR, Kind::Dashed(path(&ukf.filtered))))
    .with(Series::new(
        "landmarks",
        colors::SMOOTHED,
        Kind::Points(LANDMARKS.iter().map(|p| (p[0], p[1])).collect(), 8),
    ));
    if let Ok(run) = &naive {
        chart = chart.with(Series::new(
            "EKF without angle handling",
            colors::BOUND,
            Kind::Line(path(&run.filtered)),
        ));
    }
    for k in (0..STEPS).step_by(50) {
        let (e, u) = (&ekf.filtered[k], &ukf.filtered[k]);
        let label = if k == 0 { "EKF 2σ (10×)" } else { "" };
        chart = chart.with(
            Series::new(label, colors::ESTIMATE, Kind::Line(ellipse(e.mean[0], e.mean[1], &e.cov))).width(1),
        );
        let label = if k == 0 { "UKF 2σ (10×)" } else { "" };
        chart = chart.with(
            Series::new(label, UKF_COLOR, Kind::Dashed(ellipse(u.mean[0], u.mean[1], &u.cov))).width(1),
        );
    }
    let traj = ctx.chart(&chart, "appendix_robot_paths")?;
    // heading errors with the EKF's 2σ band
    let t = |k: usize| k as f64 * DT;
    let band = (0..STEPS)
        .map(|k| {
            let s = ekf.filtered[k].cov[2][2].sqrt();
            (t(k), -2.0 * s, 2.0 * s)
        })
        .collect();
    let errs = |run: &NonlinearRun<3, 4>| {
        run.filtered
            .iter()
            .zip(&states)
            .enumerate()
            .map(|(k, (e, x))| (t(k), heading_err(e, x)))
            .collect::<Vec<_>>()
    };
    let mut chart =
        Chart::new("Heading error (wrapped) with the EKF's ±2σ band", "time (s)", "estimate − truth (rad)")
            .with(Series::new("EKF ±2σ", colors::ESTIMATE, Kind::Band(band)))
            .with(Series::new("EKF", colors::ESTIMATE, Kind::Line(errs(&ekf))))
            .with(Series::new("UKF", UKF_COLOR, Kind::Dashed(errs(&ukf))));
    let truth_cross: Vec<(f64, f64)> = states
        .windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0][2] - w[1][2]).abs() > std::f64::consts::PI)
        .map(|(k, _)| (t(k + 1), 0.0))
        .collect();
    chart =
        chart.with(Series::new("true heading crosses ±π", colors::SMOOTHED, Kind::Points(truth_cross, 5)));
    let head = ctx.chart(&chart, "appendix_robot_heading")?;

    let inside = |run: &NonlinearRun<3, 4>| {
        run.filtered
            .iter()
            .zip(&states)
            .filter(|(e, x)| heading_err(e, x).abs() <= 2.0 * e.cov[2][2].sqrt())
            .count() as f64
            / STEPS as f64
    };
    b.push(Block::Table(
        vec![
            "filter".into(),
            "position RMSE (m)".into(),
            "heading RMSE (rad)".into(),
            format!("mean over steps of the average NEES of {runs} runs (3 expected)"),
        ],
        vec![
            vec![
                "EKF".into(),
                format!("{:.4}", pos_rmse(&ekf.filtered)),
                format!("{:.4}", head_rmse(&ekf.filtered)),
                format!("{mean_e:.3}"),
            ],
            vec![
                "UKF".into(),
                format!("{:.4}", pos_rmse(&ukf.filtered)),
                format!("{:.4}", head_rmse(&ukf.filtered)),
                format!("{mean_u:.3}"),
            ],
            vec![
                "EKF + RTS smoother".into(),
                format!("{:.4}", pos_rmse(&ekf_s)),
                format!("{:.4}", head_rmse(&ekf_s)),
                "".into(),
            ],
            vec![
                "UKF + unscented RTS smoother".into(),
                format!("{:.4}", pos_rmse(&ukf_s)),
                format!("{:.4}", head_rmse(&ukf_s)),
                "".into(),
            ],
        ],
    ));
    b.push(figure(
        &traj,
        format!(
            "The true path, both filters' estimates{}; the true heading crossed ±π {crossings} times",
            if naive.is_ok() { " and, in orange, the same EKF without angle handling" } else { "" }
        ),
    ));
    b.push(figure(
        &head,
        format!(
            "Heading errors: {:.0} % (EKF) and {:.0} % (UKF) of the steps inside ±2σ (about 95 % expected)",
            100.0 * inside(&ekf),
            100.0 * inside(&ukf)
        ),
    ));
    let chart = Chart::new(
        &format!("Average NEES over {runs} runs with its 95 % bounds"),
        "time (s)",
        "average NEES",
    )
    .with(Series::new("EKF", colors::ESTIMATE, Kind::Line((0..STEPS).map(|k| (t(k), nees_e[k])).collect())))
    .with(Series::new("UKF", UKF_COLOR, Kind::Dashed((0..STEPS).map(|k| (t(k), nees_u[k])).collect())))
    .with(Series::new("95 % bounds", colors::BOUND, Kind::Dashed(vec![(0.0, lo), (t(STEPS - 1), lo)])))
    .with(Series::new("", colors::BOUND, Kind::Dashed(vec![(0.0, hi), (t(STEPS - 1), hi)])));
    let nees_png = ctx.chart(&chart, "appendix_robot_nees")?;
    b.push(figure(
        &nees_png,
        format!(
            "NEES averaged over {runs} independent runs: {:.0} % (EKF) and {:.0} % (UKF) of the steps inside the 95 % \
             bounds [{lo:.2}, {hi:.2}] of χ²(3·{runs})/{runs}",
            100.0 * inside_nees(&nees_e),
            100.0 * inside_nees(&nees_u)
        ),
    ));
    b.push(para(format!(
        "Both filters are consistent: over {runs} independent runs their errors are as large as their covariances say \
         (the average NEES, {mean_e:.3} for the EKF and {mean_u:.3} for the UKF over the steps, against the state \
         dimension 3). The smoothers, run back over each filter's result with the cross-covariances the predictions \
         stored, cut the position error further. The same EKF given plain differences and averages of the bearings (as \
         a filter does when it is not told they are angles) {naive_text}: a bearing measured at −179° against 179° \
         predicted is then a 358° innovation."
    )));
    ctx.at_most("Appendix: EKF position RMSE (m)", pos_rmse(&ekf.filtered), 0.15);
    ctx.at_most("Appendix: UKF position RMSE (m)", pos_rmse(&ukf.filtered), 0.15);
    ctx.at_least(
        "Appendix: EKF average NEES inside its 95 % bounds (fraction of steps)",
        inside_nees(&nees_e),
        0.85,
    );
    ctx.at_least(
        "Appendix: UKF average NEES inside its 95 % bounds (fraction of steps)",
        inside_nees(&nees_u),
        0.85,
    );
    for (name, m) in [("EKF", mean_e), ("UKF", mean_u)] {
        ctx.check(
            &format!("Appendix: {name} mean NEES vs the state dimension 3"),
            m,
            "within 3 ± 0.3",
            (m - 3.0).abs() <= 0.3,
        );
    }
    ctx.check(
        "Appendix: smoothed position RMSE below the filtered (EKF)",
        pos_rmse(&ekf.filtered) - pos_rmse(&ekf_s),
        "> 0",
        pos_rmse(&ekf_s) < pos_rmse(&ekf.filtered),
    );
    ctx.check(
        "Appendix: smoothed position RMSE below the filtered (UKF)",
        pos_rmse(&ukf.filtered) - pos_rmse(&ukf_s),
        "> 0",
        pos_rmse(&ukf_s) < pos_rmse(&ukf.filtered),
    );
    ctx.at_least("Appendix: true heading crossings of ±π", crossings as f64, 2.0);
    ctx.at_least("Appendix: largest heading error without angle handling (rad)", naive_worst, 1.0);
    Ok(b)
}
