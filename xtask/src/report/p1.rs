//! Problem 1: convolution, smoothing, gradients, corners.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use anyhow::Result;
use image::{Rgb, RgbImage};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use vesta_conv::{Border, Image, Kernel, convolve, kernels};
use vesta_features::{CornerParams, Smoothing, detect_corners, gradient_magnitude, smooth};

/// The photographs Problem 1 runs on: a name (for the report) and the image.
pub(crate) struct Photo {
    /// What to call it.
    pub(crate) name: String,
    /// File stem for its artifacts.
    pub(crate) stem: String,
    /// The pixels, in `[0, 1]`.
    pub(crate) image: Image,
    /// `true` for the repository's own photographs (their checks are known answers);
    /// `false` for a user's `--image`, whose checks are observations only.
    pub(crate) own: bool,
}

pub(crate) fn run(ctx: &mut Ctx, main: &Photo, second: &Photo) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Problem 1: image filtering and feature detection")];
    q1(ctx, &mut b)?;
    q2(ctx, &mut b, main)?;
    q3(ctx, &mut b, main, second)?;
    q4(ctx, &mut b, main, second)?;
    Ok(b)
}

/// The homework's equation 3 evaluated directly, in `f64`, with zero padding: the
/// independent route the report checks vesta against.
fn direct_convolution(f: &Kernel, img: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let (rows, cols) = (img.len(), img[0].len());
    let (rn, cn) = (f.rows() as isize / 2, f.cols() as isize / 2);
    let mut out = vec![vec![0.0; cols]; rows];
    for (x, row) in out.iter_mut().enumerate() {
        for (y, v) in row.iter_mut().enumerate() {
            for i in -rn..=rn {
                for j in -cn..=cn {
                    let (xi, yj) = (x as isize - i, y as isize - j);
                    if xi >= 0 && yj >= 0 && (xi as usize) < rows && (yj as usize) < cols {
                        *v += f64::from(f.at(i, j)) * img[xi as usize][yj as usize];
                    }
                }
            }
        }
    }
    out
}

fn q1(ctx: &mut Ctx, b: &mut Vec<Block>) -> Result<()> {
    b.push(heading(3, "Q1. The convolution sum with zero padding"));
    b.push(para(
        "vesta computes equation 3 exactly: the output at $(x, y)$ is the sum over the kernel's offsets $(i, j)$, \
         $-N \\le i, j \\le N$, of $F(i, j)\\, I(x - i, y - j)$, where $F(i, j)$ is the entry of the kernel matrix of \
         equation 2 at row $i + N$ and column $j + N$, and $x$ is the row and $y$ the column of the image. The minus \
         signs flip the kernel: this is a true convolution, not the correlation that `cv2.filter2D` computes. Zero \
         padding means that a term whose pixel $I(x - i, y - j)$ falls outside the image contributes nothing.",
    ));
    // the seed's 4x4 example: I(x, y) = 4x + y + 1, an asymmetric kernel so the flip shows
    let img: Vec<Vec<f64>> = (0..4).map(|x| (0..4).map(|y| f64::from(4 * x + y + 1)).collect()).collect();
    let f = Kernel::from_rows([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 3.0]])?;
    let vimg = Image::from_fn(4, 4, |x, y| img[x][y] as f32);
    let out = convolve(&vimg, &f, Border::Zero)?;
    let direct = direct_convolution(&f, &img);
    let mut max_diff = 0.0f64;
    for x in 0..4 {
        for y in 0..4 {
            max_diff = max_diff.max((f64::from(out.get(x, y).unwrap_or(f32::NAN)) - direct[x][y]).abs());
        }
    }
    let table = |m: &dyn Fn(usize, usize) -> String| {
        Block::Table(
            std::iter::once(String::new()).chain((0..4).map(|y| format!("$y = {y}$"))).collect(),
            (0..4)
                .map(|x| std::iter::once(format!("$x = {x}$")).chain((0..4).map(|y| m(x, y))).collect())
                .collect(),
        )
    };
    b.push(para("On the homework's 4x4 layout, with $I(x, y) = 4x + y + 1$:"));
    b.push(table(&|x, y| format!("{}", img[x][y])));
    b.push(para("and the (deliberately asymmetric) kernel"));
    b.push(math("F = \\begin{bmatrix} F(-1,-1) & F(-1,0) & F(-1,1) \\\\ F(0,-1) & F(0,0) & F(0,1) \\\\ F(1,-1) & F(1,0) & F(1,1) \\end{bmatrix} = \\begin{bmatrix} 1 & 2 & 0 \\\\ 0 & 1 & 0 \\\\ -1 & 0 & 3 \\end{bmatrix}"));
    // spell out (1, 1) and (0, 0)
    let spell = |x: usize, y: usize| {
        let mut terms = Vec::new();
        let mut total = 0.0;
        for i in -1isize..=1 {
            for j in -1isize..=1 {
                let w = f64::from(f.at(i, j));
                if w == 0.0 {
                    continue;
                }
                let (xi, yj) = (x as isize - i, y as isize - j);
                let inside = (0..4).contains(&xi) && (0..4).contains(&yj);
                let v = if inside { img[xi as usize][yj as usize] } else { 0.0 };
                total += w * v;
                terms.push(format!(
                    "({w})\\cdot {}",
                    if inside {
                        format!("I({xi},{yj})")
                    } else {
                        format!("\\underbrace{{I({xi},{yj})}}_{{0}}")
                    }
                ));
            }
        }
        (terms.join(" + "), total)
    };
    let (t11, v11) = spell(1, 1);
    let (t00, v00) = spell(0, 0);
    b.push(para("At the point $(1, 1)$ of the homework's example every term is inside the image (zero kernel entries are left out):"));
    b.push(math(format!("(F * I)(1,1) = {t11} = {v11}")));
    b.push(para("At the corner $(0, 0)$ the terms that reach outside are zero by the padding:"));
    b.push(math(format!("(F * I)(0,0) = {t00} = {v00}")));
    b.push(para("The whole output, from `vesta_conv::convolve(&image, &kernel, Border::Zero)`:"));
    b.push(table(&|x, y| format!("{}", out.get(x, y).unwrap_or(f32::NAN))));
    ctx.check(
        "P1 Q1: vesta's convolution vs equation 3 evaluated directly (max abs difference, 4x4 example)",
        max_diff,
        "= 0",
        max_diff == 0.0,
    );
    ctx.check(
        "P1 Q1: spelled-out (1,1) equals vesta's",
        (v11 - f64::from(out.get(1, 1).unwrap_or(f32::NAN))).abs(),
        "= 0",
        v11 == f64::from(out.get(1, 1).unwrap_or(f32::NAN)),
    );
    b.push(para(format!(
        "The direct evaluation of equation 3 in `f64` and vesta's engine agree on all 16 entries (largest difference {max_diff}); \
         the property tests of vesta-conv check the same on random images, kernels and all six border rules."
    )));
    Ok(())
}

