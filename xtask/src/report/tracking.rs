//! Appendix (beyond the homework): corners of the camera photograph tracked by pyramidal
//! Lucas–Kanade through a synthetic sequence of small warps, and one track filtered by a
//! constant-velocity Kalman filter.

use super::Ctx;
use super::doc::{Block, figure, heading, math, para};
use super::plot::{Chart, Kind, Series, colors};
use anyhow::{Context, Result};
use image::{Rgb, RgbImage};
use plotters::style::RGBColor;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use vesta_conv::{Border, Image, Pyramid, sample_bilinear};
use vesta_features::{
    Corner, CornerParams, Selection, TrackParams, TrackStatus, detect_corners, track_features,
};
use vesta_kalman::{ConstantVelocity, FixedKalman, FixedSystem, LinearSystem, chi_square_quantile};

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

/// Frames in which the filtered corner is hidden under a uniform disc of [`OCCLUDER`]
/// pixels' radius.
const HIDDEN: std::ops::RangeInclusive<usize> = 20..=25;
/// The occluding disc's radius: it covers the corner's whole window.
const OCCLUDER: f64 = 16.0;

/// Frame `pose` of the photograph: each pixel reads the photograph bilinearly (the edge
/// pixel past its border), plus Gaussian sensor noise, quantised to 8 bits as a camera's;
/// with `occluder`, a uniform disc centred there.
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
    /// The frame and the reason it ended, if it did.
    lost: Option<(usize, End)>,
}

