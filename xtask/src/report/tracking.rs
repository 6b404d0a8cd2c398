//! Appendix (beyond the homework): corners of the camera photograph tracked by pyramidal
//! Lucas–Kanade through a synthetic sequence of small warps, and one track filtered by a
//! constant-velocity Kalman filter.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::plot::{Chart, Kind, Series, colors};
use anyhow::{Context, Result};
use image::{Rgb, RgbImage};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use vesta_conv::{Border, Image, Pyramid, sample_bilinear};
use vesta_features::{
    Corner, CornerParams, Selection, TrackParams, TrackStatus, detect_corners, track_features,
};
use vesta_kalman::{ConstantVelocity, FixedKalman, FixedSystem, LinearSystem};

/// Frames in the sequence.
const FRAMES: usize = 40;
/// The side of a (square) frame, in pixels.
const SIDE: usize = 320;
/// Standard deviation of the sensor noise added to each frame (images in `[0, 1]`).
const NOISE: f64 = 0.03;
/// Spectral density `q` of the camera centre's white acceleration, px²/frame³.
const ACCEL: f64 = 2e-4;
/// Rotation per frame (rad) and zoom per frame (fraction).
const TURN: f64 = 1e-4;
const ZOOM: f64 = 2e-4;

/// Where frame `k` looks: its centre in the photograph `(row, col)`, its rotation and its
/// scale (photograph pixels per frame pixel).
#[derive(Clone, Copy)]
struct Pose {
    centre: (f64, f64),
    angle: f64,
    scale: f64,
}

impl Pose {
    /// The photograph position a frame pixel `(r, c)` shows.
    fn to_scene(self, r: f64, c: f64) -> (f64, f64) {
        let h = (SIDE as f64 - 1.0) / 2.0;
        let (dr, dc) = (r - h, c - h);
        let (s, co) = self.angle.sin_cos();
        (self.centre.0 + self.scale * (co * dr - s * dc), self.centre.1 + self.scale * (s * dr + co * dc))
    }

    /// Where a photograph position appears in the frame (the inverse of [`Pose::to_scene`]).
    fn to_frame(self, p: (f64, f64)) -> (f64, f64) {
        let h = (SIDE as f64 - 1.0) / 2.0;
        let (dr, dc) = ((p.0 - self.centre.0) / self.scale, (p.1 - self.centre.1) / self.scale);
        let (s, co) = self.angle.sin_cos();
        (h + co * dr + s * dc, h - s * dr + co * dc)
    }
}

/// The camera's poses: its centre moves with a constant velocity perturbed by white
/// acceleration (the discrete model of `ConstantVelocity` with `dt = 1`), while it turns
/// and zooms out slowly.
fn poses(rng: &mut StdRng) -> Vec<Pose> {
    let mut gauss = || -> f64 { StandardNormal.sample(rng) };
    // w ~ N(0, q [[1/3, 1/2], [1/2, 1]]) per axis, through the Cholesky factor of that matrix
    let (l11, l21, l22) = ((1.0f64 / 3.0).sqrt(), 3f64.sqrt() / 2.0, 0.5);
    let (mut p, mut v) = ([210.0, 290.0], [1.2, -1.0]);
    (0..FRAMES)
        .map(|k| {
            let pose = Pose { centre: (p[0], p[1]), angle: TURN * k as f64, scale: 1.0 + ZOOM * k as f64 };
            for a in 0..2 {
                let (g1, g2) = (gauss(), gauss());
                p[a] += v[a] + ACCEL.sqrt() * l11 * g1;
                v[a] += ACCEL.sqrt() * (l21 * g1 + l22 * g2);
            }
            pose
        })
        .collect()
}

/// Frame `pose` of the photograph: each pixel reads the photograph bilinearly (the edge
/// pixel past its border), plus Gaussian sensor noise, quantised to 8 bits as a camera's.
/// Frames in which an object passes in front of the filtered corner, hiding it under a
/// uniform disc of [`OCCLUDER`] pixels' radius.
const HIDDEN: std::ops::RangeInclusive<usize> = 20..=25;
const OCCLUDER: f64 = 16.0;

