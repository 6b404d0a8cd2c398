//! Tests by construction: flat images, ramps, step edges and checkerboards whose
//! gradients and corners are known exactly, with seeded noise where it matters.

use crate::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use vesta_conv::{Border, Image, convolve, kernels};

fn noisy(img: &Image, sigma: f32, seed: u64) -> Image {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = Normal::new(0.0f32, sigma).unwrap();
    Image::from_fn(img.rows(), img.cols(), |x, y| img[(x, y)] + n.sample(&mut rng))
}

/// A checkerboard of `n × n` squares of `s` pixels, values 0 and 1. Square edges lie
/// between pixels, so the interior corners are at `(k·s − ½, l·s − ½)`, `k, l ∈ 1..n`.
fn checkerboard(n: usize, s: usize) -> Image {
    Image::from_fn(n * s, n * s, |x, y| ((x / s + y / s) % 2) as f32)
}

fn interior_corners(n: usize, s: usize) -> Vec<(f32, f32)> {
    let mut v = Vec::new();
    for k in 1..n {
        for l in 1..n {
            v.push(((k * s) as f32 - 0.5, (l * s) as f32 - 0.5));
        }
    }
    v
}

/// Every expected corner is matched by exactly one detection within `tol`, and every
/// detection matches an expected corner.
fn assert_matches(found: &[Corner], want: &[(f32, f32)], tol: f32) {
    for &(r, c) in want {
        let hits = found.iter().filter(|k| (k.row - r).hypot(k.col - c) <= tol).count();
        let nearest =
            found.iter().min_by(|a, b| (a.row - r).hypot(a.col - c).total_cmp(&(b.row - r).hypot(b.col - c)));
        assert_eq!(hits, 1, "corner ({r}, {c}): {hits} detections within {tol}; nearest {nearest:?}");
    }
    for k in found {
        assert!(
            want.iter().any(|&(r, c)| (k.row - r).hypot(k.col - c) <= tol),
            "spurious corner at ({}, {}) with response {}",
            k.row,
            k.col,
            k.response
        );
    }
}

#[test]
fn flat_image_is_unchanged_away_from_the_border() {
    let flat = Image::filled(12, 15, 0.7);
    for s in [Smoothing::Gaussian3, Smoothing::Average3, Smoothing::Gaussian { sigma: 1.3 }] {
        let out = smooth(&flat, s, Border::Zero).unwrap();
        let r = s.radius().unwrap();
        for x in r..12 - r {
            for y in r..15 - r {
                assert!((out[(x, y)] - 0.7).abs() < 2e-7, "{s:?} at ({x}, {y})");
            }
        }
        // and the zero padding darkens the frame, as it must
        assert!(out[(0, 0)] < 0.7);
    }
}

/// The homework's Q2 in numbers: on a noisy vertical step edge, per unit of remaining
/// noise, the Gaussian keeps the edge sharper than the average.
#[test]
fn gaussian_keeps_edges_sharper_than_the_average() {
    let (rows, cols, edge) = (200, 40, 20);
    let clean = Image::from_fn(rows, cols, |_, y| if y >= edge { 1.0 } else { 0.0 });
    let img = noisy(&clean, 0.1, 7);
    let measure = |s: Smoothing| {
        let out = smooth(&img, s, Border::Replicate).unwrap();
        // noise left: standard deviation in the flat left half, away from the edge
        let flat: Vec<f64> =
            (0..rows).flat_map(|x| (2..12).map(move |y| (x, y))).map(|p| f64::from(out[p])).collect();
        let mean = flat.iter().sum::<f64>() / flat.len() as f64;
        let sd = (flat.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (flat.len() - 1) as f64).sqrt();
        // sharpness: the mean jump between the two pixels that straddle the edge
        let jump =
            (0..rows).map(|x| f64::from(out[(x, edge)] - out[(x, edge - 1)])).sum::<f64>() / rows as f64;
        (sd, jump)
    };
    let (sd_g, jump_g) = measure(Smoothing::Gaussian3);
    let (sd_a, jump_a) = measure(Smoothing::Average3);
    // in theory: noise factor √(Σw²) = 0.375 (Gaussian) vs 0.333 (average); jump 1/2 vs 1/3
    assert!((sd_g / 0.1 - 0.375).abs() < 0.04, "{sd_g}");
    assert!((sd_a / 0.1 - 0.333).abs() < 0.04, "{sd_a}");
    assert!((jump_g - 0.5).abs() < 0.02 && (jump_a - 1.0 / 3.0).abs() < 0.02, "{jump_g} {jump_a}");
    assert!(
        jump_g / sd_g > 1.2 * (jump_a / sd_a),
        "edge per noise: gaussian {} average {}",
        jump_g / sd_g,
        jump_a / sd_a
    );
}