/// Why a track ended.
#[derive(Clone, Copy, PartialEq)]
enum End {
    /// The tracker's status.
    Status(TrackStatus),
    /// It came within half a window of the frame's edge, where the window would read the
    /// repeated edge pixels (a fixed pattern a track can lock onto).
    Edge,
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
    // last, so that the chained track of the same corner does not hide it
    for w in filtered.windows(2) {
        for d in [-1.0, 0.0, 1.0] {
            line(&mut out, (at(w[0]).0 + d, at(w[0]).1), (at(w[1]).0 + d, at(w[1]).1), Rgb([40, 120, 255]));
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
         the photograph bilinearly, adds Gaussian noise of σ = {NOISE} ({:.1} grey levels) and is stored in 8 bits, \
         as a camera's frames are.",
        TURN.to_degrees(),
        100.0 * ZOOM,
        NOISE * 255.0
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
    let at0 = |c: &Corner| (f64::from(c.row), f64::from(c.col));
    let chosen = (0..corners.len())
        .min_by(|&i, &j| {
            let d = |c: &Corner| (at0(c).0 - h).hypot(at0(c).1 - h);
            d(&corners[i]).total_cmp(&d(&corners[j]))
        })
        .context("the first frame has no corners")?;
    let chosen_scene = truth_poses[0].to_scene(at0(&corners[chosen]).0, at0(&corners[chosen]).1);
    let mut frames = vec![first_frame];
    for (k, &pose) in truth_poses.iter().enumerate().skip(1) {
        let occluder = HIDDEN.contains(&k).then(|| pose.to_frame(chosen_scene));
        frames.push(render(scene, pose, occluder, &mut rng));
    }
    let params = TrackParams { forward_backward: Some(0.5), ..TrackParams::default() };
    let half = (params.window / 2) as f64;
    let mut paths: Vec<Path> = corners
        .iter()
        .map(|c| Path { scene: truth_poses[0].to_scene(at0(c).0, at0(c).1), found: vec![at0(c)], lost: None })
        .collect();
    let mut frame1_errors = vec![None; paths.len()];
    // every frame's pyramid, built once: the chained tracks and the filtered one read them
    let pyramids: Vec<Pyramid<'_>> = frames
        .iter()
        .map(|f| Pyramid::build(f.view(), params.max_level, Border::Reflect101))
        .collect::<vesta_conv::Result<_>>()?;
    for k in 1..FRAMES {
        let alive: Vec<usize> = (0..paths.len()).filter(|&i| paths[i].lost.is_none()).collect();
        let points: Vec<Corner> = alive
            .iter()
            .map(|&i| {
                let &(row, col) = paths[i].found.last().expect("a track starts with its corner");
                Corner { row: row as f32, col: col as f32, response: 0.0 }
            })
            .collect();
        let tracks = track_features(&pyramids[k - 1], &pyramids[k], &points, None, &params)?;
        for (&i, t) in alive.iter().zip(&tracks) {
            let (r, c) = (f64::from(t.row), f64::from(t.col));
            let edge = SIDE as f64 - 1.0 - half;
            if t.status != TrackStatus::Tracked {
                paths[i].lost = Some((k, End::Status(t.status)));
            } else if !(half..=edge).contains(&r) || !(half..=edge).contains(&c) {
                paths[i].lost = Some((k, End::Edge));
            } else {
                if k == 1 {
                    frame1_errors[i] = Some(f64::from(t.error));
                }
                paths[i].found.push((r, c));
            }
        }
    }
    let error_at = |p: &Path, k: usize| {
        let (tr, tc) = truth_poses[k].to_frame(p.scene);
        let (fr, fc) = p.found[k];
        (fr - tr).hypot(fc - tc)
    };
    // the chosen corner and its neighbours, whose windows the occluder covers too, are left
    // out of the statistics of the tracker alone
    let reach = OCCLUDER + half * std::f64::consts::SQRT_2 + 2.0;
    let near = |i: usize| {
        let (a, c) = (at0(&corners[i]), at0(&corners[chosen]));
        (a.0 - c.0).hypot(a.1 - c.1) <= reach
    };
    let others: Vec<&Path> = (0..paths.len()).filter(|&i| !near(i)).map(|i| &paths[i]).collect();
    let neighbours = paths.len() - others.len() - 1;
    let survivors: Vec<&Path> = others.iter().copied().filter(|p| p.lost.is_none()).collect();
    let count = |e: End| others.iter().filter(|p| p.lost.is_some_and(|(_, x)| x == e)).count();
    let (out_of_image, ill, inconsistent, edge) = (
        count(End::Status(TrackStatus::OutOfImage)),
        count(End::Status(TrackStatus::IllConditioned)),
        count(End::Status(TrackStatus::Inconsistent)),
        count(End::Edge),
    );
    let first_errors: Vec<f64> =
        others.iter().filter(|p| p.found.len() > 1).map(|p| error_at(p, 1)).collect();
    let last_errors: Vec<f64> = survivors.iter().map(|p| error_at(p, FRAMES - 1)).collect();
    let worst_last = last_errors.iter().copied().fold(0.0f64, f64::max);
    let astray = last_errors.iter().filter(|&&e| e > 1.0).count();
    let (med_first, med_last) = (median(first_errors), median(last_errors));
    let per_frame: Vec<(f64, f64, f64)> = (0..FRAMES)
        .map(|k| {
            let mut e: Vec<f64> =
                others.iter().filter(|p| p.found.len() > k).map(|p| error_at(p, k)).collect();
            e.sort_by(f64::total_cmp);
            let q =
                |f: f64| e.get(((e.len() as f64 - 1.0) * f).round() as usize).copied().unwrap_or(f64::NAN);
            (k as f64, q(0.5), q(0.9))
        })
        .collect();

    // the figure of all tracks goes here; it is drawn once the filter has run
    let figure_at = b.len();
    b.push(para(format!(
        "Each frame's corners are tracked into the next with OpenCV's defaults ({w}×{w} windows, the image and {l} \
         levels above it, at most {it} iterations, ε = {eps} px) and a forward–backward check: a point tracked back \
         that does not return within {fb} px is dropped. A point that comes within half a window of the frame's edge \
         is dropped too, as its window would read the edge pixels repeated past the border, a fixed pattern a track \
         can lock onto. Chained from frame to frame, each step's error is carried into the next. Leaving out the \
         filtered corner and its {neighbours} neighbours, whose windows the occluder below covers too: {} of {} \
         corners were followed through every frame ({edge} reached the edge, {out_of_image} left the image, \
         {inconsistent} failed the forward–backward check, {ill} were ill-conditioned); against the true positions \
         the median error is {med_first:.3} px after one frame and {med_last:.3} px after {}, and the largest after \
         {} frames is {worst_last:.3} px ({astray} more than 1 px off).",
        survivors.len(),
        others.len(),
        FRAMES - 1,
        FRAMES - 1,
        w = params.window,
        l = params.max_level,
        it = params.max_iterations,
        eps = params.epsilon,
        fb = params.forward_backward.unwrap_or(f64::NAN),
    )));
    let chart = Chart::new("Chained tracking: error against the true positions", "frame", "error (px)")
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
        "Chained tracking: the median and 90th percentile of the error over the corners still tracked at each frame \
         (the filtered corner and its neighbours left out); frame 0 is the detected corner itself",
    ));

