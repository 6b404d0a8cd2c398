//! Problem 2: RANSAC.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::p1::Photo;
use super::plot::{Chart, Kind, Series, colors};
use anyhow::Result;
use glam::DVec2;
use image::{Rgb, RgbImage};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use vesta_conv::Border;
use vesta_features::{EdgeThreshold, edge_points, gradient_magnitude};
use vesta_ransac::{
    Line2, LineEstimator, Model, RansacParams, TrialCount, ransac, sequential, slope_form_point,
    slope_form_squared_distance, trial_count,
};

pub(crate) fn run(ctx: &mut Ctx, photo: &Photo) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Problem 2: feature extraction with RANSAC")];
    q1(ctx, &mut b);
    q2(ctx, &mut b);
    q3(ctx, &mut b)?;
    success_curve(ctx, &mut b)?;
    edge_lines(ctx, &mut b, photo)?;
    Ok(b)
}

fn q1(ctx: &mut Ctx, b: &mut Vec<Block>) {
    b.push(heading(3, "Q1. The line through two points (equation 7)"));
    b.push(para(
        "Use the horizontal coordinate itself as the parameter, $x(t) = t$. A non-vertical straight line through \
         $(x_1, y_1)$ rises by $m$ for every unit to the right, so its points satisfy $y - y_1 = m (x - x_1)$; \
         requiring the second point to be on it fixes $m = (y_2 - y_1)/(x_2 - x_1)$. Substituting $x = t$:",
    ));
    b.push(math("l(t) = \\begin{bmatrix} t \\\\ m (t - x_1) + y_1 \\end{bmatrix}, \\qquad l(x_1) = \\begin{bmatrix} x_1 \\\\ y_1 \\end{bmatrix}, \\quad l(x_2) = \\begin{bmatrix} x_2 \\\\ y_1 + (y_2 - y_1) \\end{bmatrix} = \\begin{bmatrix} x_2 \\\\ y_2 \\end{bmatrix}"));
    b.push(para(
        "As $t$ runs over $\\mathbb{R}$ this traces the whole line. (A vertical line, $x_1 = x_2$, has no slope: vesta's \
         `Line2` therefore stores the normal form $a x + b y + c = 0$ with $a^2 + b^2 = 1$, which covers every line; \
         `slope_form_point` is equation 7 as written.)",
    ));
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x71);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let p1 = DVec2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let p2 = p1 + DVec2::new(rng.random_range(0.1..10.0), rng.random_range(-10.0..10.0));
        let (a, c) = (slope_form_point(p1, p2, p1.x), slope_form_point(p1, p2, p2.x));
        if let (Some(a), Some(c)) = (a, c) {
            worst = worst.max((a - p1).length()).max((c - p2).length() / (1.0 + p2.length()));
        }
    }
    ctx.at_most("P2 Q1: l(x₁) = p₁ and l(x₂) = p₂ over 1000 random pairs (worst error)", worst, 1e-12);
    b.push(para(format!(
        "Check: over 1000 random pairs, $l(x_1)$ and $l(x_2)$ land on the two points to within {worst:.1e}."
    )));
}

