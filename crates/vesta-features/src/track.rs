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
}

impl Default for TrackParams {
    fn default() -> Self {
        Self { window: 21, max_level: 3, max_iterations: 30, epsilon: 0.01, min_eigenvalue: 1e-6 }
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
        Ok(())
    }
}

/// What became of a tracked point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackStatus {
    /// Found in the next image.
    Tracked,
    /// The point, or its estimate, left the image.
    OutOfImage,
    /// Its window has too little texture to track (the gradient matrix's smallest
    /// eigenvalue below [`TrackParams::min_eigenvalue`]): a uniform patch, an edge.
    IllConditioned,
}

/// A point tracked into the next image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Row in the next image (the workspace's convention; the point as it was when not
    /// [`TrackStatus::Tracked`]).
    pub row: f32,
    /// Column in the next image.
    pub col: f32,
    /// What became of it.
    pub status: TrackStatus,
    /// The mean absolute difference between the two windows at the final position (in
    /// the images' units; OpenCV's `err`), NaN when not tracked.
    pub error: f32,
}

/// The window of an image around a sub-pixel centre, read bilinearly, the image's edge
/// pixels repeated past it (a window may hang over the border; its centre may not).
fn sample_clamped(img: ImageView<'_>, row: f64, col: f64) -> f64 {
    let (rows, cols) = (img.rows(), img.cols());
    let r = row.clamp(0.0, (rows - 1) as f64);
    let c = col.clamp(0.0, (cols - 1) as f64);
    let r0 = (r.floor() as usize).min(rows.saturating_sub(2));
    let c0 = (c.floor() as usize).min(cols.saturating_sub(2));
    let (a, b) = (r - r0 as f64, c - c0 as f64);
    let (r1, c1) = ((r0 + 1).min(rows - 1), (c0 + 1).min(cols - 1));
    let px = |r: usize, c: usize| f64::from(img.row(r)[c]);
    (1.0 - a) * ((1.0 - b) * px(r0, c0) + b * px(r0, c1)) + a * ((1.0 - b) * px(r1, c0) + b * px(r1, c1))
}

fn inside(img: ImageView<'_>, row: f64, col: f64) -> bool {
    row >= 0.0 && col >= 0.0 && row <= (img.rows() - 1) as f64 && col <= (img.cols() - 1) as f64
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
/// pixels repeated past the image.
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
    Ok(points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let guess = guesses.map(|g| (f64::from(g[k].row - p.row), f64::from(g[k].col - p.col)));
            track_one(prev, next, (f64::from(p.row), f64::from(p.col)), guess, half, params)
        })
        .collect())
}

fn track_one(
    prev: &Pyramid<'_>,
    next: &Pyramid<'_>,
    u: (f64, f64),
    guess: Option<(f64, f64)>,
    half: isize,
    params: &TrackParams,
) -> Track {
    let lost = |status| Track { row: u.0 as f32, col: u.1 as f32, status, error: f32::NAN };
    let p0 = prev.level(0).expect("a base");
    if !inside(p0, u.0, u.1) {
        return lost(TrackStatus::OutOfImage);
    }
    let side = (2 * half + 1) as usize;
    let area = (side * side) as f64;
    let scale0 = f64::from(1u32 << params.max_level.min(31));
    let mut g = guess.map_or((0.0, 0.0), |(dr, dc)| (dr / scale0, dc / scale0));
    let (mut ip, mut gr, mut gc) = (vec![0.0; side * side], vec![0.0; side * side], vec![0.0; side * side]);
    for level in (0..=params.max_level).rev() {
        let (pi, nj) = (prev.level(level).expect("checked"), next.level(level).expect("checked"));
        let s = f64::from(1u32 << level.min(31));
        let (ur, uc) = (u.0 / s, u.1 / s);
        // the previous window, its gradients by central differences, and G
        let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
        for i in 0..side {
            for j in 0..side {
                let (r, cc) = (ur + (i as isize - half) as f64, uc + (j as isize - half) as f64);
                let v = sample_clamped(pi, r, cc);
                let dr = 0.5 * (sample_clamped(pi, r + 1.0, cc) - sample_clamped(pi, r - 1.0, cc));
                let dc = 0.5 * (sample_clamped(pi, r, cc + 1.0) - sample_clamped(pi, r, cc - 1.0));
                let k = i * side + j;
                (ip[k], gr[k], gc[k]) = (v, dr, dc);
                a += dr * dr;
                b += dr * dc;
                c += dc * dc;
            }
        }
        let det = a * c - b * b;
        let min_eig = 0.5 * ((a + c) - ((a - c) * (a - c) + 4.0 * b * b).sqrt());
        // NaN (a NaN pixel in the window) fails too
        let textured = min_eig / area >= params.min_eigenvalue;
        if !textured || det <= 0.0 {
            return lost(TrackStatus::IllConditioned);
        }
        let mut nu = (0.0f64, 0.0f64);
        for _ in 0..params.max_iterations {
            let (vr, vc) = (ur + g.0 + nu.0, uc + g.1 + nu.1);
            if !inside(nj, vr, vc) {
                return lost(TrackStatus::OutOfImage);
            }
            let (mut er, mut ec) = (0.0, 0.0);
            for i in 0..side {
                for j in 0..side {
                    let k = i * side + j;
                    let jv =
                        sample_clamped(nj, vr + (i as isize - half) as f64, vc + (j as isize - half) as f64);
                    let diff = ip[k] - jv;
                    er += diff * gr[k];
                    ec += diff * gc[k];
                }
            }
            // η = G⁻¹ (er, ec), G = [[a, b], [b, c]] over (row, col)
            let eta = ((c * er - b * ec) / det, (a * ec - b * er) / det);
            nu = (nu.0 + eta.0, nu.1 + eta.1);
            if eta.0 * eta.0 + eta.1 * eta.1 < params.epsilon * params.epsilon {
                break;
            }
        }
        if level > 0 {
            g = (2.0 * (g.0 + nu.0), 2.0 * (g.1 + nu.1));
        } else {
            g = (g.0 + nu.0, g.1 + nu.1);
        }
    }
    let (fr, fc) = (u.0 + g.0, u.1 + g.1);
    let n0 = next.level(0).expect("a base");
    if !(fr.is_finite() && fc.is_finite() && inside(n0, fr, fc)) {
        return lost(TrackStatus::OutOfImage);
    }
    // OpenCV's error: the mean absolute difference of the windows at the end
    let mut err = 0.0;
    for i in 0..side {
        for j in 0..side {
            let (di, dj) = ((i as isize - half) as f64, (j as isize - half) as f64);
            err += (sample_clamped(p0, u.0 + di, u.1 + dj) - sample_clamped(n0, fr + di, fc + dj)).abs();
        }
    }
    Track { row: fr as f32, col: fc as f32, status: TrackStatus::Tracked, error: (err / area) as f32 }
}
