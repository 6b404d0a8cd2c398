//! Pyramidal Lucas–Kanade feature tracking (Bouguet's algorithm), coarse to fine over
//! [`Pyramid`]s, as OpenCV's `calcOpticalFlowPyrLK`.

use crate::{Corner, FeaturesError, Result};
use vesta_conv::{ImageView, Pyramid};

/// The parameters of [`track_features`], OpenCV's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackParams {
    /// The side of the square window, odd (OpenCV's `winSize`, 21).
    pub window: usize,
    /// Pyramid levels above the image used, coarse to fine (OpenCV's `maxLevel`, 3); at
    /// most the pyramids' own.
    pub max_level: usize,
    /// Iterations per level at most (OpenCV's `criteria.maxCount`, 30).
    pub max_iterations: usize,
    /// Stop a level once an update moves the point by less than this, in pixels of that
    /// level (OpenCV's `criteria.epsilon`, 0.01).
    pub epsilon: f64,
    /// A point whose window's smallest eigenvalue of the gradient matrix, divided by the
    /// window's area, is below this at any level is [`TrackStatus::IllConditioned`] (for
    /// images in `[0, 1]`; OpenCV's `minEigThreshold` is 1e-4 for its 8-bit scale).
    pub min_eigenvalue: f64,
    /// The forward–backward check: when set, each tracked point is tracked back into the
    /// previous image, and one that comes back farther than this many pixels from where it
    /// started is [`TrackStatus::Inconsistent`] (`None`, the default, skips it; it doubles
    /// the cost).
    pub forward_backward: Option<f64>,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            window: 21,
            max_level: 3,
            max_iterations: 30,
            epsilon: 0.01,
            min_eigenvalue: 1e-6,
            forward_backward: None,
        }
    }
}

impl TrackParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`FeaturesError::InvalidWindow`] for an even or zero window;
    /// [`FeaturesError::InvalidParameter`] naming `max_iterations` (0 or above 1,000),
    /// `epsilon` or `min_eigenvalue` (negative or not finite).
    pub fn validate(&self) -> Result<()> {
        if self.window == 0 || self.window.is_multiple_of(2) {
            return Err(FeaturesError::InvalidWindow { side: self.window });
        }
        let bad = |name, expected, value: f64| Err(FeaturesError::InvalidParameter { name, expected, value });
        if !(1..=1000).contains(&self.max_iterations) {
            return bad("max_iterations", "in 1..=1000", self.max_iterations as f64);
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return bad("epsilon", "finite and non-negative", self.epsilon);
        }
        if !(self.min_eigenvalue.is_finite() && self.min_eigenvalue >= 0.0) {
            return bad("min_eigenvalue", "finite and non-negative", self.min_eigenvalue);
        }
        if let Some(t) = self.forward_backward
            && !(t.is_finite() && t >= 0.0)
        {
            return bad("forward_backward", "finite and non-negative", t);
        }
        Ok(())
    }
}

/// What became of a tracked point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackStatus {
    /// Found in the next image.
    Tracked,
    /// The point started outside the image's pixel area, ended outside it, or its
    /// estimate went more than half a window past the edge at the finest level (at a
    /// coarser level that only stops the level, as OpenCV does).
    OutOfImage,
    /// Its window has too little texture to track (the gradient matrix's smallest
    /// eigenvalue below [`TrackParams::min_eigenvalue`]): a uniform patch, an edge.
    IllConditioned,
    /// Tracked, but tracked back it did not return to where it started (the
    /// [`TrackParams::forward_backward`] check): an occlusion, a repeated texture.
    Inconsistent,
}

/// A point tracked into the next image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Row in the next image (the workspace's convention; within the image's pixel area
    /// `[−½, rows − ½]`; where it was found for [`TrackStatus::Inconsistent`], the point as
    /// it was for the other statuses that are not [`TrackStatus::Tracked`]).
    pub row: f32,
    /// Column in the next image.
    pub col: f32,
    /// What became of it.
    pub status: TrackStatus,
    /// The mean absolute difference between the two windows at the final position (in
    /// the images' units; OpenCV's `err`), NaN when not tracked.
    pub error: f32,
}