    let chosen_path = &paths[chosen];
    // the tracker's one-frame error, measured on the other corners: the measurement noise
    let others_first: Vec<f64> = others
        .iter()
        .filter(|p| p.found.len() > 1)
        .flat_map(|p| {
            let (tr, tc) = truth_poses[1].to_frame(p.scene);
            [p.found[1].0 - tr, p.found[1].1 - tc]
        })
        .collect();
    let r = others_first.iter().map(|e| e * e).sum::<f64>() / others_first.len() as f64;
    // and the windows' typical difference (OpenCV's error) after one frame
    let typical = median((0..paths.len()).filter(|&i| !near(i)).filter_map(|i| frame1_errors[i]).collect());
    let system: FixedSystem<4, 2, 0> =
        FixedSystem::try_from(&LinearSystem::constant_velocity(&ConstantVelocity {
            dt: 1.0,
            accel_psd: ACCEL,
            meas_var: r,
            ..ConstantVelocity::default()
        })?)?;
    let z0 = chosen_path.found[0];
    let mut kf = FixedKalman::<4, 2, 0>::new(
        [z0.0, z0.1, 0.0, 0.0],
        [[r, 0.0, 0.0, 0.0], [0.0, r, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 4.0]],
    )?;
    // each frame: predict, track the first frame's window from the prediction, update
    let corner = [Corner { row: z0.0 as f32, col: z0.1 as f32, response: 0.0 }];
    let one = TrackParams { forward_backward: None, ..params };
    let mut measured = vec![Outcome::Measured(z0)];
    let mut filtered = vec![(*kf.mean(), *kf.cov())];
    let mut nis = Vec::new();
    for next in &pyramids[1..] {
        kf.predict(&system, &[])?;
        let m = kf.mean();
        let guess = [Corner { row: m[0] as f32, col: m[1] as f32, response: 0.0 }];
        let t = track_features(&pyramids[0], next, &corner, Some(&guess), &one)?[0];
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
        filtered.push((*kf.mean(), *kf.cov()));
    }
    let truth: Vec<(f64, f64)> = (0..FRAMES).map(|k| truth_poses[k].to_frame(chosen_scene)).collect();
    let settle = 10;
    let rmse = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let off = |a: (f64, f64), k: usize| (a.0 - truth[k].0).hypot(a.1 - truth[k].1);
    let est = |k: usize| (filtered[k].0[0], filtered[k].0[1]);
    let chain_len = chosen_path.found.len();
    // the frames compared: from `settle` on, where the first frame's window was measured
    let used: Vec<usize> = (settle..FRAMES).filter(|&k| measured[k].found().is_some()).collect();
    let common: Vec<usize> = used.iter().copied().filter(|&k| k < chain_len).collect();
    let meas_off = |k: usize| off(measured[k].found().expect("a used frame"), k);
    let pos = |f: &dyn Fn(usize) -> f64, ks: &[usize]| rmse(&ks.iter().map(|&k| f(k)).collect::<Vec<_>>());
    let (pos_chain_c, pos_meas_c, pos_filt_c) = (
        pos(&|k| off(chosen_path.found[k], k), &common),
        pos(&meas_off, &common),
        pos(&|k| off(est(k), k), &common),
    );
    let (pos_meas, pos_filt) = (pos(&meas_off, &used), pos(&|k| off(est(k), k), &used));
    // the true velocity in frame k: the motion to frame k + 1 (the model's x_{k+1} = x_k + v_k)
    let vel_true = |k: usize| (truth[k + 1].0 - truth[k].0, truth[k + 1].1 - truth[k].1);
    let vel_off = |d: (f64, f64), k: usize| (d.0 - vel_true(k).0).hypot(d.1 - vel_true(k).1);
    let meas_diff = |k: usize| {
        let (a, b) = (measured[k].found()?, measured[k + 1].found()?);
        Some((b.0 - a.0, b.1 - a.1))
    };
    let vel_frames: Vec<usize> = (settle..FRAMES - 1).filter(|&k| meas_diff(k).is_some()).collect();
    let vel_meas = pos(&|k| vel_off(meas_diff(k).expect("both measured"), k), &vel_frames);
    let vel_filt = pos(&|k| vel_off((filtered[k].0[2], filtered[k].0[3]), k), &vel_frames);
    // the filter's own account of its position error, against the truth: eᵀ Σ⁻¹ e
    let nees: Vec<f64> = used
        .iter()
        .map(|&k| {
            let (m, p) = &filtered[k];
            let e = (m[0] - truth[k].0, m[1] - truth[k].1);
            let det = p[0][0] * p[1][1] - p[0][1] * p[1][0];
            (p[1][1] * e.0 * e.0 - 2.0 * p[0][1] * e.0 * e.1 + p[0][0] * e.1 * e.1) / det
        })
        .collect();
    let mean_nees = nees.iter().sum::<f64>() / nees.len() as f64;
    let mean_nis = nis.iter().sum::<f64>() / nis.len() as f64;
    let (nis_lo, nis_hi) = (
        chi_square_quantile(2 * nis.len(), 0.025)? / nis.len() as f64,
        chi_square_quantile(2 * nis.len(), 0.975)? / nis.len() as f64,
    );
    // how alike the measurement errors of successive frames are
    let errs: Vec<Option<(f64, f64)>> =
        (0..FRAMES).map(|k| measured[k].found().map(|z| (z.0 - truth[k].0, z.1 - truth[k].1))).collect();
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 1..FRAMES - 1 {
        if let (Some(a), Some(c)) = (errs[k], errs[k + 1]) {
            sxy += a.0 * c.0 + a.1 * c.1;
            sxx += a.0 * a.0 + a.1 * a.1;
            syy += c.0 * c.0 + c.1 * c.1;
        }
    }
    let lag1 = sxy / (sxx * syy).sqrt();
    let found = measured.iter().skip(1).filter(|m| m.found().is_some()).count();
    let unlike = measured.iter().filter(|m| matches!(m, Outcome::Unlike)).count();
    let lost = measured.iter().filter(|m| matches!(m, Outcome::Lost)).count();
    // while hidden, the filter coasts on its prediction; after, the tracker finds the corner again
    let coast = HIDDEN.map(|k| off(est(k), k)).fold(0.0f64, f64::max);
    let missed_hidden = HIDDEN.filter(|&k| measured[k].found().is_none()).count();
    let missed_elsewhere =
        (1..FRAMES).filter(|k| !HIDDEN.contains(k) && measured[*k].found().is_none()).count();
    let after = HIDDEN.end() + 2..FRAMES;
    let worst_after = after.clone().map(|k| off(est(k), k)).fold(0.0f64, f64::max);
    let chain_lost = chosen_path.lost.map_or(FRAMES, |(k, _)| k);