fn q2(ctx: &mut Ctx, b: &mut Vec<Block>) {
    b.push(heading(3, "Q2. The distance from a point to the line (equation 8)"));
    b.push(para("The squared distance from $p$ to the point $l(t)$ of the line is a quadratic in $t$:"));
    b.push(math("f(t) = \\|l(t) - p\\|^2 = (t - p_x)^2 + \\left(m (t - x_1) + y_1 - p_y\\right)^2"));
    b.push(para(
        "Its derivative vanishes at the nearest point, and $f''(t) = 2 (1 + m^2) > 0$ makes that a minimum:",
    ));
    b.push(math("\\frac{f'(t)}{2} = (t - p_x) + m \\left(m (t - x_1) + y_1 - p_y\\right) = 0 \\quad\\Longrightarrow\\quad t^* = \\frac{p_x + m (p_y - y_1 + m x_1)}{1 + m^2}"));
    b.push(para(
        "Write $e = p_y - y_1 - m (p_x - x_1)$ for the vertical gap between the point and the line. Then \
         $t^* - p_x = m e / (1 + m^2)$ and $m (t^* - x_1) + y_1 - p_y = -e / (1 + m^2)$, so",
    ));
    b.push(math("d^2 = f(t^*) = \\frac{m^2 e^2 + e^2}{(1 + m^2)^2} = \\frac{e^2}{1 + m^2} = \\frac{(p_y - y_1 - m p_x + m x_1)^2}{m^2 + 1}"));
    b.push(para(
        "This is the normal form's $(a p_x + b p_y + c)^2$ with $(a, b, c) = (-m, 1, m x_1 - y_1)/\\sqrt{m^2 + 1}$, which is \
         what vesta's `Line2` evaluates (and what stays valid for vertical lines).",
    ));
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x72);
    let (mut worst_normal, mut worst_brute) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let p1 = DVec2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let p2 = p1 + DVec2::new(rng.random_range(0.1..10.0), rng.random_range(-10.0..10.0));
        let p = DVec2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0));
        let (Some(d2), Some(line)) = (slope_form_squared_distance(p1, p2, p), Line2::through(p1, p2)) else {
            continue;
        };
        worst_normal = worst_normal.max((d2 - line.squared_residual(&p)).abs() / (1.0 + d2));
        // brute force: ternary search of the convex f(t)
        let f = |t: f64| slope_form_point(p1, p2, t).map_or(f64::INFINITY, |q| (q - p).length_squared());
        let (mut lo, mut hi) = (-200.0, 200.0);
        for _ in 0..300 {
            let (x, y) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if f(x) < f(y) {
                hi = y;
            } else {
                lo = x;
            }
        }
        worst_brute = worst_brute.max((f(0.5 * (lo + hi)) - d2).abs() / (1.0 + d2));
    }
    ctx.at_most(
        "P2 Q2: equation 8 vs the normal form (worst relative difference, 1000 cases)",
        worst_normal,
        1e-9,
    );
    ctx.at_most(
        "P2 Q2: equation 8 vs a brute-force minimum over t (worst relative difference)",
        worst_brute,
        1e-7,
    );
    b.push(para(format!(
        "Check: over 1000 random lines and points, equation 8 agrees with the normal form to {worst_normal:.1e} and \
         with a brute-force minimisation of $f(t)$ (ternary search) to {worst_brute:.1e} (relative)."
    )));
}

/// `inliers` points near the line `y = m x + q` (noise σ in y) and `outliers` uniform
/// in the box, shuffled; returns the points and which are inliers.
fn homework_points(rng: &mut StdRng, inliers: usize, outliers: usize) -> (Vec<DVec2>, Vec<bool>) {
    let noise = Normal::new(0.0, 0.15).expect("σ > 0");
    let mut pts: Vec<(DVec2, bool)> = (0..inliers)
        .map(|_| {
            let x: f64 = rng.random_range(0.0..10.0);
            (DVec2::new(x, 0.6 * x + 1.5 + noise.sample(rng)), true)
        })
        .collect();
    pts.extend(
        (0..outliers).map(|_| (DVec2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..9.0)), false)),
    );
    for i in (1..pts.len()).rev() {
        pts.swap(i, rng.random_range(0..=i));
    }
    pts.into_iter().unzip()
}

fn line_segment(l: &Line2, x0: f64, x1: f64) -> Vec<(f64, f64)> {
    match (l.y_at(x0), l.y_at(x1)) {
        (Some(a), Some(b)) => vec![(x0, a), (x1, b)],
        _ => {
            let p = l.project(DVec2::ZERO);
            vec![(p.x, -100.0), (p.x, 100.0)]
        }
    }
}