/// The `n × n` grid of bilinear reads at `(row + i − m, col + j − m)`, `m = (n − 1)/2`,
/// into `out`: the fractional part is the same at every point, so its four weights are
/// computed once and a window inside the image reads rows straight (OpenCV's way); a
/// window over the border reads the edge pixels past it (its indices clamped: a window may
/// hang over the border, its centre may not).
fn patch(img: ImageView<'_>, row: f64, col: f64, n: usize, out: &mut [f32]) {
    let m = (n / 2) as f64;
    let (fr, fc) = (row.floor(), col.floor());
    let (a, b) = (row - fr, col - fc);
    let (r0, c0) = (fr - m, fc - m);
    let fits = r0 >= 0.0
        && c0 >= 0.0
        && r0 + n as f64 + 1.0 <= img.rows() as f64
        && c0 + n as f64 + 1.0 <= img.cols() as f64;
    if !fits {
        // over the border: the same weights, the indices clamped (a read past the edge is
        // the edge pixel, as OpenCV's replicated border gives it)
        let (a, b) = (a as f32, b as f32);
        let (w00, w01, w10, w11) = ((1.0 - a) * (1.0 - b), (1.0 - a) * b, a * (1.0 - b), a * b);
        let (rmax, cmax) = (img.rows() as isize - 1, img.cols() as isize - 1);
        let (r0, c0) = (r0 as isize, c0 as isize);
        let ci = |j: usize| (c0 + j as isize).clamp(0, cmax) as usize;
        // columns j with both reads inside: jl ≤ j < jr; the few others clamped
        let jl = (-c0).clamp(0, n as isize) as usize;
        let jr = (cmax - c0).clamp(jl as isize, n as isize) as usize;
        for i in 0..n {
            let top = img.row((r0 + i as isize).clamp(0, rmax) as usize);
            let bottom = img.row((r0 + i as isize + 1).clamp(0, rmax) as usize);
            let dst = &mut out[i * n..(i + 1) * n];
            for j in (0..jl).chain(jr..n) {
                let (c, c1) = (ci(j), ci(j + 1));
                dst[j] = w00 * top[c] + w01 * top[c1] + w10 * bottom[c] + w11 * bottom[c1];
            }
            if jl < jr {
                let (s0, s1) = ((c0 + jl as isize) as usize, (c0 + jr as isize) as usize + 1);
                let (t, b) = (&top[s0..s1], &bottom[s0..s1]);
                let pairs = t.iter().zip(&t[1..]).zip(b.iter().zip(&b[1..]));
                for (d, ((t0, t1), (b0, b1))) in dst[jl..jr].iter_mut().zip(pairs) {
                    *d = w00 * t0 + w01 * t1 + w10 * b0 + w11 * b1;
                }
            }
        }
        return;
    }
    let (r0, c0) = (r0 as usize, c0 as usize);
    let (a, b) = (a as f32, b as f32);
    let (w00, w01, w10, w11) = ((1.0 - a) * (1.0 - b), (1.0 - a) * b, a * (1.0 - b), a * b);
    for i in 0..n {
        let (top, bottom) = (&img.row(r0 + i)[c0..c0 + n + 1], &img.row(r0 + i + 1)[c0..c0 + n + 1]);
        let dst = &mut out[i * n..(i + 1) * n];
        let pairs = top.iter().zip(&top[1..]).zip(bottom.iter().zip(&bottom[1..]));
        for (d, ((t0, t1), (b0, b1))) in dst.iter_mut().zip(pairs) {
            *d = w00 * t0 + w01 * t1 + w10 * b0 + w11 * b1;
        }
    }
}

/// `Σ x_k y_k` in eight lanes (a fixed order, so that it vectorises), summed in `f64`.
fn dot(x: &[f32], y: &[f32]) -> f64 {
    let mut lanes = [0.0f32; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..8 {
            lanes[l] += a[l] * b[l];
        }
    }
    let tail: f64 = xr.iter().zip(yr).map(|(a, b)| f64::from(a * b)).sum();
    lanes.iter().map(|&v| f64::from(v)).sum::<f64>() + tail
}

/// `true` for a position within `margin` of the image's pixel area
/// `[−½, rows − ½] × [−½, cols − ½]` (pixel centres at integers).
fn inside(img: ImageView<'_>, row: f64, col: f64, margin: f64) -> bool {
    let lo = -0.5 - margin;
    row >= lo
        && col >= lo
        && row <= img.rows() as f64 - 0.5 + margin
        && col <= img.cols() as f64 - 0.5 + margin
}

