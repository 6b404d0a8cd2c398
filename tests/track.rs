//! Pyramidal Lucas–Kanade: known motions by construction (a smooth texture and the 1080p
//! photograph moved by exact sub-pixel translations up to 20 px, the native photograph
//! resampled, a small affine warp), OpenCV on the same inputs, a uniform patch, the border,
//! initial guesses, the forward–backward check, bad input.

use vesta_conv::{Border, Image, Pyramid, sample_bilinear};
use vesta_features::{
    Corner, CornerParams, FeaturesError, Track, TrackParams, TrackStatus, detect_corners, track_features,
};

/// A smooth texture: a sum of sinusoids, defined everywhere, so a moved copy is exact.
fn texture(r: f64, c: f64) -> f32 {
    let v = (0.11 * r + 0.07 * c).sin()
        + 0.8 * (0.05 * r - 0.13 * c + 1.0).cos()
        + 0.6 * (0.17 * r * 0.5 + 0.09 * c).sin()
        + 0.5 * (0.021 * r * c / 40.0 + 0.3).sin();
    (0.5 + 0.12 * v) as f32
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The image's pyramid, `levels` above it, with the tests' border.
fn pyramid(img: &Image, levels: usize) -> Pyramid<'_> {
    Pyramid::build(img.view(), levels, Border::Reflect101).unwrap()
}

/// `n.0 × n.1` points from `start`, `step` apart (rows, cols).
fn grid(n: (usize, usize), start: (f32, f32), step: (f32, f32)) -> Vec<Corner> {
    (0..n.0)
        .flat_map(|i| {
            (0..n.1).map(move |j| Corner {
                row: start.0 + step.0 * i as f32,
                col: start.1 + step.1 * j as f32,
                response: 0.0,
            })
        })
        .collect()
}

/// The distance from each tracked point to where `truth` says its start went (the points
/// not tracked left out).
fn tracked_errors<'a>(
    pairs: impl Iterator<Item = (&'a Track, &'a Corner)>,
    truth: impl Fn(&Corner) -> (f64, f64),
) -> Vec<f64> {
    pairs
        .filter(|(t, _)| t.status == TrackStatus::Tracked)
        .map(|(t, p)| {
            let (er, ec) = truth(p);
            (f64::from(t.row) - er).hypot(f64::from(t.col) - ec)
        })
        .collect()
}

/// Where a translation by `(dr, dc)` takes a point.
fn shifted(dr: f64, dc: f64) -> impl Fn(&Corner) -> (f64, f64) {
    move |p| (f64::from(p.row) + dr, f64::from(p.col) + dc)
}

#[test]
fn known_translations_are_recovered() {
    let (rows, cols) = (240, 320);
    let prev = Image::from_fn(rows, cols, |r, c| texture(r as f64, c as f64));
    let pp = pyramid(&prev, 3);
    let points = grid((8, 10), (40.0, 50.0), (20.0, 22.0));
    for (dr, dc) in [(0.25, -0.4), (3.3, 1.7), (-7.5, 12.25), (14.0, -14.0), (-20.0, 0.5)] {
        let next = Image::from_fn(rows, cols, |r, c| texture(r as f64 - dr, c as f64 - dc));
        let tracks = track_features(&pp, &pyramid(&next, 3), &points, None, &TrackParams::default()).unwrap();
        let errs = tracked_errors(tracks.iter().zip(&points), shifted(dr, dc));
        let m = median(errs.clone());
        println!("shift ({dr}, {dc}): {} of {} tracked, median error {m:.4} px", errs.len(), points.len());
        assert!(errs.len() >= points.len() * 9 / 10, "most points track");
        assert!(m <= 0.02, "median error {m}");
    }
}

#[test]
fn the_camera_photograph_resampled_is_followed() {
    let photo = vesta_tests::load("camera.png");
    let (dr, dc) = (2.6, -5.3);
    let next = Image::from_fn(photo.rows(), photo.cols(), |r, c| {
        sample_bilinear(photo.view(), r as f64 - dr, c as f64 - dc)
            .unwrap_or_else(|| photo[(r.min(photo.rows() - 1), c.min(photo.cols() - 1))])
    });
    let corners = detect_corners(&photo, &CornerParams::default(), Border::Reflect101).unwrap();
    let tracks =
        track_features(&pyramid(&photo, 3), &pyramid(&next, 3), &corners, None, &TrackParams::default())
            .unwrap();
    let away = tracks.iter().zip(&corners).filter(|(_, p)| p.row > 20.0 && p.col > 20.0);
    let errs = tracked_errors(away, shifted(dr, dc));
    let m = median(errs.clone());
    println!(
        "camera, {} corners, {} tracked away from the border: median error {m:.4} px",
        corners.len(),
        errs.len()
    );
    assert!(errs.len() > corners.len() / 2);
    assert!(m <= 0.05, "median error {m}");
}