#[test]
fn fused_gradients_equal_the_convolutions() {
    // integer image: every sum is exact, so the fused pass and the convolutions agree bitwise
    let img = Image::from_fn(37, 70, |x, y| ((x * 7 + y * 13) % 11) as f32);
    for b in [Border::Zero, Border::Reflect101, Border::Replicate, Border::Wrap, Border::Constant(3.0)] {
        let g = gradients(&img, b).unwrap();
        assert_eq!(g.h, convolve(&img, &kernels::sobel_h(), b).unwrap(), "{b:?}");
        assert_eq!(g.v, convolve(&img, &kernels::sobel_v(), b).unwrap(), "{b:?}");
        let m = gradient_magnitude(&img, b).unwrap();
        let o = gradient_orientation(&img, b).unwrap();
        for p in 0..img.data().len() {
            let (h, v) = (g.h.data()[p], g.v.data()[p]);
            assert!((m.data()[p] - h.hypot(v)).abs() <= 1e-6 * h.hypot(v), "{b:?}");
            assert_eq!(o.data()[p], v.atan2(h));
        }
    }
}

#[test]
fn ramp_has_constant_gradient_inside() {
    // I(x, y) = 0.3x + 0.4y: ∇h = −8·0.4, ∇v = −8·0.3, magnitude 8·0.5 = 4
    let ramp = Image::from_fn(20, 50, |x, y| 0.3 * x as f32 + 0.4 * y as f32);
    let m = gradient_magnitude(&ramp, Border::Zero).unwrap();
    let o = gradient_orientation(&ramp, Border::Zero).unwrap();
    for x in 1..19 {
        for y in 1..49 {
            assert!((m[(x, y)] - 4.0).abs() < 2e-4, "({x}, {y}) {}", m[(x, y)]);
            assert!((o[(x, y)] - (-0.3f32).atan2(-0.4)).abs() < 1e-4);
        }
    }
    // the zero border is an edge: the frame differs
    assert!((m[(0, 10)] - 4.0).abs() > 1.0);
}

#[test]
fn response_signs() {
    let img = checkerboard(4, 12);
    let r = harris_response(&img, &HarrisParams::default(), Border::Replicate).unwrap();
    let st = shi_tomasi_response(&img, Window::default(), Border::Replicate).unwrap();
    // corner between pixels 11 and 12
    assert!(r[(11, 11)] > 0.0 && st[(11, 11)] > 0.0);
    // on an edge, halfway between corners
    assert!(r[(11, 5)] < 0.0, "{}", r[(11, 5)]);
    assert!(st[(11, 5)].abs() < 1e-3 * st[(11, 11)]);
    // flat: the centre of a square
    assert!(r[(5, 5)].abs() < 1e-6 * r[(11, 11)] && st[(5, 5)].abs() < 1e-6);
}

#[test]
fn box_window_matches_its_definition() {
    // structure tensor with a 3x3 box, against the gradient images summed by hand
    let img = Image::from_fn(9, 11, |x, y| ((x * x + 3 * y) % 7) as f32 * 0.25);
    let b = Border::Reflect;
    let t = structure_tensor(&img, Window::Box { side: 3 }, b).unwrap();
    // everything as on the extended image: gradients of the image padded by the rule
    let read = |p: isize, q: isize| {
        let (i, j) = (b.map_index(p, 9).unwrap(), b.map_index(q, 11).unwrap());
        f64::from(img[(i, j)])
    };
    let grad = |p: isize, q: isize| {
        let s = [1.0, 2.0, 1.0];
        let mut h = 0.0;
        let mut v = 0.0;
        for i in -1..=1isize {
            h += s[(i + 1) as usize] * (read(p - i, q - 1) - read(p - i, q + 1));
            v += s[(i + 1) as usize] * (read(p - 1, q - i) - read(p + 1, q - i));
        }
        (h, v)
    };
    for x in 0..9isize {
        for y in 0..11isize {
            let (mut a, mut bb, mut c) = (0.0, 0.0, 0.0);
            for u in -1..=1 {
                for w in -1..=1 {
                    let (h, v) = grad(x + u, y + w);
                    a += h * h / 9.0;
                    bb += v * v / 9.0;
                    c += h * v / 9.0;
                }
            }
            let p = (x as usize, y as usize);
            let tol = 1e-4 * (1.0 + a.abs() + bb.abs());
            assert!((f64::from(t.a[p]) - a).abs() < tol, "A at {p:?}: {} vs {a}", t.a[p]);
            assert!((f64::from(t.b[p]) - bb).abs() < tol);
            assert!((f64::from(t.c[p]) - c).abs() < tol);
        }
    }
}