/// Tracks `points` of the image under `prev` into the image under `next` by pyramidal
/// Lucas–Kanade (Bouguet's algorithm, as OpenCV's `calcOpticalFlowPyrLK`). At each level
/// `L` from `params.max_level` down to 0, around the point `u / 2^L`, with `I` the
/// previous level, `J` the next, `∇I` their central differences and the window `W`:
///
/// $$ G = \sum_{W} \nabla I\, \nabla I^\top, \qquad \nu \leftarrow \nu + G^{-1} \sum_{W} \big(I(x) - J(x + g + \nu)\big)\, \nabla I(x), $$
///
/// iterated until a step is below `epsilon` (or `max_iterations`), then `g ← 2 (g + ν)`
/// for the level below; the point found is `u + g + ν` at level 0. `guesses` (the same
/// length as `points`) start `g` from a predicted position, as OpenCV's
/// `OPTFLOW_USE_INITIAL_FLOW`. Positions are `(row, col)`, the workspace's convention, so
/// `detect_corners`' output goes straight in. Bilinear reads throughout, the windows' edge
/// pixels repeated past the image. With [`TrackParams::forward_backward`], each point found
/// is tracked back and marked [`TrackStatus::Inconsistent`] when it does not return.
///
/// # Errors
/// As [`TrackParams::validate`]; [`FeaturesError::InvalidParameter`] naming `max_level`
/// when either pyramid has fewer levels, `guesses` when its length differs, and
/// `points` for a non-finite coordinate; [`FeaturesError::ShapeMismatch`] when the two
/// images differ in size. A point near the border is a status, never an error.
pub fn track_features(
    prev: &Pyramid<'_>,
    next: &Pyramid<'_>,
    points: &[Corner],
    guesses: Option<&[Corner]>,
    params: &TrackParams,
) -> Result<Vec<Track>> {
    params.validate()?;
    let levels = prev.len().min(next.len());
    if params.max_level + 1 > levels {
        return Err(FeaturesError::InvalidParameter {
            name: "max_level",
            expected: "at most the pyramids' levels",
            value: params.max_level as f64,
        });
    }
    let (p0, n0) = (prev.level(0).expect("a base"), next.level(0).expect("a base"));
    if (p0.rows(), p0.cols()) != (n0.rows(), n0.cols()) {
        return Err(FeaturesError::ShapeMismatch {
            what: "next image",
            rows: p0.rows(),
            cols: p0.cols(),
            got_rows: n0.rows(),
            got_cols: n0.cols(),
        });
    }
    if let Some(g) = guesses
        && g.len() != points.len()
    {
        return Err(FeaturesError::InvalidParameter {
            name: "guesses",
            expected: "as many as the points",
            value: g.len() as f64,
        });
    }
    let all = points.iter().chain(guesses.unwrap_or(&[]));
    if let Some(p) = all.clone().find(|p| !(p.row.is_finite() && p.col.is_finite())) {
        return Err(FeaturesError::InvalidParameter {
            name: "points",
            expected: "finite coordinates",
            value: if p.row.is_finite() { f64::from(p.col) } else { f64::from(p.row) },
        });
    }
    let half = (params.window / 2) as isize;
    let mut w = Windows::new(params.window);
    Ok(points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let guess = guesses.map(|g| (f64::from(g[k].row - p.row), f64::from(g[k].col - p.col)));
            let u = (f64::from(p.row), f64::from(p.col));
            let mut t = track_one(prev, next, u, guess, half, params, &mut w);
            if let (Some(limit), TrackStatus::Tracked) = (params.forward_backward, t.status) {
                // back from where it was found, starting from where it came from
                let found = (f64::from(t.row), f64::from(t.col));
                let back =
                    track_one(next, prev, found, Some((u.0 - found.0, u.1 - found.1)), half, params, &mut w);
                let gap = (f64::from(back.row) - u.0).hypot(f64::from(back.col) - u.1);
                // a NaN gap fails the check too
                let returned = gap <= limit;
                if back.status != TrackStatus::Tracked || !returned {
                    t.status = TrackStatus::Inconsistent;
                }
            }
            t
        })
        .collect())
}

/// The buffers of one point's windows, made once per call: the previous window and its
/// gradients, the previous window with a one-pixel rim (for the central differences), the
/// next window, and the difference of the two.
struct Windows {
    ip: Vec<f32>,
    gr: Vec<f32>,
    gc: Vec<f32>,
    grid: Vec<f32>,
    jw: Vec<f32>,
    diff: Vec<f32>,
}

impl Windows {
    fn new(side: usize) -> Self {
        let (n2, wide) = (side * side, (side + 2) * (side + 2));
        Self {
            ip: vec![0.0; n2],
            gr: vec![0.0; n2],
            gc: vec![0.0; n2],
            grid: vec![0.0; wide],
            jw: vec![0.0; n2],
            diff: vec![0.0; n2],
        }
    }
}