/// Cubic B-spline coefficients of a line (mirror boundary; Unser's recursive filter with
/// the pole z = √3 − 2): the continuous signal Σ c_k β³(x − k) passes through every sample.
fn bspline_coefficients(line: &mut [f64]) {
    let z = 3f64.sqrt() - 2.0;
    let n = line.len();
    for v in line.iter_mut() {
        *v *= 6.0; // (1 − z)(1 − 1/z)
    }
    // causal initial value, the sum truncated where z^k falls below 1e-17
    let horizon = ((1e-17f64).ln() / z.abs().ln()).ceil() as usize;
    let mut c0 = 0.0;
    let mut zk = 1.0;
    for v in line.iter().take(horizon.min(n)) {
        c0 += zk * v;
        zk *= z;
    }
    line[0] = c0;
    for k in 1..n {
        line[k] += z * line[k - 1];
    }
    line[n - 1] = z / (z * z - 1.0) * (line[n - 1] + z * line[n - 2]);
    for k in (0..n - 1).rev() {
        line[k] = z * (line[k + 1] - line[k]);
    }
}

/// The weights of β³ at the four knots around a fractional offset `t` in [0, 1).
fn bspline_weights(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        s * s * s / 6.0,
        (4.0 - 6.0 * t * t + 3.0 * t * t * t) / 6.0,
        (4.0 - 6.0 * s * s + 3.0 * s * s * s) / 6.0,
        t * t * t / 6.0,
    ]
}

/// The photograph's cubic-spline surface moved by (dr, dc): an exact translation of a
/// smooth (C²) image whose samples at the integers are the photograph itself. Points of
/// the moved image whose source lies outside the photograph read the mirrored surface;
/// the test stays away from them.
fn spline_shift(photo: &Image, dr: f64, dc: f64) -> Image {
    let (rows, cols) = (photo.rows(), photo.cols());
    let mut coef: Vec<f64> = (0..rows * cols).map(|i| f64::from(photo[(i / cols, i % cols)])).collect();
    for r in 0..rows {
        bspline_coefficients(&mut coef[r * cols..(r + 1) * cols]);
    }
    let mut column = vec![0.0; rows];
    for c in 0..cols {
        for r in 0..rows {
            column[r] = coef[r * cols + c];
        }
        bspline_coefficients(&mut column);
        for r in 0..rows {
            coef[r * cols + c] = column[r];
        }
    }
    let mirror = |k: i64, n: usize| {
        let period = 2 * (n as i64 - 1);
        let m = k.rem_euclid(period);
        (if m >= n as i64 { period - m } else { m }) as usize
    };
    // every pixel reads the surface at (r − dr, c − dc): the same fractional offsets
    let (fr, fc) = ((-dr).floor(), (-dc).floor());
    let (wr, wc) = (bspline_weights(-dr - fr), bspline_weights(-dc - fc));
    Image::from_fn(rows, cols, |r, c| {
        let mut v = 0.0;
        for (i, w_r) in wr.iter().enumerate() {
            let rr = mirror(r as i64 + fr as i64 - 1 + i as i64, rows);
            for (j, w_c) in wc.iter().enumerate() {
                let cc = mirror(c as i64 + fc as i64 - 1 + j as i64, cols);
                v += w_r * w_c * coef[rr * cols + cc];
            }
        }
        v as f32
    })
}