#[test]
fn checkerboard_corners_are_found_to_a_quarter_pixel() {
    let (n, s) = (8, 10);
    let want = interior_corners(n, s);
    let params = CornerParams { min_distance: 4.0, ..CornerParams::default() };
    let blurred = smooth(&checkerboard(n, s), Smoothing::Gaussian { sigma: 1.0 }, Border::Replicate).unwrap();
    let gauss = |sigma| HarrisParams { window: Window::Gaussian { sigma }, k: 0.04 };
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.05 };
    // The integration window must be wider than the derivative scale (Sobel's own plus
    // the blur): a narrower one splits a blurred X-junction's response into a ring of
    // four peaks about 1.5 px from the corner, on the diagonals. So the sharp board is
    // tested with small windows, the blurred boards (blur σ = 1) with σ = 2.
    // The parabola fit is exact on the symmetric peaks of clean boards; on noisy ones the
    // gradient method (cornerSubPix's) is needed for a quarter pixel.
    let gradient = CornerParams { refinement: Refinement::Gradient { radius: 3 }, ..params };
    let cases = [
        ("sharp", checkerboard(n, s), vec![gauss(1.0), gauss(2.0), box3], vec![params, gradient]),
        ("blurred", blurred.clone(), vec![gauss(2.0)], vec![params, gradient]),
        ("blurred and noisy", noisy(&blurred, 0.02, 11), vec![gauss(2.0)], vec![gradient]),
        ("noisy", noisy(&checkerboard(n, s), 0.05, 12), vec![gauss(1.0), gauss(2.0)], vec![gradient]),
    ];
    for (name, img, windows, selections) in cases {
        for harris in windows {
            for select in &selections {
                let found = detect_corners(&img, &harris, select, Border::Replicate).unwrap();
                assert_eq!(found.len(), want.len(), "{name} {harris:?} {select:?}");
                assert_matches(&found, &want, 0.25);
            }
        }
    }
}

#[test]
fn rotating_the_board_rotates_the_corners() {
    // a board with unequal squares so that the rotation is not a symmetry
    let img = Image::from_fn(60, 84, |x, y| ((x / 12 + y / 14) % 2) as f32);
    let rot = Image::from_fn(84, 60, |x, y| img[(59 - y, x)]); // 90° clockwise: (x, y) ← (59 − y, x)
    let p = CornerParams { min_distance: 4.0, ..CornerParams::default() };
    let h = HarrisParams::default();
    let a = detect_corners(&img, &h, &p, Border::Replicate).unwrap();
    let b = detect_corners(&rot, &h, &p, Border::Replicate).unwrap();
    assert_eq!(a.len(), 4 * 5);
    // (r, c) in the original is (c, 59 − r) in the rotated image
    let mapped: Vec<(f32, f32)> = a.iter().map(|k| (k.col, 59.0 - k.row)).collect();
    assert_matches(&b, &mapped, 1e-3);
}

#[test]
fn empty_and_constant_images_have_no_corners() {
    let p = CornerParams::default();
    let h = HarrisParams::default();
    assert!(detect_corners(&Image::zeros(0, 0), &h, &p, Border::Zero).unwrap().is_empty());
    assert!(detect_corners(&Image::filled(30, 30, 0.4), &h, &p, Border::Replicate).unwrap().is_empty());
    assert!(select_corners(Image::zeros(0, 7).view(), &p).unwrap().is_empty());
}

#[test]
fn selection_rules() {
    // hand-made response: two peaks 3 px apart, one weak peak, a plateau of two
    let mut r = Image::zeros(20, 20);
    r[(5, 5)] = 10.0;
    r[(5, 8)] = 9.0;
    r[(15, 15)] = 0.05; // below 1 % of the maximum
    r[(12, 3)] = 4.0;
    r[(12, 4)] = 4.0; // plateau: the first in raster order wins
    let none = CornerParams { refinement: Refinement::None, min_distance: 0.0, ..CornerParams::default() };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &none).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (5.0, 8.0), (12.0, 3.0)]);
    let spaced = CornerParams { min_distance: 4.0, ..none };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &spaced).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (12.0, 3.0)]);
    let one = CornerParams { max_corners: Some(1), ..none };
    assert_eq!(select_corners(r.view(), &one).unwrap().len(), 1);
    // the margin excludes candidates, not neighbours: (12, 3) is excluded and still
    // suppresses its plateau twin (12, 4)
    let margin = CornerParams { margin: 4, ..none };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &margin).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (5.0, 8.0)]);
}