fn track_one(
    prev: &Pyramid<'_>,
    next: &Pyramid<'_>,
    u: (f64, f64),
    guess: Option<(f64, f64)>,
    half: isize,
    params: &TrackParams,
    w: &mut Windows,
) -> Track {
    let lost = |status| Track { row: u.0 as f32, col: u.1 as f32, status, error: f32::NAN };
    let p0 = prev.level(0).expect("a base");
    if !inside(p0, u.0, u.1, 0.0) {
        return lost(TrackStatus::OutOfImage);
    }
    let side = (2 * half + 1) as usize;
    let area = (side * side) as f64;
    let scale0 = f64::from(1u32 << params.max_level.min(31));
    let mut g = guess.map_or((0.0, 0.0), |(dr, dc)| (dr / scale0, dc / scale0));
    let wide = side + 2;
    let Windows { ip, gr, gc, grid, jw, diff } = w;
    for level in (0..=params.max_level).rev() {
        let (pi, nj) = (prev.level(level).expect("checked"), next.level(level).expect("checked"));
        let s = f64::from(1u32 << level.min(31));
        let (ur, uc) = (u.0 / s, u.1 / s);
        // the previous window, its gradients by central differences, and G
        patch(pi, ur, uc, wide, grid);
        for i in 0..side {
            let (up, mid, down) = (&grid[i * wide..], &grid[(i + 1) * wide..], &grid[(i + 2) * wide..]);
            for j in 0..side {
                let k = i * side + j;
                ip[k] = mid[j + 1];
                gr[k] = 0.5 * (down[j + 1] - up[j + 1]);
                gc[k] = 0.5 * (mid[j + 2] - mid[j]);
            }
        }
        let (a, b, c) = (dot(gr, gr), dot(gr, gc), dot(gc, gc));
        let det = a * c - b * b;
        let min_eig = 0.5 * ((a + c) - ((a - c) * (a - c) + 4.0 * b * b).sqrt());
        // NaN (a NaN pixel in the window) fails too
        let textured = min_eig / area >= params.min_eigenvalue;
        if !textured || det <= 0.0 {
            return lost(TrackStatus::IllConditioned);
        }
        let (mut nu, mut last) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
        for it in 0..params.max_iterations {
            let (vr, vc) = (ur + g.0 + nu.0, uc + g.1 + nu.1);
            // up to half a window past the edge the window still overlaps the image, as
            // OpenCV allows; beyond, a coarse level stops here and the finer ones go on
            // (found against OpenCV: points near the edge were lost at the coarsest level)
            if !inside(nj, vr, vc, half as f64) {
                if level == 0 {
                    return lost(TrackStatus::OutOfImage);
                }
                break;
            }
            patch(nj, vr, vc, side, jw);
            for ((d, i), j) in diff.iter_mut().zip(ip.iter()).zip(jw.iter()) {
                *d = i - j;
            }
            let (er, ec) = (dot(diff, gr), dot(diff, gc));
            // η = G⁻¹ (er, ec), G = [[a, b], [b, c]] over (row, col)
            let eta = ((c * er - b * ec) / det, (a * ec - b * er) / det);
            if eta.0 * eta.0 + eta.1 * eta.1 < params.epsilon * params.epsilon {
                nu = (nu.0 + eta.0, nu.1 + eta.1);
                break;
            }
            // a step that undoes the last one: the point oscillates about the optimum,
            // which is half-way (OpenCV's test)
            if it > 0 && (eta.0 + last.0).abs() < params.epsilon && (eta.1 + last.1).abs() < params.epsilon {
                nu = (nu.0 + 0.5 * eta.0, nu.1 + 0.5 * eta.1);
                break;
            }
            nu = (nu.0 + eta.0, nu.1 + eta.1);
            last = eta;
        }
        if level > 0 {
            g = (2.0 * (g.0 + nu.0), 2.0 * (g.1 + nu.1));
        } else {
            g = (g.0 + nu.0, g.1 + nu.1);
        }
    }
    let (fr, fc) = (u.0 + g.0, u.1 + g.1);
    let n0 = next.level(0).expect("a base");
    if !(fr.is_finite() && fc.is_finite() && inside(n0, fr, fc, 0.0)) {
        return lost(TrackStatus::OutOfImage);
    }
    // OpenCV's error: the mean absolute difference of the windows at the end
    patch(p0, u.0, u.1, side, ip);
    patch(n0, fr, fc, side, jw);
    let err: f64 = ip.iter().zip(jw.iter()).map(|(a, b)| f64::from((a - b).abs())).sum();
    Track { row: fr as f32, col: fc as f32, status: TrackStatus::Tracked, error: (err / area) as f32 }
}
