//! Gaussian pyramids and bilinear sampling: `pyr_down` against OpenCV's `cv2.pyrDown` on
//! a crop of the camera photograph (`fixtures/pyramid_camera.csv`, written by
//! `fixtures/make_pyramid_fixtures.py` from OpenCV, never from vesta), against a direct
//! 5 × 5 sum on every border and odd and even sizes, known answers, and bad input. A
//! missing fixture fails the test.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use vesta_conv::{Border, ConvError, Image, Pyramid, pyr_down, pyr_down_size, sample_bilinear};

#[test]
fn pyr_down_is_opencvs() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/pyramid_camera.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let photo = vesta_tests::load("camera.png");
    let crop = Image::from_fn(37, 52, |r, c| photo[(200 + r, 180 + c)]);
    let mut worst = 0.0f32;
    let mut count = 0;
    for (name, border) in
        [("reflect101", Border::Reflect101), ("reflect", Border::Reflect), ("replicate", Border::Replicate)]
    {
        let one = pyr_down(crop.view(), border).unwrap();
        let two = pyr_down(one.view(), border).unwrap();
        assert_eq!((one.rows(), one.cols(), two.rows(), two.cols()), (19, 26, 10, 13));
        for line in text.lines().skip(1).filter(|l| l.starts_with(&format!("{name},"))) {
            let f: Vec<&str> = line.split(',').collect();
            let (level, r, c): (usize, usize, usize) =
                (f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap());
            let want: f32 = f[4].parse().unwrap();
            let got = if level == 1 { one[(r, c)] } else { two[(r, c)] };
            worst = worst.max((got - want).abs());
            count += 1;
        }
    }
    println!("pyr_down vs cv2.pyrDown: {count} values, largest difference {worst:e}");
    assert_eq!(count, 3 * (19 * 26 + 10 * 13), "the fixture holds every value");
    assert!(worst <= 2.0 * f32::EPSILON, "{worst:e}");
}

/// The definition written out: every one of the 25 taps read through `Border::map_index`,
/// in `f64`, then every second pixel kept.
fn direct(img: &Image, border: Border) -> Vec<f64> {
    let w = [1.0, 4.0, 6.0, 4.0, 1.0];
    let (rows, cols) = (img.rows(), img.cols());
    let (or, oc) = pyr_down_size(rows, cols);
    let constant = match border {
        Border::Constant(v) => f64::from(v),
        _ => 0.0,
    };
    let mut out = Vec::new();
    for i in 0..or {
        for j in 0..oc {
            let mut s = 0.0;
            for (a, wa) in w.iter().enumerate() {
                for (b, wb) in w.iter().enumerate() {
                    let r = border.map_index(2 * i as isize + a as isize - 2, rows);
                    let c = border.map_index(2 * j as isize + b as isize - 2, cols);
                    let v = match (r, c) {
                        (Some(r), Some(c)) => f64::from(img[(r, c)]),
                        _ => constant,
                    };
                    s += wa * wb * v;
                }
            }
            out.push(s / 256.0);
        }
    }
    out
}