#[test]
fn refinements_find_the_vertex() {
    // R = 10 − (x − 7.3)² − 2(y − 4.6)² − c (x − 7.3)(y − 4.6)
    let quad = |c: f32| {
        Image::from_fn(15, 12, move |x, y| {
            let (dx, dy) = (x as f32 - 7.3, y as f32 - 4.6);
            10.0 - dx * dx - 2.0 * dy * dy - c * dx * dy
        })
    };
    let at = |img: &Image, refinement| {
        let k =
            select_corners(img.view(), &CornerParams { refinement, ..CornerParams::default() }).unwrap()[0];
        (k.row, k.col)
    };
    let near = |(r, c): (f32, f32)| (r - 7.3).abs() < 1e-4 && (c - 4.6).abs() < 1e-4;
    // no cross term: both are exact
    assert!(near(at(&quad(0.0), Refinement::Parabola)));
    assert!(near(at(&quad(0.0), Refinement::Quadratic)));
    // with a cross term only the 2-D fit is
    assert!(near(at(&quad(1.0), Refinement::Quadratic)));
    assert!(!near(at(&quad(1.0), Refinement::Parabola)));
    assert_eq!(at(&quad(1.0), Refinement::None), (7.0, 5.0));
}

#[test]
fn bad_input_is_typed() {
    let img = Image::filled(5, 5, 1.0);
    let e = Image::zeros(0, 3);
    assert!(matches!(gradients(&e, Border::Zero).unwrap_err(), FeaturesError::Conv(_)));
    assert!(matches!(
        harris_response(&e, &HarrisParams::default(), Border::Zero).unwrap_err(),
        FeaturesError::Conv(_)
    ));
    for sigma in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            smooth(&img, Smoothing::Gaussian { sigma }, Border::Zero).unwrap_err(),
            FeaturesError::InvalidSigma { .. }
        ));
        let h = HarrisParams { window: Window::Gaussian { sigma }, k: 0.04 };
        assert!(matches!(
            harris_response(&img, &h, Border::Zero).unwrap_err(),
            FeaturesError::InvalidSigma { .. }
        ));
    }
    for side in [0, 2, 4] {
        let h = HarrisParams { window: Window::Box { side }, k: 0.04 };
        assert_eq!(
            harris_response(&img, &h, Border::Zero).unwrap_err(),
            FeaturesError::InvalidWindow { side }
        );
    }
    for k in [0.0, -0.1, 0.25, 1.0, f32::NAN] {
        let h = HarrisParams { k, ..HarrisParams::default() };
        assert!(matches!(
            detect_corners(&img, &h, &CornerParams::default(), Border::Zero).unwrap_err(),
            FeaturesError::InvalidK { .. }
        ));
    }
    let q = CornerParams { quality_level: 1.5, ..CornerParams::default() };
    assert!(matches!(
        select_corners(img.view(), &q).unwrap_err(),
        FeaturesError::InvalidParameter { name: "quality_level", .. }
    ));
    let d = CornerParams { min_distance: f32::NAN, ..CornerParams::default() };
    assert!(matches!(
        select_corners(img.view(), &d).unwrap_err(),
        FeaturesError::InvalidParameter { name: "min_distance", .. }
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The fused magnitude agrees with the two convolutions on any image, within the
    /// rounding of a 6-term sum per gradient.
    #[test]
    fn fused_magnitude_matches_convolutions(
        (rows, cols, data) in (1usize..20, 1usize..90).prop_flat_map(|(r, c)| (Just(r), Just(c), proptest::collection::vec(-1.0f32..1.0, r * c))),
        b in 0usize..4,
    ) {
        let border = [Border::Zero, Border::Reflect, Border::Reflect101, Border::Wrap][b];
        let img = Image::new(rows, cols, data).unwrap();
        let m = gradient_magnitude(&img, border).unwrap();
        let h = convolve(&img, &kernels::sobel_h(), border).unwrap();
        let v = convolve(&img, &kernels::sobel_v(), border).unwrap();
        for p in 0..m.data().len() {
            let want = f64::from(h.data()[p]).hypot(f64::from(v.data()[p]));
            prop_assert!((f64::from(m.data()[p]) - want).abs() <= 16.0 * f64::from(f32::EPSILON) * 8.0);
        }
    }

    /// Harris is invariant to adding a constant and scales as the 4th power of contrast.
    #[test]
    fn harris_offset_and_scale(seed in any::<u64>(), offset in -1.0f32..1.0) {
        let img = noisy(&checkerboard(3, 6), 0.1, seed);
        let h = HarrisParams::default();
        let r = harris_response(&img, &h, Border::Reflect).unwrap();
        let shifted = Image::from_fn(18, 18, |x, y| img[(x, y)] + offset);
        let doubled = Image::from_fn(18, 18, |x, y| 2.0 * img[(x, y)]);
        let rs = harris_response(&shifted, &h, Border::Reflect).unwrap();
        let rd = harris_response(&doubled, &h, Border::Reflect).unwrap();
        let scale = r.data().iter().fold(0.0f32, |a, v| a.max(v.abs()));
        for p in 0..r.data().len() {
            prop_assert!((rs.data()[p] - r.data()[p]).abs() <= 1e-3 * scale);
            prop_assert!((rd.data()[p] - 16.0 * r.data()[p]).abs() <= 16.0 * 1e-5 * scale);
        }
    }
}