/// The textured photograph at 1080p (the benchmarks' and the peer kit's image), moved by
/// exact sub-pixel translations up to 20 px: its cubic-spline surface shifted, so nothing
/// but the motion differs. With 3 levels the median error of the tracked corners is at most
/// 0.02 px at every shift (measured 0.013–0.016). At the photograph's native 512 × 512,
/// whose grass is aliased (detail at the pixel scale, where any interpolation, bilinear as
/// OpenCV's or Keys' bicubic, misreads it), the same construction gives 0.028–0.031 px,
/// and OpenCV 0.023 px on its own inputs (`opencv_on_the_same_inputs`).
#[test]
fn the_1080p_photograph_translated_exactly() {
    let photo = vesta_benches::resize_bilinear(&vesta_benches::camera(), 1080, 1920);
    let (rows, cols) = (photo.rows(), photo.cols());
    // the spline passes through the samples: a zero shift gives the photograph back
    let same = spline_shift(&photo, 0.0, 0.0);
    let worst = (0..rows * cols)
        .map(|i| (same[(i / cols, i % cols)] - photo[(i / cols, i % cols)]).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-6, "the spline interpolates: {worst}");
    let params = CornerParams {
        selection: vesta_features::Selection { max_corners: Some(1000), ..Default::default() },
        ..CornerParams::default()
    };
    let corners = detect_corners(&photo, &params, Border::Reflect101).unwrap();
    assert_eq!(corners.len(), 1000);
    let pp = pyramid(&photo, 3);
    for (dr, dc) in [(0.3, -0.45), (2.6, -5.3), (-7.75, 9.2), (13.4, 12.1), (-19.6, 4.3), (6.1, -20.0)] {
        let next = spline_shift(&photo, dr, dc);
        let tracks =
            track_features(&pp, &pyramid(&next, 3), &corners, None, &TrackParams::default()).unwrap();
        // away from the border, where the moved image reads the mirrored surface
        let m = 25.0 + 20.0;
        let considered: Vec<(&Track, &Corner)> = tracks
            .iter()
            .zip(&corners)
            .filter(|(_, p)| p.row > m && p.col > m && p.row < rows as f32 - m && p.col < cols as f32 - m)
            .collect();
        let errs = tracked_errors(considered.iter().copied(), shifted(dr, dc));
        let med = median(errs.clone());
        println!(
            "1080p photograph moved by ({dr}, {dc}): {} of {} corners inside tracked, median error {med:.4} px",
            errs.len(),
            considered.len()
        );
        assert!(errs.len() * 100 >= considered.len() * 98, "nearly all corners track");
        assert!(med <= 0.02, "median error {med} px at ({dr}, {dc})");
    }
}

#[test]
fn uniform_patches_borders_and_guesses() {
    // a uniform left half, a texture on the right
    let img = Image::from_fn(120, 160, |r, c| if c < 60 { 0.5 } else { texture(r as f64, c as f64) });
    let p = pyramid(&img, 2);
    let params = TrackParams { max_level: 2, ..TrackParams::default() };
    let pts = [
        Corner { row: 60.0, col: 25.0, response: 0.0 },  // uniform
        Corner { row: 60.0, col: 120.0, response: 0.0 }, // textured
        Corner { row: 0.0, col: 159.0, response: 0.0 },  // on the corner of the image
        Corner { row: -3.0, col: 10.0, response: 0.0 },  // outside
    ];
    let t = track_features(&p, &p, &pts, None, &params).unwrap();
    assert_eq!(t[0].status, TrackStatus::IllConditioned);
    assert_eq!(t[1].status, TrackStatus::Tracked);
    assert!((t[1].row - 60.0).abs() < 1e-3 && (t[1].col - 120.0).abs() < 1e-3 && t[1].error < 1e-4);
    assert_ne!(
        t[2].status,
        TrackStatus::IllConditioned,
        "a corner pixel's window hangs over the border: a status, no panic"
    );
    assert_eq!(t[3].status, TrackStatus::OutOfImage);
    // a 30-pixel jump without a pyramid: lost or wrong; with the right guess, found
    let big = Image::from_fn(200, 200, |r, c| texture(r as f64, c as f64));
    let moved = Image::from_fn(200, 200, |r, c| texture(r as f64, c as f64 - 30.0));
    let (bp, mp) = (pyramid(&big, 0), pyramid(&moved, 0));
    let flat = TrackParams { max_level: 0, ..TrackParams::default() };
    let pt = [Corner { row: 100.0, col: 80.0, response: 0.0 }];
    let guess = [Corner { row: 100.0, col: 108.0, response: 0.0 }];
    let with = track_features(&bp, &mp, &pt, Some(&guess), &flat).unwrap()[0];
    assert_eq!(with.status, TrackStatus::Tracked);
    assert!((with.col - 110.0).abs() < 0.02 && (with.row - 100.0).abs() < 0.02, "{with:?}");
}