#[test]
fn pyr_down_is_the_definition_on_every_border_and_size() {
    let mut rng = StdRng::seed_from_u64(17);
    let mut worst = 0.0f64;
    for (rows, cols) in [(1, 1), (1, 7), (6, 1), (2, 3), (3, 2), (5, 4), (4, 5), (17, 10), (32, 33)] {
        let img = Image::from_fn(rows, cols, |_, _| rng.random_range(-1.0f32..1.0));
        for border in vesta_tests::BORDERS {
            let got = pyr_down(img.view(), border).unwrap();
            assert_eq!((got.rows(), got.cols()), pyr_down_size(rows, cols));
            for (g, d) in got.data().iter().zip(direct(&img, border)) {
                worst = worst.max((f64::from(*g) - d).abs());
            }
        }
    }
    println!("pyr_down vs the direct 5 x 5 sum: largest difference {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn pyr_down_keeps_constants_and_linear_ramps() {
    for border in [Border::Reflect101, Border::Reflect, Border::Replicate, Border::Wrap] {
        let out = pyr_down(Image::filled(9, 6, 0.375).view(), border).unwrap();
        assert!(out.data().iter().all(|&v| v == 0.375), "{border:?}");
    }
    // the symmetric kernel keeps a linear function where it sees no border
    let ramp = Image::from_fn(20, 24, |r, c| 0.25 * r as f32 - 0.125 * c as f32 + 1.0);
    let out = pyr_down(ramp.view(), Border::Zero).unwrap();
    for i in 1..out.rows() - 1 {
        for j in 1..out.cols() - 1 {
            assert_eq!(out[(i, j)], ramp[(2 * i, 2 * j)], "({i}, {j})");
        }
    }
    // a constant border reads the constant: an all-c image with Constant(c) stays c
    let out = pyr_down(Image::filled(7, 7, 2.0).view(), Border::Constant(2.0)).unwrap();
    assert!(out.data().iter().all(|&v| v == 2.0));
}

#[test]
fn pyramids_have_opencvs_level_sizes_and_refuse_bad_input() {
    let sizes = |p: &Pyramid<'_>| -> Vec<(usize, usize)> {
        (0..p.len()).map(|k| p.level(k).map(|l| (l.rows(), l.cols())).unwrap()).collect()
    };
    let big = Image::zeros(1080, 1920);
    let p = Pyramid::build(big.view(), 3, Border::Reflect101).unwrap();
    assert_eq!(sizes(&p), [(1080, 1920), (540, 960), (270, 480), (135, 240)]);
    let odd_img = Image::zeros(513, 7);
    let odd = Pyramid::build(odd_img.view(), 4, Border::Reflect101).unwrap();
    assert_eq!(sizes(&odd), [(513, 7), (257, 4), (129, 2), (65, 1), (33, 1)]);
    // the levels are pyr_down of each other
    let photo = vesta_tests::load("camera.png");
    let pp = Pyramid::build(photo.view(), 2, Border::Reflect).unwrap();
    let one = pyr_down(photo.view(), Border::Reflect).unwrap();
    assert_eq!(pp.level(1).unwrap().data(), one.data());
    assert_eq!(pp.level(2).unwrap().data(), pyr_down(one.view(), Border::Reflect).unwrap().data());
    assert_eq!(Pyramid::build(Image::zeros(4, 4).view(), 0, Border::Zero).unwrap().len(), 1);
    assert!(matches!(
        Pyramid::build(Image::zeros(4, 4).view(), 65, Border::Zero),
        Err(ConvError::TooLarge { what: "pyramid levels", .. })
    ));
    let empty = vesta_conv::ImageView::new(0, 5, &[]).unwrap();
    assert!(matches!(pyr_down(empty, Border::Zero), Err(ConvError::EmptyImage { .. })));
    assert!(matches!(Pyramid::build(empty, 1, Border::Zero), Err(ConvError::EmptyImage { .. })));
    assert!(matches!(
        pyr_down(Image::zeros(3, 3).view(), Border::Constant(f32::NAN)),
        Err(ConvError::NonFiniteBorder { .. })
    ));
}

#[test]
fn bilinear_sampling_is_exact_on_linear_images() {
    let img = Image::from_fn(6, 9, |r, c| 0.5 * r as f32 + 0.25 * c as f32 - 1.0);
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..200 {
        let (r, c) = (rng.random_range(0.0..=5.0), rng.random_range(0.0..=8.0));
        let want = 0.5 * r + 0.25 * c - 1.0;
        let got = f64::from(sample_bilinear(img.view(), r, c).unwrap());
        assert!((got - want).abs() < 1e-6, "({r}, {c}): {got} vs {want}");
    }
    // the pixels themselves, the last row and column included
    for (r, c) in [(0, 0), (5, 8), (5, 0), (0, 8), (3, 4)] {
        assert_eq!(sample_bilinear(img.view(), r as f64, c as f64), Some(img[(r, c)]));
    }
    for (r, c) in [(-1e-9, 0.0), (0.0, 8.000001), (5.5, 1.0), (f64::NAN, 1.0), (1.0, f64::INFINITY)] {
        assert_eq!(sample_bilinear(img.view(), r, c), None, "({r}, {c})");
    }
    let one = Image::filled(1, 1, 7.0);
    assert_eq!(sample_bilinear(one.view(), 0.0, 0.0), Some(7.0));
}