fn render(scene: &Image, pose: Pose, occluder: Option<(f64, f64)>, rng: &mut StdRng) -> Image {
    let (rmax, cmax) = ((scene.rows() - 1) as f64, (scene.cols() - 1) as f64);
    Image::from_fn(SIDE, SIDE, |r, c| {
        let (pr, pc) = pose.to_scene(r as f64, c as f64);
        let hidden = occluder.is_some_and(|(or, oc)| (r as f64 - or).hypot(c as f64 - oc) <= OCCLUDER);
        let v = if hidden {
            0.45
        } else {
            sample_bilinear(scene.view(), pr.clamp(0.0, rmax), pc.clamp(0.0, cmax)).unwrap_or(0.0)
        };
        let g: f64 = StandardNormal.sample(rng);
        let noisy = f64::from(v) + NOISE * g;
        ((noisy * 255.0).round().clamp(0.0, 255.0) / 255.0) as f32
    })
}

/// What the tracker gave the Kalman filter in a frame.
#[derive(Clone, Copy)]
enum Outcome {
    /// A position, used.
    Measured((f64, f64)),
    /// A position whose window differs from the corner's far more than the noise makes it.
    Unlike,
    /// No position: the tracker lost the corner.
    Lost,
}

impl Outcome {
    fn found(self) -> Option<(f64, f64)> {
        match self {
            Outcome::Measured(z) => Some(z),
            _ => None,
        }
    }
}

/// A track: where the tracker put the corner in each frame until it was lost.
struct Path {
    /// The corner's photograph position (from frame 0), for the truth.
    scene: (f64, f64),
    /// Positions found, one per frame from frame 0.
    found: Vec<(f64, f64)>,
    /// The frame and status with which it was lost, if it was.
    lost: Option<(usize, TrackStatus)>,
}

/// `x` as `m \cdot 10^{e}` for a formula, three significant digits.
fn sci(x: f64) -> String {
    let e = x.abs().log10().floor() as i32;
    format!("{:.2} \\cdot 10^{{{e}}}", x / 10f64.powi(e))
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Draws a line of `color` between two points (scaled image coordinates).
fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), color: Rgb<u8>) {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let (r, c) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        let (x, y) = (c.round(), r.round());
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, color);
        }
    }
}

/// The last frame, enlarged `zoom` times, with every track drawn over it: the path of a
/// corner still tracked in green ending in a red dot, a lost one in orange, and the
/// `filtered` path in blue.
fn draw_tracks(frame: &Image, paths: &[Path], filtered: &[(f64, f64)], zoom: u32) -> RgbImage {
    let mut out = RgbImage::from_fn(frame.cols() as u32 * zoom, frame.rows() as u32 * zoom, |x, y| {
        let v = frame.get((y / zoom) as usize, (x / zoom) as usize).unwrap_or(0.0);
        let v = (v.clamp(0.0, 1.0) * 200.0 + 30.0).round() as u8; // dimmed, so the tracks show
        Rgb([v, v, v])
    });
    let z = f64::from(zoom);
    let at = |p: (f64, f64)| (p.0 * z + z / 2.0 - 0.5, p.1 * z + z / 2.0 - 0.5);
    for w in filtered.windows(2) {
        for d in [-1.0, 0.0, 1.0] {
            line(&mut out, (at(w[0]).0 + d, at(w[0]).1), (at(w[1]).0 + d, at(w[1]).1), Rgb([40, 120, 255]));
        }
    }
    for path in paths {
        let color = if path.lost.is_some() { Rgb([255, 150, 20]) } else { Rgb([40, 220, 60]) };
        for w in path.found.windows(2) {
            line(&mut out, at(w[0]), at(w[1]), color);
        }
        if path.lost.is_none()
            && let Some(&end) = path.found.last()
        {
            let (r, c) = at(end);
            for dr in -2i32..=2 {
                for dc in -2i32..=2 {
                    if dr * dr + dc * dc <= 5 {
                        let (x, y) = ((c + f64::from(dc)).round(), (r + f64::from(dr)).round());
                        if x >= 0.0 && y >= 0.0 && (x as u32) < out.width() && (y as u32) < out.height() {
                            out.put_pixel(x as u32, y as u32, Rgb([230, 30, 30]));
                        }
                    }
                }
            }
        }
    }
    out
}