#[test]
fn bad_input_is_refused() {
    let img = Image::from_fn(50, 50, |r, c| texture(r as f64, c as f64));
    let p = pyramid(&img, 1);
    let other = Image::zeros(50, 40);
    let q = pyramid(&other, 1);
    let pt = [Corner { row: 20.0, col: 20.0, response: 0.0 }];
    let ok = TrackParams { max_level: 1, ..TrackParams::default() };
    let invalid = |name: &'static str| move |e: FeaturesError| matches!(e, FeaturesError::InvalidParameter { name: n, .. } if n == name);
    assert!(matches!(
        track_features(&p, &p, &pt, None, &TrackParams { window: 20, ..ok }),
        Err(FeaturesError::InvalidWindow { side: 20 })
    ));
    assert!(invalid("max_level")(track_features(&p, &p, &pt, None, &TrackParams::default()).unwrap_err()));
    assert!(invalid("max_iterations")(
        track_features(&p, &p, &pt, None, &TrackParams { max_iterations: 0, ..ok }).unwrap_err()
    ));
    assert!(invalid("epsilon")(
        track_features(&p, &p, &pt, None, &TrackParams { epsilon: f64::NAN, ..ok }).unwrap_err()
    ));
    assert!(invalid("guesses")(track_features(&p, &p, &pt, Some(&[]), &ok).unwrap_err()));
    let nan = [Corner { row: f32::NAN, col: 1.0, response: 0.0 }];
    assert!(invalid("points")(track_features(&p, &p, &nan, None, &ok).unwrap_err()));
    assert!(matches!(track_features(&p, &q, &pt, None, &ok), Err(FeaturesError::ShapeMismatch { .. })));
    assert!(track_features(&p, &p, &[], None, &ok).unwrap().is_empty());
}

/// The same inputs as OpenCV (`fixtures/track_next.png`, `fixtures/track_opencv.csv`,
/// written by `fixtures/make_track_fixtures.py` from OpenCV, never from vesta): the camera
/// photograph moved by (1.3, −2.7) px, 300 corners from `cv2.goodFeaturesToTrack`, and what
/// `cv2.calcOpticalFlowPyrLK` made of them. vesta's statuses agree on at least 99 % of the
/// points, and its median error against the true motion is no worse than OpenCV's.
#[test]
fn opencv_on_the_same_inputs() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let next8 =
        image::open(dir.join("track_next.png")).unwrap_or_else(|e| panic!("track_next.png: {e}")).to_luma8();
    let (prev, next) = (vesta_tests::load("camera.png"), Image::from_luma8(&next8));
    let rows = vesta_tests::read_csv(&dir.join("track_opencv.csv"), 0);
    assert_eq!(rows.len(), 300, "the fixture holds 300 points");
    // OpenCV's (x, y) is our (col, row)
    let points: Vec<Corner> =
        rows.iter().map(|r| Corner { row: r[1] as f32, col: r[0] as f32, response: 0.0 }).collect();
    let tracks =
        track_features(&pyramid(&prev, 3), &pyramid(&next, 3), &points, None, &TrackParams::default())
            .unwrap();
    let (dr, dc) = (1.3, -2.7);
    let agree =
        tracks.iter().zip(&rows).filter(|(t, r)| (t.status == TrackStatus::Tracked) == (r[2] == 1.0)).count();
    let both: Vec<(f64, f64)> = tracks
        .iter()
        .zip(&rows)
        .filter(|(t, r)| t.status == TrackStatus::Tracked && r[2] == 1.0)
        .map(|(t, r)| {
            let ours = (f64::from(t.row) - r[1] - dr).hypot(f64::from(t.col) - r[0] - dc);
            let theirs = (r[4] - r[1] - dr).hypot(r[3] - r[0] - dc);
            (ours, theirs)
        })
        .collect();
    let ours = median(both.iter().map(|b| b.0).collect());
    let theirs = median(both.iter().map(|b| b.1).collect());
    println!(
        "vs cv2.calcOpticalFlowPyrLK: statuses agree on {agree} of 300; median error vesta {ours:.4} px, OpenCV {theirs:.4} px over {} points both track",
        both.len()
    );
    for (t, p) in tracks.iter().zip(&points).filter(|(t, _)| t.status != TrackStatus::Tracked) {
        println!("  vesta did not track ({:.1}, {:.1}): {:?}", p.row, p.col, t.status);
    }
    assert!(agree * 100 >= 99 * 300, "statuses agree on {agree} of 300");
    assert!(ours <= theirs, "vesta {ours} vs OpenCV {theirs}");
}