fn q3(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q3. The fitted line: K chosen for at least 15 inliers with probability 0.99"));
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x73);
    let (pts, truth) = homework_points(&mut rng, 17, 13);
    let d = 0.3;
    let target = 15;
    // RANSAC succeeds once one drawn pair's line has `target` inliers. Every pair is
    // equally likely, so the chance per iteration is the share q of such pairs among all
    // C(30, 2), counted here; after K independent iterations P = 1 − (1 − q)^K
    let n = pts.len();
    let mut good = 0usize;
    for i in 0..n {
        for j in i + 1..n {
            if let Some(l) = Line2::through(pts[i], pts[j]) {
                let count = pts.iter().filter(|p| l.squared_residual(p) <= d * d).count();
                good += usize::from(count >= target);
            }
        }
    }
    let pairs = n * (n - 1) / 2;
    let q = good as f64 / pairs as f64;
    let p_of = |k: usize| 1.0 - (1.0 - q).powi(k as i32);
    let k_exact = (1..=1000).find(|&k| p_of(k) >= 0.99).unwrap_or(1000);
    // the textbook rule, with w the true inlier share (17 of 30) and s = 2
    let w = truth.iter().filter(|&&t| t).count() as f64 / n as f64;
    let k_formula = trial_count(&TrialCount { confidence: 0.99, inlier_ratio: w, sample_size: 2 })?;
    // measured: the share of seeds for which RANSAC with K iterations finds ≥ 15 inliers
    let seeds = 2000u64;
    let rate = |k: usize| -> Result<f64> {
        let mut ok = 0u32;
        for s in 0..seeds {
            let fit = ransac(&LineEstimator, &pts, &RansacParams::new(d, k), &mut StdRng::seed_from_u64(s))?;
            ok += u32::from(fit.is_some_and(|f| f.inliers.len() >= target));
        }
        Ok(f64::from(ok) / seeds as f64)
    };
    let mut rows = Vec::new();
    for k in [1usize, 2, 5, k_formula, k_exact, 2 * k_exact] {
        if rows.iter().any(|r: &Vec<String>| r[0] == format!("{k}")) {
            continue;
        }
        let m = rate(k)?;
        let se = (m * (1.0 - m) / seeds as f64).sqrt();
        let shown = if m == 1.0 { format!("1 (all {seeds} runs)") } else { format!("{m:.4} ± {se:.4}") };
        rows.push(vec![format!("{k}"), format!("{:.4}", p_of(k)), shown]);
    }
    let measured = rate(k_exact)?;
    let se = (0.99 * 0.01 / seeds as f64).sqrt();
    b.push(para(format!(
        "Thirty points: 17 near the line $y = 0.6 x + 1.5$ (noise σ = 0.15 in $y$) and 13 outliers uniform in the box, \
         threshold $d = {d}$. How many iterations $K$ make at least {target} inliers likely? An iteration succeeds when \
         the line through its two points has at least {target} inliers; each of the {pairs} pairs is equally likely to be drawn, and \
         {good} of them succeed here (counted), so one iteration succeeds with probability $q = {good}/{pairs} = {q:.4}$ \
         and $K$ iterations with $1 - (1 - q)^K$. The smallest $K$ for which that reaches 0.99 is $K = {k_exact}$. The \
         textbook rule $K = \\lceil \\log(1 - 0.99) / \\log(1 - w^2) \\rceil$ with the inlier share $w = 17/30$ gives \
         {k_formula}: it counts every pair of true inliers as a success, but with noise not every such pair's line \
         reaches {target} inliers. Measured over {seeds} seeds, the share of runs that find at least {target} inliers:",
    )));
    b.push(Block::Table(
        vec!["$K$".into(), "$1 - (1 - q)^K$".into(), format!("measured over {seeds} seeds")],
        rows,
    ));
    ctx.check(
        "P2 Q3: success rate at the chosen K (measured over 2000 seeds, needs ≥ 0.99 − 3 s.e.)",
        measured,
        "≥ 0.99 − 3 s.e.",
        measured >= 0.99 - 3.0 * se,
    );
    let k = k_exact;
    let Some(fit) =
        ransac(&LineEstimator, &pts, &RansacParams::new(d, k), &mut StdRng::seed_from_u64(ctx.seed ^ 0x74))?
    else {
        ctx.check("P2 Q3: inliers of the fitted line at the chosen K", 0.0, "≥ 15", false);
        return Ok(());
    };
    let true_in = fit.inliers.iter().filter(|&&i| truth[i]).count();
    b.push(para(format!(
        "With $K = {k}$ and this report's seed, the fit has {} inliers ({true_in} of them true inliers), and its line \
         is $y = {:.4} x + {:.4}$.",
        fit.inliers.len(),
        fit.model.slope().unwrap_or(f64::NAN),
        fit.model.y_at(0.0).unwrap_or(f64::NAN),
    )));
    ctx.check(
        "P2 Q3: inliers of the fitted line at the chosen K (this seed)",
        fit.inliers.len() as f64,
        "≥ 15",
        fit.inliers.len() >= target,
    );
    let is_in: Vec<bool> = (0..pts.len()).map(|i| fit.inliers.binary_search(&i).is_ok()).collect();
    let chart = Chart::new(
        &format!("RANSAC line fit: K = {k}, d = {d}, {} inliers of 30", fit.inliers.len()),
        "x (units of the data)",
        "y (units of the data)",
    )
    .with(Series::new("true line y = 0.6x + 1.5", colors::TRUTH, Kind::Dashed(vec![(0.0, 1.5), (10.0, 7.5)])))
    .with(Series::new("fitted line", colors::ESTIMATE, Kind::Line(line_segment(&fit.model, 0.0, 10.0))))
    .with(Series::new(
        "inliers",
        colors::INLIER,
        Kind::Points(pts.iter().zip(&is_in).filter(|p| *p.1).map(|(p, _)| (p.x, p.y)).collect(), 5),
    ))
    .with(Series::new(
        "outliers",
        colors::OUTLIER,
        Kind::Points(pts.iter().zip(&is_in).filter(|p| !*p.1).map(|(p, _)| (p.x, p.y)).collect(), 5),
    ));
    let name = ctx.chart(&chart, "p2q3_ransac")?;
    b.push(figure(
        &name,
        format!(
            "The fitted line with its {} inliers (green) and the outliers (red); the true line dashed",
            fit.inliers.len()
        ),
    ));
    Ok(())
}

