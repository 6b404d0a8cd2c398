//! Problem 3: least-squares state estimation and the stationary car.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::plot::{Chart, Kind, Series, colors};
use anyhow::Result;
use rand::SeedableRng;
use rand::rngs::StdRng;
use vesta_estimate::{Gaussian, JointGaussian, stationary_car};
use vesta_linalg::faer::{Col, Mat, col, mat};

pub(crate) fn run(ctx: &mut Ctx) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Problem 3: least-squares state estimation")];
    proofs(ctx, &mut b)?;
    car(ctx, &mut b)?;
    Ok(b)
}

fn proofs(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q1. Expanding the conditional squared error (equation 13)"));
    b.push(para(
        "Let $z$ be a deterministic vector. **Step 1**, inside the expectation: the squared norm is an inner product, \
         and multiplying it out gives four terms, of which the two cross terms are equal, because each is a scalar and \
         a scalar is its own transpose ($X^T z = (X^T z)^T = z^T X$):",
    ));
    b.push(math(
        "\\|X - z\\|^2 = (X - z)^T (X - z) = X^T X - X^T z - z^T X + z^T z = X^T X - 2 z^T X + z^T z",
    ));
    b.push(para(
        "**Step 2**, linearity: the conditional expectation given $Y = y$ of a sum is the sum of the conditional \
         expectations, and a constant factor comes out of it:",
    ));
    b.push(math("\\mathbb{E}[\\|X - z\\|^2 \\mid Y = y] = \\mathbb{E}[X^T X \\mid Y = y] - 2\\, \\mathbb{E}[z^T X \\mid Y = y] + \\mathbb{E}[z^T z \\mid Y = y]"));
    b.push(para(
        "**Step 3**, the deterministic parts: $z^T X = \\sum_i z_i X_i$ with constant $z_i$, so \
         $\\mathbb{E}[z^T X \\mid Y = y] = \\sum_i z_i\\, \\mathbb{E}[X_i \\mid Y = y] = z^T\\, \\mathbb{E}[X \\mid Y = y]$; \
         and $z^T z$ is a number that does not depend on $X$, so its conditional expectation is itself. Substituting \
         both gives equation 13:",
    ));
    b.push(math("\\mathbb{E}[\\|X - z\\|^2 \\mid Y = y] = \\mathbb{E}[X^T X \\mid Y = y] - 2 z^T \\mathbb{E}[X \\mid Y = y] + z^T z"));
    b.push(heading(3, "Q2. The minimiser is the conditional mean (equation 15)"));
    b.push(para(
        "Write $\\mu = \\mathbb{E}[X \\mid Y = y]$. The right side of equation 13 is a quadratic in $z$ whose gradient \
         is $-2\\mu + 2z$; it vanishes only at $z = \\mu$, and the Hessian $2I$ is positive definite, so that is the \
         minimum. Completing the square shows the same without calculus, and gives the minimum's value:",
    ));
    b.push(math("\\mathbb{E}[\\|X - z\\|^2 \\mid Y = y] = \\underbrace{\\mathbb{E}[X^T X \\mid Y = y] - \\mu^T \\mu}_{\\operatorname{tr} \\operatorname{Cov}[X \\mid Y = y]} + \\|z - \\mu\\|^2 \\ \\ge\\ \\operatorname{tr} \\operatorname{Cov}[X \\mid Y = y]"));
    // Monte Carlo: a 2-D car, three measurements; sample X from its conditional law
    let prior = Gaussian::new(col![1.0, -2.0].as_ref(), mat![[9.0, 1.5], [1.5, 4.0]].as_ref())?;
    let h = Mat::from_fn(6, 2, |i, j| if i % 2 == j { 1.0 } else { 0.0 });
    let r = Mat::from_fn(6, 6, |i, j| {
        if i == j {
            2.0
        } else if i / 2 == j / 2 {
            0.5
        } else {
            0.0
        }
    });
    let y = col![2.1, -1.0, 1.4, -2.5, 2.6, -1.7];
    let readings = (0..3).map(|i| format!("({}, {})", y[2 * i], y[2 * i + 1])).collect::<Vec<_>>().join(", ");
    let post = JointGaussian::from_linear(&prior, h.as_ref(), r.as_ref())?.condition(y.as_ref())?;
    let mu = post.mean().to_owned();
    let tr = post.cov()[(0, 0)] + post.cov()[(1, 1)];
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x31);
    let n: usize = 200_000;
    let samples: Vec<Col<f64>> = (0..n).map(|_| post.sample(&mut rng)).collect();
    let mc = |z: &Col<f64>| -> (f64, f64) {
        let vals: Vec<f64> = samples.iter().map(|x| (x - z).squared_norm_l2()).collect();
        let m = vals.iter().sum::<f64>() / n as f64;
        let var = vals.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1) as f64;
        (m, (var / n as f64).sqrt())
    };
    let exx = tr + mu.squared_norm_l2();
    let mut rows = Vec::new();
    let mut worst = 0.0f64;
    for z in [col![0.0, 0.0], col![3.0, 1.0], mu.clone(), col![-2.0, -4.0]] {
        let rhs = exx - 2.0 * (z[0] * mu[0] + z[1] * mu[1]) + z.squared_norm_l2();
        let (m, se) = mc(&z);
        worst = worst.max((m - rhs).abs() / se);
        rows.push(vec![
            format!("({:.3}, {:.3})", z[0], z[1]),
            format!("{m:.4} ± {se:.4}"),
            format!("{rhs:.4}"),
        ]);
    }
    b.push(para(format!(
        "Monte Carlo check. A 2-D car with prior $\\mathcal N((1, -2), [[9, 1.5], [1.5, 4]])$ measured three times \
         (noise variance 2 in each coordinate and covariance 0.5 between the two coordinates of a reading, a \
         correlation of 0.25), reading $y = {readings}$, has the conditional law \
         $\\mathcal N(\\mu, \\Sigma)$ with $\\mu = ({:.4}, {:.4})$ and $\\operatorname{{tr}} \\Sigma = {tr:.4}$ (vesta-estimate, \
         equation 16). From {n} draws of $X$ given $Y = y$, the left side of equation 13 (with one standard error) against \
         its right side:",
        mu[0], mu[1]
    )));
    b.push(Block::Table(
        vec!["$z$".into(), "Monte Carlo $\\mathbb{E}[\\|X - z\\|^2 \\mid y]$".into(), "equation 13".into()],
        rows,
    ));
    ctx.check("P3 Q1: equation 13 by Monte Carlo (worst gap in standard errors)", worst, "≤ 4", worst <= 4.0);
    // equation 15: scan z on a grid around μ. Over the samples the Monte Carlo error is
    // m₂ − 2 zᵀx̄ + zᵀz exactly (the sample average of the expansion), so the scan uses the
    // sample moments rather than 200,000 terms per grid point
    let xbar = Col::from_fn(2, |c| samples.iter().map(|x| x[c]).sum::<f64>() / n as f64);
    let m2 = samples.iter().map(|x| x.squared_norm_l2()).sum::<f64>() / n as f64;
    // the grid is laid out from a round point near the samples' range, not from μ, so
    // that where its minimum falls is a finding, not the construction
    let step = 0.05;
    let (g0, g1) = (mu[0].round(), mu[1].round());
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for i in -60..=60 {
        for j in -60..=60 {
            let (z0, z1) = (g0 + f64::from(i) * step, g1 + f64::from(j) * step);
            let m = m2 - 2.0 * (z0 * xbar[0] + z1 * xbar[1]) + z0 * z0 + z1 * z1;
            if m < best.0 {
                best = (m, z0, z1);
            }
        }
    }
    let dist = ((best.1 - mu[0]).powi(2) + (best.2 - mu[1]).powi(2)).sqrt();
    b.push(para(format!(
        "Scanning $z$ over a grid of step {step} centred on the round point $({g0}, {g1})$ ($\\pm 3$ in each coordinate), \
         the Monte Carlo error is smallest at $({:.3}, {:.3})$, {dist:.3} from $\\mu$ (the nearest grid point to $\\mu$ \
         is at most {:.3} away), where it is {:.4}: the trace of the conditional covariance, {tr:.4}, as the completed \
         square says.",
        best.1,
        best.2,
        step * std::f64::consts::FRAC_1_SQRT_2,
        best.0
    )));
    ctx.check(
        "P3 Q2: grid minimiser of the Monte Carlo error vs E[X|y] (distance)",
        dist,
        "≤ one grid step (0.05)",
        dist <= step,
    );
    ctx.at_most("P3 Q2: the minimum vs tr Cov[X|y] (relative)", (best.0 - tr).abs() / tr, 0.01);
    Ok(())
}