/// Interior pixels (a `margin` away from the border) of an image.
fn interior(img: &Image, margin: usize) -> Vec<f64> {
    let mut v = Vec::new();
    for x in margin..img.rows().saturating_sub(margin) {
        for y in margin..img.cols().saturating_sub(margin) {
            v.push(f64::from(img.get(x, y).unwrap_or(f32::NAN)));
        }
    }
    v
}

fn std_dev(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
}

fn q2(ctx: &mut Ctx, b: &mut Vec<Block>, photo: &Photo) -> Result<()> {
    b.push(heading(3, "Q2. Why the smoothing kernels sum to 1, and why the centre weighs most"));
    let (g, a) = (kernels::gaussian3(), kernels::average3());
    b.push(math("F_{Gauss} = \\frac{1}{16} \\begin{bmatrix} 1 & 2 & 1 \\\\ 2 & 4 & 2 \\\\ 1 & 2 & 1 \\end{bmatrix}, \\qquad F_{Avg} = \\frac{1}{9} \\begin{bmatrix} 1 & 1 & 1 \\\\ 1 & 1 & 1 \\\\ 1 & 1 & 1 \\end{bmatrix} \\qquad (4)"));
    b.push(para(
        "**Sum 1.** A smoothing kernel computes a weighted average of a neighbourhood. If the weights sum to $s$, a \
         region of constant intensity $c$ comes out as $s\\,c$: with $s > 1$ the image is brightened (and can saturate), \
         with $s < 1$ darkened. Weights summing to 1 keep every flat region, and the overall brightness, as it was: \
         what the filter changes is the fluctuation around the local mean, the noise and, unavoidably, some \
         fine detail (measured below).",
    ));
    b.push(para(
        "**Centre weighted.** Neighbouring pixels are most likely to show the same surface, and the nearer the more likely. \
         Weighting the centre most, and the others less the farther they are, averages away noise while letting the \
         pixel keep most of its own value, so edges and fine detail are blurred less than by a flat average that \
         gives the corners of the window as much say as the pixel itself. The price is a little less noise removal: for \
         independent noise of standard deviation $\\sigma$ a kernel leaves $\\sigma \\sqrt{\\sum F(i,j)^2}$, which is \
         $\\sigma \\cdot 6/16 = 0.375\\,\\sigma$ for the Gaussian and $\\sigma / 3$ for the average.",
    ));
    // the numbers
    let sums = (g.sum(), a.sum());
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x51);
    let normal = Normal::new(0.0f32, 0.1).expect("σ > 0");
    let noise = Image::from_fn(256, 256, |_, _| normal.sample(&mut rng));
    let sn = std_dev(&interior(&noise, 1));
    let sg = std_dev(&interior(&convolve(&noise, &g, Border::Zero)?, 1)) / sn;
    let sa = std_dev(&interior(&convolve(&noise, &a, Border::Zero)?, 1)) / sn;
    let clean = interior(&photo.image, 1);
    let detail_g =
        rms_diff(&interior(&smooth(&photo.image, Smoothing::Gaussian3, Border::Reflect101)?, 1), &clean);
    let detail_a =
        rms_diff(&interior(&smooth(&photo.image, Smoothing::Average3, Border::Reflect101)?, 1), &clean);
    let mean_ratio =
        interior(&smooth(&photo.image, Smoothing::Gaussian3, Border::Reflect101)?, 1).iter().sum::<f64>()
            / clean.iter().sum::<f64>();
    b.push(Block::Table(
        vec!["".into(), "Gaussian 3x3".into(), "average 3x3".into()],
        vec![
            vec!["sum of the weights".into(), format!("{:.6}", sums.0), format!("{:.6}", sums.1)],
            vec![
                "noise left, $\\sigma_{out}/\\sigma_{in}$ (measured on 256x256 white noise)".into(),
                format!("{sg:.4} (theory 0.3750)"),
                format!("{sa:.4} (theory 0.3333)"),
            ],
            vec![
                format!(
                    "detail lost: RMS change of the clean {} (intensities in [0, 1], border `Reflect101`, frame left out)",
                    photo.name
                ),
                format!("{detail_g:.4}"),
                format!("{detail_a:.4}"),
            ],
        ],
    ));
    b.push(para(format!(
        "Smoothing alters the clean photograph less with the Gaussian than with the average: an RMS change of \
         {detail_g:.4} against {detail_a:.4}, so the average's change is {:.2} times the Gaussian's (the Gaussian's is \
         {:.0} % smaller). The Gaussian removes a little less noise in exchange ({sg:.3} of it is left against {sa:.3}), \
         as argued above. On the clean photograph (border `Reflect101`, frame left out), the mean intensity after \
         Gaussian smoothing is {mean_ratio:.5} of the original's.",
        detail_a / detail_g,
        100.0 * (1.0 - detail_g / detail_a)
    )));
    ctx.check(
        "P1 Q2: kernel sums",
        (sums.0 - 1.0).abs().max((sums.1 - 1.0).abs()),
        "≤ 1e-6",
        (sums.0 - 1.0).abs() < 1e-6 && (sums.1 - 1.0).abs() < 1e-6,
    );
    ctx.at_most("P1 Q2: Gaussian noise factor vs 0.375", (sg - 0.375).abs(), 0.01);
    ctx.at_most("P1 Q2: average noise factor vs 1/3", (sa - 1.0 / 3.0).abs(), 0.01);
    ctx.check_on(
        photo,
        "P1 Q2: Gaussian keeps more detail than the average",
        detail_a - detail_g,
        "> 0",
        detail_g < detail_a,
    );
    // the images: original, noisy, both smoothings of the noisy one, a wider Gaussian
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x52);
    let normal = Normal::new(0.0f32, 0.08).expect("σ > 0");
    let im = &photo.image;
    let noisy = Image::from_fn(im.rows(), im.cols(), |x, y| {
        (im.get(x, y).unwrap_or(0.0) + normal.sample(&mut rng)).clamp(0.0, 1.0)
    });
    let g3 = smooth(&noisy, Smoothing::Gaussian3, Border::Zero)?;
    let a3 = smooth(&noisy, Smoothing::Average3, Border::Zero)?;
    let g2 = smooth(&noisy, Smoothing::Gaussian { sigma: 2.0 }, Border::Zero)?;
    let s = &photo.stem;
    ctx.gray(im, &format!("p1q2_original_{s}.png"))?;
    ctx.gray(&noisy, &format!("p1q2_noisy_{s}.png"))?;
    ctx.gray(&g3, &format!("p1q2_smoothed_gaussian3_{s}.png"))?;
    ctx.gray(&a3, &format!("p1q2_smoothed_average3_{s}.png"))?;
    ctx.gray(&g2, &format!("p1q2_smoothed_gaussian_sigma2_{s}.png"))?;
    ctx.side_by_side(&[im, &noisy, &g3, &a3], "p1q2_smoothed.png")?;
    b.push(Block::Figures(vec![
        (format!("p1q2_original_{s}.png"), format!("The {} (original)", photo.name)),
        (format!("p1q2_noisy_{s}.png"), "With Gaussian noise, σ = 0.08".into()),
        (
            format!("p1q2_smoothed_gaussian3_{s}.png"),
            "Noisy, smoothed with $F_{Gauss}$ (zero padding)".into(),
        ),
        (format!("p1q2_smoothed_average3_{s}.png"), "Noisy, smoothed with $F_{Avg}$ (zero padding)".into()),
    ]));
    b.push(figure(
        &format!("p1q2_smoothed_gaussian_sigma2_{s}.png"),
        "Noisy, Gaussian of σ = 2 (17 taps, separable, zero padding): stronger smoothing, more blur",
    ));
    b.push(para("`p1q2_smoothed.png` holds the first four panels above side by side, in that order. The zero padding darkens a frame of the smoothed images as wide as the kernel's reach (one pixel for the 3×3 kernels, eight for σ = 2), because outside the image the sum sees zeros; at this size only the σ = 2 frame is visible."));
    Ok(())
}