fn success_curve(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "How the probability of success grows with K"));
    let (n, w, trials) = (200usize, 0.4f64, 300usize);
    let inl = (w * n as f64) as usize;
    let truth = Line2::new(DVec2::new(-0.6, 1.0), -1.5).expect("a line");
    let mut measured = Vec::new();
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x75);
    let noise = Normal::new(0.0, 0.05).expect("σ > 0");
    let mut worst_gap = 0.0f64;
    let mut worst_allowed = 0.0f64;
    for k in 1..=25usize {
        let mut ok = 0;
        for _ in 0..trials {
            let mut pts: Vec<DVec2> = (0..inl)
                .map(|_| {
                    let x: f64 = rng.random_range(0.0..10.0);
                    DVec2::new(x, 0.6 * x + 1.5 + noise.sample(&mut rng))
                })
                .collect();
            pts.extend(
                (0..n - inl).map(|_| DVec2::new(rng.random_range(0.0..10.0), rng.random_range(-2.0..11.0))),
            );
            let fit = ransac(&LineEstimator, &pts, &RansacParams::new(0.15, k).with_refit(true), &mut rng)?;
            if fit.is_some_and(|f| {
                f.model.normal().dot(truth.normal()).abs() > 0.9998
                    && (f.model.y_at(5.0).unwrap_or(f64::NAN) - 4.5).abs() < 0.1
            }) {
                ok += 1;
            }
        }
        let m = f64::from(ok) / trials as f64;
        let p = 1.0 - (1.0 - w * w).powi(k as i32);
        let se = (p * (1.0 - p) / trials as f64).sqrt();
        worst_gap = worst_gap.max((m - p).abs() - 4.0 * se);
        worst_allowed = worst_allowed.max(4.0 * se);
        measured.push((k as f64, m));
    }
    let formula: Vec<(f64, f64)> =
        (0..=250).map(|i| f64::from(i) / 10.0).map(|k| (k, 1.0 - (1.0 - w * w).powf(k))).collect();
    let chart =
        Chart::new("Probability that RANSAC finds the line, against K", "K (iterations)", "P(success)")
            .with(Series::new("1 − (1 − w²)ᴷ, w = 0.4", colors::BOUND, Kind::Line(formula)))
            .with(Series::new(
                &format!("measured over {trials} seeds"),
                colors::ESTIMATE,
                Kind::Points(measured.clone(), 4),
            ));
    let name = ctx.chart(&chart, "p2q3_success_vs_k")?;
    b.push(para(format!(
        "A sample of two points gives the right line when both are inliers, which happens with probability $w^2$; \
         after $K$ independent samples the chance that at least one was all inliers is $1 - (1 - w^2)^K$. Measured \
         here on {n} points with {:.0} % outliers ($w = {w}$, threshold 0.15, refit on), over {trials} seeds per $K$, \
         counting a success when the fitted line is within 1° of the truth's direction and its height at $x = 5$ \
         within 0.1 of the truth's. The formula is close to an upper bound: it counts every all-inlier sample as a \
         success, but two inliers close together define a line whose noise can tilt it past the tolerance, and a poor \
         line's refit need not recover (while a sample holding an outlier only rarely refits to the right line). The dots sit at or slightly below \
         the curve at every $K$, as they should; the check below asks only that they never sit clearly above it.",
        100.0 * (1.0 - w)
    )));
    b.push(figure(&name, "Measured success rate (dots) against the formula (line)"));
    ctx.at_most(
        "P2 Q3: measured success rate vs 1 − (1 − w²)ᴷ (worst excess over 4 standard errors, K = 1..25)",
        worst_gap,
        0.05,
    );
    Ok(())
}