    let filtered_path: Vec<(f64, f64)> = (0..FRAMES).map(est).collect();
    let drawn = draw_tracks(&frames[FRAMES - 1], &paths, &filtered_path, 2);
    ctx.rgb(&drawn, "appendix_tracks.png")?;
    b.insert(
        figure_at,
        figure(
            "appendix_tracks.png",
            format!(
                "The last frame (enlarged 2×) with the {} corners of the first frame tracked frame to frame: in green \
                 those followed through all {FRAMES} frames (a red dot where each ends), in orange those dropped, and \
                 in blue the Kalman filter's estimate of the corner nearest the centre, hidden in frames {}–{} \
                 (below); its own chained track, in orange under the blue, ends there",
                paths.len(),
                HIDDEN.start(),
                HIDDEN.end()
            ),
        ),
    );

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
        "A chained track carries each step's error into the next, and it cannot outlast the corner being hidden. So \
         in each frame the filter predicts where the corner is, and the tracker looks for the first frame's window \
         there (the prediction is its initial guess, as OpenCV's `OPTFLOW_USE_INITIAL_FLOW`): the errors of these \
         measurements do not accumulate. A position is used only when its window looks like the corner's: OpenCV's \
         error (the windows' mean absolute difference, in the images' [0, 1] units) at most twice its typical value \
         {typical:.4} ({:.1} grey levels), the median over the other corners after one frame. The measurement \
         variance $r = {}$ px² is the tracker's one-frame error, measured on the other corners against their true \
         positions (a calibration a robot would make once).",
        typical * 255.0,
        sci(r),
    )));
    let (h0, h1) = (HIDDEN.start(), HIDDEN.end());
    b.push(para(format!(
        "In frames {h0}–{h1} a uniform disc of {OCCLUDER} px radius covers the corner's whole window (an occlusion \
         that starts and ends at once; a partial one is not modelled here). The chained track ends at frame \
         {chain_lost}. The filter coasts on its prediction instead: in {missed_hidden} of those {} frames the tracker \
         lost the corner or found a window unlike it, and the estimate stayed within {coast:.2} px of the truth; \
         from frame {} on the tracker, started from the prediction, found the corner again, and from frame {} on \
         the estimate is within {worst_after:.3} px of the truth. Over the {} frames after the first, {found} \
         positions were used, {unlike} were unlike the corner and {lost} were lost.",
        HIDDEN.count(),
        h1 + 1,
        after.start,
        FRAMES - 1
    )));
    b.push(Block::Table(
        vec!["RMSE".into(), "chained track".into(), "first frame's window".into(), "Kalman filter".into()],
        vec![
            vec![
                format!("position (px), the {} frames from {settle} where all three exist", common.len()),
                format!("{pos_chain_c:.4}"),
                format!("{pos_meas_c:.4}"),
                format!("{pos_filt_c:.4}"),
            ],
            vec![
                format!(
                    "position (px), the {} frames from {settle} where the window was measured",
                    used.len()
                ),
                "".into(),
                format!("{pos_meas:.4}"),
                format!("{pos_filt:.4}"),
            ],
            vec![
                format!(
                    "velocity (px/frame), the {} frames from {settle} with two successive measurements",
                    vel_frames.len()
                ),
                "".into(),
                format!("{vel_meas:.4} (successive differences)"),
                format!("{vel_filt:.4}"),
            ],
        ],
    ));
    b.push(para(format!(
        "The filter's velocity error is {:.2} times that of the measurements' successive differences; its position \
         error is {:.2} times the measurements'. It averages away only what is independent from frame to frame, and \
         the measurement errors of successive frames are correlated (lag-1 correlation {lag1:.2}): the tracker's \
         error depends on the image under its window, which changes little from one frame to the next. For the \
         same reason the filter is overconfident: its position NEES against the truth averages {mean_nees:.1} \
         (2 expected), while its NIS, {mean_nis:.2} over {} updates (95 % interval [{nis_lo:.2}, {nis_hi:.2}] for \
         independent errors), cannot see errors that the measurements share. What the filter adds is the velocity, \
         the prediction that seeds the tracker, and the frames it bridges.",
        vel_filt / vel_meas,
        pos_filt / pos_meas,
        nis.len()
    )));
    let per_k = |f: &dyn Fn(usize) -> Option<f64>, ks: std::ops::Range<usize>| {
        ks.filter_map(|k| f(k).map(|v| (k as f64, v))).collect::<Vec<_>>()
    };
    let hidden_band = |top: f64| {
        Series::new(
            "corner hidden",
            RGBColor(110, 110, 110),
            Kind::Band(vec![(*HIDDEN.start() as f64, 0.0, top), (*HIDDEN.end() as f64, 0.0, top)]),
        )
    };
    // the band spans the plotted values' full height
    let top =
        |series: &[&[(f64, f64)]]| series.iter().flat_map(|s| s.iter().map(|p| p.1)).fold(0.0f64, f64::max);
    let chained = per_k(&|k| chosen_path.found.get(k).map(|&f| off(f, k)), 0..FRAMES);
    let window = per_k(&|k| measured[k].found().map(|z| off(z, k)), 0..FRAMES);
    let filtered_off = per_k(&|k| Some(off(est(k), k)), 0..FRAMES);
    let pos_top = top(&[&chained, &window, &filtered_off]).max(coast).max(0.3);
    let chart =
        Chart::new("The filtered track: position error", "frame", "distance to the true position (px)")
            .with(hidden_band(pos_top))
            .with(Series::new("chained track", colors::BOUND, Kind::Dashed(chained)))
            .with(Series::new("first frame's window (used)", colors::MEASURED, Kind::Points(window, 3)))
            .with(Series::new(
                "unlike the corner (not used)",
                colors::OUTLIER,
                Kind::Points(
                    per_k(
                        &|k| match measured[k] {
                            Outcome::Unlike => Some(0.0),
                            _ => None,
                        },
                        0..FRAMES,
                    ),
                    3,
                ),
            ))
            .with(Series::new("Kalman filter", colors::ESTIMATE, Kind::Line(filtered_off)));
    let pos_png = ctx.chart(&chart, "appendix_track_position")?;
    b.push(figure(
        &pos_png,
        "The one track's distance to its true position in each frame: chained from frame to frame, measured from the \
         first frame's window, and filtered; the red marks on the axis are the frames whose window was unlike the \
         corner's and not used; frame 0 is the detected corner itself",
    ));
    let diffs = per_k(&|k| meas_diff(k).map(|d| vel_off(d, k)), 1..FRAMES - 1);
    let filtered_vel = per_k(&|k| Some(vel_off((filtered[k].0[2], filtered[k].0[3]), k)), 1..FRAMES - 1);
    let vel_top = top(&[&diffs, &filtered_vel]).max(0.15);
    let chart =
        Chart::new("The filtered track: velocity error", "frame", "distance to the true velocity (px/frame)")
            .with(hidden_band(vel_top))
            .with(Series::new(
                "measurements' successive differences",
                colors::MEASURED,
                Kind::Points(diffs, 3),
            ))
            .with(Series::new("Kalman filter", colors::ESTIMATE, Kind::Line(filtered_vel)));
    let vel_png = ctx.chart(&chart, "appendix_track_velocity")?;
    b.push(figure(
        &vel_png,
        "The filtered track's velocity error in each frame from frame 1 (the filter starts at rest), against the \
         measurements' frame-to-frame differences",
    ));

    ctx.at_least(
        "Appendix (tracking): corners away from the occluder tracked through every frame (fraction)",
        survivors.len() as f64 / others.len() as f64,
        0.8,
    );
    ctx.at_most("Appendix (tracking): median error after one frame (px)", med_first, 0.08);
    ctx.at_most(
        &format!("Appendix (tracking): median error after {} frames (px)", FRAMES - 1),
        med_last,
        0.2,
    );
    ctx.at_most(
        &format!("Appendix (tracking): corners tracked through {FRAMES} frames ending more than 1 px off"),
        astray as f64,
        1.0,
    );
    ctx.check(
        "Appendix (tracking): frame where the hidden corner's chained track ends",
        chain_lost as f64,
        &format!("in {h0}–{h1}"),
        HIDDEN.contains(&chain_lost),
    );
    ctx.at_least(
        "Appendix (tracking): hidden frames whose measurement was not used",
        missed_hidden as f64,
        HIDDEN.count() as f64,
    );
    ctx.at_most(
        "Appendix (tracking): frames not hidden whose measurement was not used",
        missed_elsewhere as f64,
        0.0,
    );
    ctx.at_most(
        "Appendix (tracking): largest error of the filter while the corner is hidden (px)",
        coast,
        1.0,
    );
    ctx.at_most(
        &format!("Appendix (tracking): largest error of the filter from frame {} (px)", after.start),
        worst_after,
        0.3,
    );
    ctx.check(
        "Appendix (tracking): filtered velocity RMSE over the measurements' differences",
        vel_filt / vel_meas,
        "< 1",
        vel_filt < vel_meas,
    );
    Ok(b)
}