fn q3(ctx: &mut Ctx, b: &mut Vec<Block>, main: &Photo, second: &Photo) -> Result<()> {
    b.push(heading(3, "Q3. The gradient magnitude"));
    b.push(math("G_h = \\begin{bmatrix} -1 & 0 & 1 \\\\ -2 & 0 & 2 \\\\ -1 & 0 & 1 \\end{bmatrix}, \\quad G_v = \\begin{bmatrix} -1 & -2 & -1 \\\\ 0 & 0 & 0 \\\\ 1 & 2 & 1 \\end{bmatrix}, \\qquad (5) \\qquad \\|\\nabla I(x, y)\\| = \\sqrt{\\nabla_h(x, y)^2 + \\nabla_v(x, y)^2} \\qquad (6)"));
    b.push(para(
        "`vesta_features::gradient_magnitude` convolves with both kernels (true convolutions, equation 5) and takes \
         equation 6 in one fused pass. Each kernel is a central difference across the image smoothed by $[1, 2, 1]$ \
         along it, so on a ramp that rises by 1 per column the horizontal response is $-(1 + 2 + 1) \\cdot 2 = -8$ \
         (negative: with the kernel flipped, $G_h * I$ measures $I(x, y - 1) - I(x, y + 1)$) and the magnitude 8. \
         The photographs' gradient and corner figures read outside pixels by the `Reflect101` border (the image \
         mirrored about its edge pixels) rather than the homework's zero padding: zero padding makes the frame itself \
         a step from the image to black, the strongest edge and a row of false corners in the picture. The border \
         rule changes nothing farther inside than a kernel reaches: one pixel for the 3x3 gradient, five for Harris \
         with its σ = 1 window, whose corners that close to the frame are left out anyway.",
    ));
    let ramp = Image::from_fn(16, 16, |_, y| y as f32);
    let gm = gradient_magnitude(&ramp, Border::Zero)?;
    let worst = interior(&gm, 1).iter().map(|v| (v - 8.0).abs()).fold(0.0, f64::max);
    ctx.check(
        "P1 Q3: gradient magnitude on a unit ramp is 8 (max deviation, interior)",
        worst,
        "= 0",
        worst == 0.0,
    );
    for (photo, tag) in [(main, ""), (second, "_2")] {
        let g = gradient_magnitude(&photo.image, Border::Reflect101)?;
        let name = format!("p1q3_gradient_magnitude{tag}_{}.png", photo.stem);
        ctx.gray_scaled(&g, &name)?;
        let max = g.data().iter().fold(0.0f32, |m, v| m.max(*v));
        let min = g.data().iter().fold(f32::INFINITY, |m, v| m.min(*v));
        b.push(figure(
            &name,
            format!(
                "Gradient magnitude of the {} (border `Reflect101`, the image mirrored about its edge pixels; scaled to its range: the smallest, {min:.2}, black, the largest, {max:.2}, white)",
                photo.name
            ),
        ));
    }
    Ok(())
}