/// Draws the whole line `l`, dashed (4 pixels on, 4 off) when `dashed`.
fn draw_line(img: &mut RgbImage, l: &Line2, color: Rgb<u8>, dashed: bool) {
    let (wi, hi) = (img.width(), img.height());
    let (w, h) = (f64::from(wi), f64::from(hi));
    let mut step = 0u32;
    let mut put = |x: f64, y: f64| {
        step += 1;
        if dashed && step % 8 >= 4 {
            return;
        }
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)] {
            let (px, py) = ((x + dx).round(), (y + dy).round());
            if px >= 0.0 && py >= 0.0 && px < w && py < h {
                img.put_pixel(px as u32, py as u32, color);
            }
        }
    };
    let n = l.normal();
    if n.y.abs() >= n.x.abs() {
        for x in 0..wi {
            let x = f64::from(x);
            put(x, -(n.x * x + l.offset()) / n.y);
        }
    } else {
        for y in 0..hi {
            let y = f64::from(y);
            put(-(n.y * y + l.offset()) / n.x, y);
        }
    }
}

fn edge_lines(ctx: &mut Ctx, b: &mut Vec<Block>, photo: &Photo) -> Result<()> {
    b.push(heading(3, "Sequential RANSAC on the edge pixels of a photograph"));
    let g = gradient_magnitude(&photo.image, Border::Reflect101)?;
    // the strongest 4 % of the edge pixels, as (x = column, y = row) points
    let edges = edge_points(g.view(), EdgeThreshold::Quantile(0.96), 2)?;
    let min_inliers = (edges.len() / 60).max(30);
    let params = RansacParams::new(1.0, 3000).with_refit(true).with_min_inliers(min_inliers);
    let fits = if edges.len() >= 2 {
        sequential(&LineEstimator, &edges, &params, 6, &mut StdRng::seed_from_u64(ctx.seed ^ 0x76))?
    } else {
        Vec::new()
    };
    let mut img = RgbImage::from_fn(photo.image.cols() as u32, photo.image.rows() as u32, |y, x| {
        // the photograph darkened, so that the tinted inlier pixels stand out
        let v = (photo.image.get(x as usize, y as usize).unwrap_or(0.0).clamp(0.0, 1.0) * 110.0) as u8;
        Rgb([v, v, v])
    });
    let palette = [
        (Rgb([255, 40, 40]), "red"),
        (Rgb([40, 200, 40]), "green"),
        (Rgb([60, 120, 255]), "blue"),
        (Rgb([255, 200, 0]), "yellow"),
        (Rgb([255, 0, 255]), "magenta"),
        (Rgb([0, 220, 220]), "cyan"),
    ];
    let mut rows = Vec::new();
    for (i, f) in fits.iter().enumerate() {
        let (c, colour) = palette[i % palette.len()];
        // the model as a dashed line in a dark shade of the colour, its inlier pixels (all
        // within 1 px of it) over it in the full colour: where the support is shows
        let shade = Rgb([c.0[0] / 2, c.0[1] / 2, c.0[2] / 2]);
        draw_line(&mut img, &f.model, shade, true);
        for &j in &f.inliers {
            img.put_pixel(edges[j].x as u32, edges[j].y as u32, c);
        }
        let (n, c0) = (f.model.normal(), f.model.offset());
        let sign = |v: f64| if v < 0.0 { "−" } else { "+" };
        // an earlier line nearly the same: within 2° and a few pixels at the image centre
        let centre = DVec2::new(photo.image.cols() as f64 / 2.0, photo.image.rows() as f64 / 2.0);
        let near = fits[..i].iter().enumerate().find_map(|(j, g)| {
            let parallel = g.model.normal().dot(n).abs() > 2f64.to_radians().cos();
            let gap = g.model.distance(f.model.project(centre));
            (parallel && gap < 8.0)
                .then(|| format!("parallel to line {}, {gap:.1} px away near the image centre", j + 1))
        });
        rows.push(vec![
            format!("{} ({colour})", i + 1),
            format!("{:.3} x {} {:.3} y {} {:.1} = 0", n.x, sign(n.y), n.y.abs(), sign(c0), c0.abs()),
            format!("{}", f.hypothesis_inliers.len()),
            format!("{}", f.inliers.len()),
            near.unwrap_or_default(),
        ]);
    }
    let name = format!("p2q3_sequential_lines_{}.png", photo.stem);
    ctx.rgb(&img, &name)?;
    b.push(para(format!(
        "The edge pixels of the {} (those above the 96th percentile of the gradient magnitude, border `Reflect101`, \
         at least 2 px from the frame: {} pixels) hold several straight \
         features. Sequential RANSAC fits a line (threshold 1 px, 3000 iterations, refit), removes its inliers, and \
         repeats while a line has at least {min_inliers} inliers (a sixtieth of the edge pixels, and at least 30) and \
         at most six times. Lines are in pixel coordinates \
         ($x$ = column, $y$ = row).",
        photo.name,
        edges.len()
    )));
    if fits.is_empty() {
        b.push(para(format!(
            "No straight feature was found in the {} with these parameters (no line has {min_inliers} inliers).",
            photo.name
        )));
        b.push(figure(&name, format!("The edge pixels of the {}; no straight feature found", photo.name)));
    } else {
        b.push(Block::Table(
            vec![
                "line (colour)".into(),
                "normal form".into(),
                "inliers of the hypothesis".into(),
                "inliers after the refit".into(),
                "note".into(),
            ],
            rows,
        ));
        b.push(para(
            "Each round keeps the hypothesis with the most inliers among the pixels left, then refits it by total \
             least squares. A hypothesis is the line through two sampled pixels, so its count depends on the draw: \
             pairs of pixels close together on an edge give slightly tilted lines, and a later round can happen on a \
             better-placed pair of another feature than an earlier round did on its own, so the counts need not fall \
             from one round to the next. The refit can gain or lose pixels against its hypothesis. Edges in a gradient magnitude are a few pixels thick and thin objects have two sides, \
             so one visible feature can give two parallel lines a few pixels apart: removing the pixels within 1 px \
             of a line leaves the rest of a thick edge for a later round. The note column flags such pairs.",
        ));
        b.push(figure(
            &name,
            format!(
                "The {} lines found, in the colours of the table: each line dashed in a dark shade across the image, its inlier pixels in the full colour, over the darkened photograph",
                fits.len()
            ),
        ));
    }
    ctx.check_on(
        photo,
        "P2 Q3: lines found by sequential RANSAC on edge pixels",
        fits.len() as f64,
        "≥ 1",
        !fits.is_empty(),
    );
    Ok(())
}