fn car(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q3. The stationary car, measurement after measurement"));
    b.push(para(
        "The car's position $X \\in \\mathbb{R}^2$ has the prior $\\mathcal N(\\mu_0, \\Sigma_0)$ and each reading is \
         $y_i = H X + v_i$ with $H = I$ and independent $v_i \\sim \\mathcal N(0, R)$. Stacking the first $k$ readings, \
         $\\mathbf y = \\mathbf H X + \\mathbf v$ with $\\mathbf H = [I; I; \\ldots; I]$ ($2k \\times 2$) and \
         $\\mathbf R = \\operatorname{diag}(R, \\ldots, R)$, so $(X, \\mathbf y)$ is jointly Gaussian with the blocks below, and \
         equation 16 gives the estimate:",
    ));
    b.push(math(
        "\\Sigma_{xy} = \\Sigma_0 \\mathbf H^T = \\begin{bmatrix} \\Sigma_0 & \\Sigma_0 & \\cdots & \\Sigma_0 \\end{bmatrix}, \\qquad \\Sigma_{yy} = \\mathbf H \\Sigma_0 \\mathbf H^T + \\mathbf R = \\begin{bmatrix} \\Sigma_0 + R & \\Sigma_0 & \\cdots & \\Sigma_0 \\\\ \\Sigma_0 & \\Sigma_0 + R & \\cdots & \\Sigma_0 \\\\ \\vdots & & \\ddots & \\vdots \\\\ \\Sigma_0 & \\Sigma_0 & \\cdots & \\Sigma_0 + R \\end{bmatrix}",
    ));
    b.push(math(
        "\\mathbb{E}[X \\mid \\mathbf y] = \\mu_0 + \\Sigma_{xy} \\Sigma_{yy}^{-1} (\\mathbf y - \\mathbf H \\mu_0), \\qquad \\operatorname{Cov}[X \\mid \\mathbf y] = \\Sigma_0 - \\Sigma_{xy} \\Sigma_{yy}^{-1} \\Sigma_{xy}^T",
    ));
    b.push(para(
        "This dense route factorises the $2k \\times 2k$ matrix $\\Sigma_{yy}$. The matrix inversion lemma turns the \
         same two formulas into the information form, which only ever handles $2 \\times 2$ matrices and so can take \
         the readings one at a time:",
    ));
    b.push(math(
        "\\operatorname{Cov}[X \\mid \\mathbf y] = \\left(\\Sigma_0^{-1} + \\sum_{i=1}^k H^T R^{-1} H\\right)^{-1} = \\left(\\Sigma_0^{-1} + k R^{-1}\\right)^{-1}, \\qquad \\mathbb{E}[X \\mid \\mathbf y] = \\operatorname{Cov}[X \\mid \\mathbf y] \\left(\\Sigma_0^{-1} \\mu_0 + R^{-1} \\sum_{i=1}^k y_i\\right)",
    ));
    let prior = Gaussian::new(col![0.0, 0.0].as_ref(), mat![[25.0, 0.0], [0.0, 25.0]].as_ref())?;
    let r = mat![[4.0, 1.0], [1.0, 2.0]];
    let h = Mat::<f64>::identity(2, 2);
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x32);
    let truth = prior.sample(&mut rng);
    let noise = Gaussian::new(col![0.0, 0.0].as_ref(), r.as_ref())?;
    let k = 60;
    let ys: Vec<Col<f64>> = (0..k).map(|_| &truth + noise.sample(&mut rng)).collect();
    let posts = stationary_car(&prior, h.as_ref(), r.as_ref(), &ys)?;
    // closed form of the covariance, and the dense route on all k at once
    let rinv = vesta_linalg::Cholesky::new(r.as_ref())?.solve(Mat::<f64>::identity(2, 2).as_ref())?;
    let p0inv = Mat::<f64>::identity(2, 2) * (1.0 / 25.0);
    let closed = vesta_linalg::Cholesky::new((&p0inv + &rinv * k as f64).as_ref())?
        .solve(Mat::<f64>::identity(2, 2).as_ref())?;
    let last = &posts[k - 1];
    let cov_gap = (last.cov() - &closed).norm_max();
    // equation 16 on the first j readings stacked: H = [I; …; I], R block-diagonal, so
    // Σxy = Σ₀Hᵀ and Σyy = HΣ₀Hᵀ + R, conditioned by the dense route (JointGaussian)
    let dense_after = |j: usize| -> Result<Gaussian> {
        let hs = Mat::from_fn(2 * j, 2, |i, c| if i % 2 == c { 1.0 } else { 0.0 });
        let rs = Mat::from_fn(2 * j, 2 * j, |a, c| if a / 2 == c / 2 { r[(a % 2, c % 2)] } else { 0.0 });
        let stacked = Col::from_fn(2 * j, |i| ys[i / 2][i % 2]);
        let joint = JointGaussian::from_linear(&prior, hs.as_ref(), rs.as_ref())?;
        Ok(joint.condition(stacked.as_ref())?)
    };
    let mut route_gap = 0.0f64;
    let mut route_rows = Vec::new();
    for j in [1usize, 2, 5, 20, k] {
        let (d, p) = (dense_after(j)?, &posts[j - 1]);
        let gap = (d.mean() - p.mean()).norm_max().max((d.cov() - p.cov()).norm_max());
        route_gap = route_gap.max(gap);
        route_rows.push(vec![
            format!("{j}"),
            format!("({:.4}, {:.4})", d.mean()[0], d.mean()[1]),
            format!("({:.4}, {:.4})", p.mean()[0], p.mean()[1]),
            format!("{:.4}, {:.4}, {:.4}", d.cov()[(0, 0)], d.cov()[(0, 1)], d.cov()[(1, 1)]),
            format!("{:.4}, {:.4}, {:.4}", p.cov()[(0, 0)], p.cov()[(0, 1)], p.cov()[(1, 1)]),
            format!("{gap:.1e}"),
        ]);
    }
    ctx.at_most("P3 Q3: covariance after k measurements vs (Σ₀⁻¹ + k R⁻¹)⁻¹", cov_gap, 1e-12);
    ctx.at_most("P3 Q3: information route vs dense conditioning (equation 16), k = 1 to 60", route_gap, 1e-9);
    let mut worst_z = 0.0f64;
    let mut figures = Vec::new();
    for (c, coord) in ["x", "y"].iter().enumerate() {
        let est: Vec<(f64, f64)> =
            posts.iter().enumerate().map(|(i, p)| ((i + 1) as f64, p.mean()[c])).collect();
        let band: Vec<(f64, f64, f64)> = posts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = p.cov()[(c, c)].sqrt();
                ((i + 1) as f64, p.mean()[c] - 2.0 * s, p.mean()[c] + 2.0 * s)
            })
            .collect();
        let meas: Vec<(f64, f64)> = ys.iter().enumerate().map(|(i, y)| ((i + 1) as f64, y[c])).collect();
        let chart = Chart::new(
            &format!("Stationary car: estimate of its {coord} position"),
            "measurements k",
            &format!("{coord} position (m)"),
        )
        .with(Series::new("±2σ band", colors::ESTIMATE, Kind::Band(band)))
        .with(Series::new("measurements", colors::MEASURED, Kind::Points(meas, 3)))
        .with(Series::new(
            "true position",
            colors::TRUTH,
            Kind::Dashed(vec![(1.0, truth[c]), (k as f64, truth[c])]),
        ))
        .with(Series::new("E[X | y₁, …, yₖ]", colors::ESTIMATE, Kind::Line(est)));
        let stem = if c == 0 { "p3q3_car_estimate".to_string() } else { "p3q3_car_estimate_y".to_string() };
        let name = ctx.chart(&chart, &stem)?;
        // shown after the paragraph that says what they show
        figures.push(figure(
            &name,
            format!("The {coord} coordinate: estimate, ±2σ band, measurements and the truth"),
        ));
        worst_z = worst_z.max((last.mean()[c] - truth[c]).abs() / last.cov()[(c, c)].sqrt());
    }
    b.push(para(format!(
        "The car stands at $({:.3}, {:.3})$, drawn from its prior $\\mathcal N(0, 25 I)$; the sensor's noise has \
         covariance $R = [[4, 1], [1, 2]]$. After each reading vesta-estimate's information form gives \
         $\\mathbb E[X \\mid y_1, \\dots, y_k]$ and its covariance $(\\Sigma_0^{{-1}} + k R^{{-1}})^{{-1}}$, which shrinks like \
         $R / k$: the standard deviation of the $x$ estimate falls from {:.3} after one reading to {:.3} after {k}. \
         The final estimate is $({:.3}, {:.3})$, {worst_z:.2} standard deviations from the truth at worst; the dense \
         route (equation 16 on all {} stacked values at once) agrees to {route_gap:.1e}.",
        truth[0],
        truth[1],
        posts[0].cov()[(0, 0)].sqrt(),
        last.cov()[(0, 0)].sqrt(),
        last.mean()[0],
        last.mean()[1],
        2 * k
    )));
    b.append(&mut figures);
    b.push(para(
        "The two routes side by side, on the first $k$ readings: equation 16 by `JointGaussian::condition` on the \
         stacked vector, and the information form (`stationary_car`, one reading at a time); covariance entries \
         $(\\Sigma_{11}, \\Sigma_{12}, \\Sigma_{22})$.",
    ));
    b.push(Block::Table(
        vec![
            "$k$".into(),
            "mean, equation 16".into(),
            "mean, information form".into(),
            "covariance, equation 16".into(),
            "covariance, information form".into(),
            "largest difference".into(),
        ],
        route_rows,
    ));
    ctx.at_most("P3 Q3: final estimate within 3σ of the truth (worst coordinate, in σ)", worst_z, 3.0);
    Ok(())
}