/// An RGB copy of a grey image with a red ring around each point.
fn draw_corners(img: &Image, corners: &[(f32, f32)]) -> RgbImage {
    let mut out = RgbImage::from_fn(img.cols() as u32, img.rows() as u32, |y, x| {
        let v = (img.get(x as usize, y as usize).unwrap_or(0.0).clamp(0.0, 1.0) * 255.0).round() as u8;
        Rgb([v, v, v])
    });
    for &(r, c) in corners {
        for k in 0..64 {
            let a = f32::from(k as u8) * std::f32::consts::TAU / 64.0;
            for rad in [3.5f32, 4.0] {
                let (x, y) = ((c + rad * a.cos()).round(), (r + rad * a.sin()).round());
                if x >= 0.0 && y >= 0.0 && (x as u32) < out.width() && (y as u32) < out.height() {
                    out.put_pixel(x as u32, y as u32, Rgb([255, 30, 30]));
                }
            }
        }
    }
    out
}

fn q4(ctx: &mut Ctx, b: &mut Vec<Block>, main: &Photo, second: &Photo) -> Result<()> {
    b.push(heading(3, "Q4. Corner identification (Harris)"));
    b.push(para(
        "The Harris detector looks at the structure tensor $M = \\sum_w w(p) \\begin{bmatrix} \\nabla_h^2 & \\nabla_h \\nabla_v \\\\ \\nabla_h \\nabla_v & \\nabla_v^2 \\end{bmatrix}$ \
         of the gradients in a window: on a flat patch both eigenvalues are small, on an edge one is large, at a corner \
         both are. The response $R = \\det M - k\\,(\\operatorname{tr} M)^2$ ($k = 0.04$, a Gaussian window of σ = 1) \
         is large and positive only at corners; corners are its local maxima above 1 % of the strongest, at least \
         5 px apart and at least the detector's reach (5 px) from the frame, refined to sub-pixel positions by \
         the gradient method of OpenCV's `cornerSubPix` (the point every image gradient in an 11x11 window is most \
         nearly orthogonal to): the library's defaults.",
    ));
    // a known answer: a blurred checkerboard's inner grid points
    let sq = 16usize;
    let board =
        Image::from_fn(8 * sq, 8 * sq, |x, y| if (x / sq + y / sq).is_multiple_of(2) { 0.9 } else { 0.1 });
    let board = smooth(&board, Smoothing::Gaussian { sigma: 1.0 }, Border::Reflect101)?;
    let params = CornerParams::default().with_window(vesta_features::Window::Gaussian { sigma: 2.0 });
    let found = detect_corners(&board, &params, Border::Reflect101)?;
    let mut worst = 0.0f32;
    let mut matched = 0;
    for gx in 1..8 {
        for gy in 1..8 {
            let (tx, ty) = ((gx * sq) as f32 - 0.5, (gy * sq) as f32 - 0.5);
            if let Some(d) = found
                .iter()
                .map(|c| ((c.row - tx).powi(2) + (c.col - ty).powi(2)).sqrt())
                .min_by(f32::total_cmp)
                && d < 2.0
            {
                matched += 1;
                worst = worst.max(d);
            }
        }
    }
    ctx.check(
        "P1 Q4: checkerboard inner corners found (of 49)",
        f64::from(matched),
        "= 49",
        matched == 49 && found.len() == 49,
    );
    ctx.check(
        "P1 Q4: checkerboard corner position error (px, worst)",
        f64::from(worst),
        "≤ 0.25",
        worst <= 0.25,
    );
    b.push(para(format!(
        "A check with a known answer: on an 8x8 checkerboard of 16 px squares, blurred by a Gaussian of σ = 1 \
         (border `Reflect101`), the detector with a wider window (σ = 2, to span the blurred edges) finds {} corners, \
         {matched} of them at the 49 inner grid points (the pixel corners where four squares meet, at half-integer \
         positions), the worst {worst:.3} px from the true position (the board is symmetric about each of them).",
        found.len()
    )));
    for (photo, tag) in [(main, ""), (second, "_2")] {
        let params = CornerParams::default().with_max_corners(150);
        let corners = detect_corners(&photo.image, &params, Border::Reflect101)?;
        let pts: Vec<(f32, f32)> = corners.iter().map(|c| (c.row, c.col)).collect();
        let name = format!("p1q4_corners{tag}_{}.png", photo.stem);
        ctx.rgb(&draw_corners(&photo.image, &pts), &name)?;
        b.push(figure(
            &name,
            format!(
                "{} Harris corners of the {} (red rings; border `Reflect101`, the image mirrored about its edge pixels)",
                if corners.len() < 150 {
                    format!("All {} of the", corners.len())
                } else {
                    format!("The {} strongest", corners.len())
                },
                photo.name
            ),
        ));
        ctx.check_on(
            photo,
            &format!("P1 Q4: corners found on the {}", photo.name),
            corners.len() as f64,
            "≥ 20",
            corners.len() >= 20,
        );
    }
    Ok(())
}