pub(crate) fn run(ctx: &mut Ctx, scene: &Image) -> Result<Vec<Block>> {
    let mut b = vec![heading(2, "Appendix (beyond the homework): features tracked, and a track filtered")];
    b.push(para(
        "Problem 1 finds corners in one image and Problem 4 filters a moving point; a robot's camera joins the two. \
         This appendix tracks the corners of the camera photograph through a synthetic sequence of frames with \
         `vesta_features::track_features` (pyramidal Lucas–Kanade, Bouguet's algorithm, as OpenCV's \
         `calcOpticalFlowPyrLK`), then runs `vesta_kalman`'s Kalman filter on one of the tracks. It is not part of \
         the homework's answers.",
    ));
    b.push(para(format!(
        "The sequence: {FRAMES} frames of {SIDE}×{SIDE} pixels, each a view of the photograph whose centre drifts \
         with a constant velocity perturbed by white acceleration (spectral density $q = {ACCEL}$ px²/frame³), \
         turning by {:.3}° and zooming out by {:.2} % per frame: each frame is a small warp of the one before, \
         and the whole sequence is known, so every corner's true position in every frame is too. Each frame reads \
         the photograph bilinearly, adds Gaussian noise of σ = {NOISE} (7.7 grey levels) and is stored in 8 bits, \
         as a camera's frames are.",
        TURN.to_degrees(),
        100.0 * ZOOM
    )));
    let mut rng = StdRng::seed_from_u64(ctx.seed ^ 0x7A);
    let truth_poses = poses(&mut rng);
    let first_frame = render(scene, truth_poses[0], None, &mut rng);
    let selection = Selection { max_corners: Some(120), min_distance: 12.0, ..Selection::default() };
    let corners = detect_corners(
        &first_frame,
        &CornerParams { selection, ..CornerParams::default() },
        Border::Reflect101,
    )
    .context("corners of the first frame")?;
    // the corner the Kalman filter follows: the one nearest the centre of the first frame
    let h = (SIDE as f64 - 1.0) / 2.0;
    let chosen = (0..corners.len())
        .min_by(|&i, &j| {
            let d = |c: &Corner| (f64::from(c.row) - h).hypot(f64::from(c.col) - h);
            d(&corners[i]).total_cmp(&d(&corners[j]))
        })
        .context("the first frame has no corners")?;
    let chosen_scene =
        truth_poses[0].to_scene(f64::from(corners[chosen].row), f64::from(corners[chosen].col));
    let mut frames = vec![first_frame];
    for (k, &pose) in truth_poses.iter().enumerate().skip(1) {
        let occluder = HIDDEN.contains(&k).then(|| pose.to_frame(chosen_scene));
        frames.push(render(scene, pose, occluder, &mut rng));
    }
    let params = TrackParams { forward_backward: Some(0.5), ..TrackParams::default() };
    let mut paths: Vec<Path> = corners
        .iter()
        .map(|c| Path {
            scene: truth_poses[0].to_scene(f64::from(c.row), f64::from(c.col)),
            found: vec![(f64::from(c.row), f64::from(c.col))],
            lost: None,
        })
        .collect();
    let mut frame1_errors = vec![None; paths.len()];
    let mut prev = Pyramid::build(frames[0].view(), params.max_level, Border::Reflect101)?;
    for (k, frame) in frames.iter().enumerate().skip(1) {
        let next = Pyramid::build(frame.view(), params.max_level, Border::Reflect101)?;
        let alive: Vec<usize> = (0..paths.len()).filter(|&i| paths[i].lost.is_none()).collect();
        let points: Vec<Corner> = alive
            .iter()
            .map(|&i| {
                let &(row, col) = paths[i].found.last().expect("a track starts with its corner");
                Corner { row: row as f32, col: col as f32, response: 0.0 }
            })
            .collect();
        let tracks = track_features(&prev, &next, &points, None, &params)?;
        for (&i, t) in alive.iter().zip(&tracks) {
            if k == 1 && t.status == TrackStatus::Tracked {
                frame1_errors[i] = Some(f64::from(t.error));
            }
            if t.status == TrackStatus::Tracked {
                paths[i].found.push((f64::from(t.row), f64::from(t.col)));
            } else {
                paths[i].lost = Some((k, t.status));
            }
        }
        prev = next;
    }
    let error_at = |p: &Path, k: usize| {
        let (tr, tc) = truth_poses[k].to_frame(p.scene);
        let (fr, fc) = p.found[k];
        (fr - tr).hypot(fc - tc)
    };
    let survivors: Vec<&Path> = paths.iter().filter(|p| p.lost.is_none()).collect();
    let count = |s: TrackStatus| paths.iter().filter(|p| p.lost.is_some_and(|(_, st)| st == s)).count();
    let (out_of_image, ill, inconsistent) = (
        count(TrackStatus::OutOfImage),
        count(TrackStatus::IllConditioned),
        count(TrackStatus::Inconsistent),
    );
    let first_errors: Vec<f64> = paths.iter().filter(|p| p.found.len() > 1).map(|p| error_at(p, 1)).collect();
    let (med_first, med_last) =
        (median(first_errors), median(survivors.iter().map(|p| error_at(p, FRAMES - 1)).collect()));
    let per_frame: Vec<(f64, f64, f64)> = (0..FRAMES)
        .map(|k| {
            let mut e: Vec<f64> =
                paths.iter().filter(|p| p.found.len() > k).map(|p| error_at(p, k)).collect();
            e.sort_by(f64::total_cmp);
            let q =
                |f: f64| e.get(((e.len() as f64 - 1.0) * f).round() as usize).copied().unwrap_or(f64::NAN);
            (k as f64, q(0.5), q(0.9))
        })
        .collect();

    // the figure of all tracks goes here; it is drawn once the filter has run
    let figure_at = b.len();
    b.push(para(format!(
        "Each frame's corners are tracked into the next with OpenCV's defaults (21×21 windows, 3 pyramid levels, 30 \
         iterations, ε = 0.01 px) and a forward–backward check: a point tracked back that does not return within \
         0.5 px is dropped. Chained from frame to frame, each step's error is carried into the next; against the true positions the \
         median error is {med_first:.3} px after one frame and {med_last:.3} px after {}.",
        FRAMES - 1
    )));
    let chart = Chart::new("Tracking error against the true positions", "frame", "error (px)")
        .with(Series::new(
            "median",
            colors::ESTIMATE,
            Kind::Line(per_frame.iter().map(|e| (e.0, e.1)).collect()),
        ))
        .with(Series::new(
            "90th percentile",
            colors::BOUND,
            Kind::Dashed(per_frame.iter().map(|e| (e.0, e.2)).collect()),
        ));
    let errors_png = ctx.chart(&chart, "appendix_track_errors")?;
    b.push(figure(
        &errors_png,
        "The error of the tracked positions over the frames, over every corner still tracked",
    ));

    let chosen = &paths[chosen];
    // the tracker's one-frame error, measured on every other corner: the measurement noise
    let others: Vec<f64> = paths
        .iter()
        .filter(|p| !std::ptr::eq(*p, chosen) && p.found.len() > 1)
        .flat_map(|p| {
            let (tr, tc) = truth_poses[1].to_frame(p.scene);
            [p.found[1].0 - tr, p.found[1].1 - tc]
        })
        .collect();
    let r = others.iter().map(|e| e * e).sum::<f64>() / others.len() as f64;
    // and the windows' typical difference (OpenCV's error) after one frame
    let typical = median(
        frame1_errors
            .iter()
            .zip(&paths)
            .filter(|(_, p)| !std::ptr::eq(*p, chosen))
            .filter_map(|(e, _)| *e)
            .collect(),
    );
    let system: FixedSystem<4, 2, 0> =
        FixedSystem::try_from(&LinearSystem::constant_velocity(&ConstantVelocity {
            dt: 1.0,
            accel_psd: ACCEL,
            meas_var: r,
            ..ConstantVelocity::default()
        })?)?;
    let z0 = chosen.found[0];
    let mut kf = FixedKalman::<4, 2, 0>::new(
        [z0.0, z0.1, 0.0, 0.0],
        [[r, 0.0, 0.0, 0.0], [0.0, r, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 4.0]],
    )?;
    // each frame: predict, track the first frame's window from the prediction, update
    let first = Pyramid::build(frames[0].view(), params.max_level, Border::Reflect101)?;
    let corner = [Corner { row: z0.0 as f32, col: z0.1 as f32, response: 0.0 }];
    let one = TrackParams { forward_backward: None, ..params };
    let mut measured = vec![Outcome::Measured(z0)];
    let mut filtered = vec![*kf.mean()];
    let mut nis = Vec::new();
    for frame in &frames[1..] {
        kf.predict(&system, &[])?;
        let m = kf.mean();
        let guess = [Corner { row: m[0] as f32, col: m[1] as f32, response: 0.0 }];
        let next = Pyramid::build(frame.view(), params.max_level, Border::Reflect101)?;
        let t = track_features(&first, &next, &corner, Some(&guess), &one)?[0];
        let z = (f64::from(t.row), f64::from(t.col));
        // a NaN error is unlike too
        let alike = f64::from(t.error) <= 2.0 * typical;
        let outcome = if t.status != TrackStatus::Tracked {
            Outcome::Lost
        } else if alike {
            nis.push(kf.update(&system, &[z.0, z.1])?.nis);
            Outcome::Measured(z)
        } else {
            // the window found no longer looks like the corner's: something covers it
            Outcome::Unlike
        };
        measured.push(outcome);
        filtered.push(*kf.mean());
    }
    let truth: Vec<(f64, f64)> = (0..FRAMES).map(|k| truth_poses[k].to_frame(chosen.scene)).collect();
    // from frame 10 on, once the filter's velocity has settled
    let settle = 10;
    let rmse = |e: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = e.collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    let off = |a: (f64, f64), k: usize| (a.0 - truth[k].0).hypot(a.1 - truth[k].1);
    // compared over the frames where the corner was measured (the chained track's until it was lost)
    let used: Vec<usize> = (settle..FRAMES).filter(|&k| measured[k].found().is_some()).collect();
    let pos_chain = rmse(&mut (settle..chosen.found.len()).map(|k| off(chosen.found[k], k)));
    let pos_meas = rmse(&mut used.iter().filter_map(|&k| measured[k].found().map(|z| off(z, k))));
    let pos_filt = rmse(&mut used.iter().map(|&k| off((filtered[k][0], filtered[k][1]), k)));
    // the true velocity in frame k: the motion to frame k + 1 (the model's x_{k+1} = x_k + v_k)
    let vel_true = |k: usize| (truth[k + 1].0 - truth[k].0, truth[k + 1].1 - truth[k].1);
    let vel_off = |d: (f64, f64), k: usize| {
        let (tr, tc) = vel_true(k);
        (d.0 - tr).hypot(d.1 - tc)
    };
    let diff = |p: &dyn Fn(usize) -> Option<(f64, f64)>, k: usize| {
        Some((p(k + 1)?.0 - p(k)?.0, p(k + 1)?.1 - p(k)?.1))
    };
    let chain_at = |k: usize| chosen.found.get(k).copied();
    let meas_at = |k: usize| measured[k].found();
    let vel_chain = rmse(&mut (settle..FRAMES - 1).filter_map(|k| diff(&chain_at, k).map(|d| vel_off(d, k))));
    let vel_meas = rmse(&mut (settle..FRAMES - 1).filter_map(|k| diff(&meas_at, k).map(|d| vel_off(d, k))));
    let vel_filt = rmse(
        &mut (settle..FRAMES - 1)
            .filter(|&k| diff(&meas_at, k).is_some())
            .map(|k| vel_off((filtered[k][2], filtered[k][3]), k)),
    );
    let found = measured.iter().filter(|m| m.found().is_some()).count();
    let unlike = measured.iter().filter(|m| matches!(m, Outcome::Unlike)).count();
    let lost = measured.iter().filter(|m| matches!(m, Outcome::Lost)).count();
    // while hidden, the filter coasts on its prediction; after, the tracker finds the corner again
    let coast = HIDDEN.map(|k| off((filtered[k][0], filtered[k][1]), k)).fold(0.0f64, f64::max);
    let missed_hidden = HIDDEN.filter(|&k| measured[k].found().is_none()).count();
    let after = (HIDDEN.end() + 1..FRAMES).filter(|&k| measured[k].found().is_some()).count();
    let chain_lost = chosen.lost.map_or(FRAMES, |(k, _)| k);
    let mean_nis = nis.iter().sum::<f64>() / nis.len() as f64;
    let filtered_path: Vec<(f64, f64)> = filtered.iter().map(|m| (m[0], m[1])).collect();
    let drawn = draw_tracks(&frames[FRAMES - 1], &paths, &filtered_path, 2);
    ctx.rgb(&drawn, "appendix_tracks.png")?;
    b.insert(figure_at, figure(
        "appendix_tracks.png",
        format!(
            "The last frame (enlarged 2×) with the {} corners of the first frame tracked frame to frame: {} followed \
             through all {FRAMES} frames (green, a red dot where each ends), {} lost (orange: {out_of_image} left the \
             image, {inconsistent} failed the forward–backward check, {ill} ill-conditioned), and in blue the Kalman filter's estimate of the corner nearest the centre, hidden in \
             frames {}–{} (below)",
            paths.len(),
            survivors.len(),
            paths.len() - survivors.len(),
            HIDDEN.start(),
            HIDDEN.end()
        ),
    ));

    b.push(heading(3, "One track through a Kalman filter"));
    b.push(para(format!(
        "The corner nearest the centre of the first frame, at ({:.1}, {:.1}), is followed by a constant-velocity \
         Kalman filter (Problem 4's equations 26–29, in the Joseph form) on its two image coordinates, with the \
         model the camera's motion was drawn from and $\\Delta t$ = 1 frame:",
        z0.0, z0.1
    )));
    b.push(math(
        "x_{k+1} = \\begin{bmatrix} I & I \\\\ 0 & I \\end{bmatrix} x_k + w_k, \\quad w_k \\sim \\mathcal N\\left(0, q \\begin{bmatrix} I/3 & I/2 \\\\ I/2 & I \\end{bmatrix}\\right), \\qquad y_k = \\begin{bmatrix} I & 0 \\end{bmatrix} x_k + v_k, \\quad v_k \\sim \\mathcal N(0, r I)",
    ));
    b.push(para(format!(
        "A chained track carries each step's error into the next, where the filter expects independent errors, and \
         it cannot outlast the corner being hidden. So in each frame the filter predicts where the corner is, and the \
         tracker looks for the first frame's window there (the prediction is its initial guess, as OpenCV's \
         `OPTFLOW_USE_INITIAL_FLOW`), so that a measurement's error is that frame's alone. A position is used only \
         when its window looks like the corner's: OpenCV's error (the windows' mean absolute difference) at most \
         twice its typical value, {:.4}, the median over the other corners after one frame. The measurement variance $r = {}$ px² is the tracker's one-frame error, measured on the {} other \
         corners against their true positions (a calibration a robot would make once).",
        typical,
        sci(r),
        others.len() / 2
    )));
    let (h0, h1) = (HIDDEN.start(), HIDDEN.end());
    b.push(para(format!(
        "In frames {h0}–{h1} an object passes in front of the corner (a uniform disc of {OCCLUDER} px radius). The \
         chained track is lost at frame {chain_lost}, as the figure of all tracks shows. The filter coasts on its \
         prediction instead: in {missed_hidden} of those {} frames the tracker lost the corner or found a window \
         unlike it, the estimate stayed within {coast:.2} px of the truth, and from frame {} on the tracker, started \
         from the prediction, found the corner again in {after} of {} frames. Over the whole sequence {found} \
         positions were used, {unlike} were unlike the corner and {lost} were lost. The errors from frame {settle} \
         on (once the filter's velocity has settled), over the frames where the corner was measured:",
        HIDDEN.count(),
        h1 + 1,
        FRAMES - h1 - 1
    )));
    b.push(Block::Table(
        vec![
            "RMSE from frame 10".into(),
            "chained track".into(),
            "first frame's window".into(),
            "Kalman filter".into(),
        ],
        vec![
            vec![
                "position (px)".into(),
                format!("{pos_chain:.4}"),
                format!("{pos_meas:.4}"),
                format!("{pos_filt:.4}"),
            ],
            vec![
                "velocity (px/frame; the trackers': successive differences)".into(),
                format!("{vel_chain:.4}"),
                format!("{vel_meas:.4}"),
                format!("{vel_filt:.4}"),
            ],
        ],
    ));
    b.push(para(format!(
        "The filter's velocity error is {:.2} times that of the measurements' successive differences. Its position is \
         about as good as the measurements', not better: on this photograph the tracker's error after a frame is \
         mostly a bias that changes slowly with the corner's sub-pixel position (the photograph's finest detail, read \
         between its pixels; see `tests/track.rs`), and a filter averages away only what is independent from frame \
         to frame. What it adds is the velocity, the prediction that seeds the tracker, and the frames bridged.",
        vel_filt / vel_meas
    )));
    let per_k = |f: &dyn Fn(usize) -> Option<f64>, n: usize| {
        (0..n).filter_map(|k| f(k).map(|v| (k as f64, v))).collect::<Vec<_>>()
    };
    let chart =
        Chart::new("The filtered track: position error", "frame", "distance to the true position (px)")
            .with(Series::new(
                "chained track",
                colors::BOUND,
                Kind::Dashed(per_k(&|k| chosen.found.get(k).map(|&f| off(f, k)), FRAMES)),
            ))
            .with(Series::new(
                "first frame's window, from the prediction",
                colors::MEASURED,
                Kind::Points(per_k(&|k| measured[k].found().map(|z| off(z, k)), FRAMES), 3),
            ))
            .with(Series::new(
                "Kalman filter",
                colors::ESTIMATE,
                Kind::Line(per_k(&|k| Some(off((filtered[k][0], filtered[k][1]), k)), FRAMES)),
            ));
    let pos_png = ctx.chart(&chart, "appendix_track_position")?;
    b.push(figure(
        &pos_png,
        "The one track's distance to its true position in each frame: chained from frame to frame, measured from the \
         first frame's window, and filtered",
    ));
    let chart = Chart::new(
        "The filtered track: velocity along the rows and the columns",
        "frame",
        "velocity (px/frame)",
    )
    .with(
        Series::new("true (rows)", colors::TRUTH, Kind::Line(per_k(&|k| Some(vel_true(k).0), FRAMES - 1)))
            .width(4),
    )
    .with(Series::new(
        "true (columns)",
        colors::TRUTH,
        Kind::Dashed(per_k(&|k| Some(vel_true(k).1), FRAMES - 1)),
    ))
    .with(Series::new(
        "measurements' differences",
        colors::MEASURED,
        Kind::Points(
            (0..FRAMES - 1)
                .filter_map(|k| diff(&meas_at, k).map(|d| (k, d)))
                .flat_map(|(k, d)| [(k as f64, d.0), (k as f64, d.1)])
                .collect(),
            3,
        ),
    ))
    .with(Series::new(
        "Kalman (rows)",
        colors::ESTIMATE,
        Kind::Line(per_k(&|k| Some(filtered[k][2]), FRAMES)),
    ))
    .with(Series::new(
        "Kalman (columns)",
        colors::SMOOTHED,
        Kind::Line(per_k(&|k| Some(filtered[k][3]), FRAMES)),
    ));
    let vel_png = ctx.chart(&chart, "appendix_track_velocity")?;
    b.push(figure(
        &vel_png,
        format!(
            "Velocity of the filtered track: the truth, the measurements' frame-to-frame differences and the filter's \
             estimate (mean NIS {mean_nis:.2} over {} updates; 2 expected)",
            nis.len()
        ),
    ));

    ctx.at_least(
        "Appendix (tracking): corners tracked through every frame (fraction)",
        survivors.len() as f64 / paths.len() as f64,
        0.75,
    );
    ctx.at_most("Appendix (tracking): median error after one frame (px)", med_first, 0.1);
    ctx.at_most(
        &format!("Appendix (tracking): median error after {} frames (px)", FRAMES - 1),
        med_last,
        0.5,
    );
    ctx.at_most(
        "Appendix (tracking): frame where the hidden corner's chained track is lost",
        chain_lost as f64,
        *HIDDEN.end() as f64,
    );
    ctx.at_most(
        "Appendix (tracking): largest error of the filter while the corner is hidden (px)",
        coast,
        1.0,
    );
    ctx.at_least(
        "Appendix (tracking): frames after the occlusion where the corner is found again",
        after as f64,
        (FRAMES - HIDDEN.end() - 2) as f64,
    );
    ctx.check(
        "Appendix (tracking): filtered velocity RMSE over the measurements' differences",
        vel_filt / vel_meas,
        "< 1",
        vel_filt < vel_meas,
    );
    Ok(b)
}