/// A small affine warp (a quarter of a degree of rotation, 0.3 % of scale, and a shift):
/// the translation model of each window still finds the points' centres. (Its error grows
/// with the deformation across a window: a window's best translation is the motion of its
/// gradients' centroid, not of its centre; 1° and 1 % give about 0.14 px.)
#[test]
fn a_small_affine_warp_is_followed() {
    let (rows, cols) = (240, 320);
    let prev = Image::from_fn(rows, cols, |r, c| texture(r as f64, c as f64));
    let (th, s, t) = (0.25f64.to_radians(), 1.003, (2.5, -3.25));
    let (a, b) = (s * th.cos(), s * th.sin());
    // a point x of prev appears at y = A (x − centre) + centre + t in next
    let centre = (120.0, 160.0);
    let forward = |r: f64, c: f64| {
        (
            a * (r - centre.0) - b * (c - centre.1) + centre.0 + t.0,
            b * (r - centre.0) + a * (c - centre.1) + centre.1 + t.1,
        )
    };
    let det = a * a + b * b;
    let next = Image::from_fn(rows, cols, |r, c| {
        let (dr, dc) = (r as f64 - centre.0 - t.0, c as f64 - centre.1 - t.1);
        texture((a * dr + b * dc) / det + centre.0, (-b * dr + a * dc) / det + centre.1)
    });
    let points = grid((6, 8), (50.0, 60.0), (28.0, 28.0));
    let tracks =
        track_features(&pyramid(&prev, 3), &pyramid(&next, 3), &points, None, &TrackParams::default())
            .unwrap();
    let errs = tracked_errors(tracks.iter().zip(&points), |p| forward(f64::from(p.row), f64::from(p.col)));
    let m = median(errs.clone());
    println!("affine warp: {} of {} tracked, median error {m:.4} px", errs.len(), points.len());
    assert!(errs.len() >= points.len() * 9 / 10 && m <= 0.05, "{m}");
}

/// The forward–backward check keeps consistent tracks and flags a patch that was replaced
/// (an occluder in the next image).
#[test]
fn the_forward_backward_check_flags_occlusions() {
    let (rows, cols) = (200, 260);
    let prev = Image::from_fn(rows, cols, |r, c| texture(r as f64, c as f64));
    let next = Image::from_fn(rows, cols, |r, c| {
        if (70..130).contains(&r) && (90..150).contains(&c) {
            texture(r as f64 * 1.7 + 400.0, c as f64 * 0.6 - 300.0) // something else entirely
        } else {
            texture(r as f64 - 1.5, c as f64 - 2.0)
        }
    });
    let (pp, np) = (pyramid(&prev, 3), pyramid(&next, 3));
    let occluded = grid((4, 4), (85.0, 105.0), (10.0, 10.0));
    let clear: Vec<Corner> =
        (0..4).map(|i| Corner { row: 30.0 + 10.0 * i as f32, col: 40.0, response: 0.0 }).collect();
    let params = TrackParams { forward_backward: Some(0.5), ..TrackParams::default() };
    let t_clear = track_features(&pp, &np, &clear, None, &params).unwrap();
    assert!(t_clear.iter().all(|t| t.status == TrackStatus::Tracked), "{t_clear:?}");
    let plain = track_features(&pp, &np, &occluded, None, &TrackParams::default()).unwrap();
    let checked = track_features(&pp, &np, &occluded, None, &params).unwrap();
    let tracked = |v: &[Track]| v.iter().filter(|t| t.status == TrackStatus::Tracked).count();
    println!(
        "occluded points: {} of 16 tracked without the check, {} with it",
        tracked(&plain),
        tracked(&checked)
    );
    assert!(tracked(&checked) * 2 <= occluded.len(), "most occluded points are flagged");
    assert!(checked.iter().any(|t| t.status == TrackStatus::Inconsistent));
    assert!(matches!(
        track_features(
            &pp,
            &np,
            &clear,
            None,
            &TrackParams { forward_backward: Some(f64::NAN), ..TrackParams::default() }
        ),
        Err(FeaturesError::InvalidParameter { name: "forward_backward", .. })
    ));
}
