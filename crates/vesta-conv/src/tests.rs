//! Tests of the filters against hand-computed fixtures and an independent naive
//! implementation (written here, in `f64`, with its own border rules), and property
//! tests of the invariants: linearity, shift equivariance, the flip, separability.

use crate::{
    Border, ConvError, Image, ImageView, Kernel, SEPARABLE_TOL, SeparableKernel, convolve, convolve_into,
    correlate, kernels,
};
use proptest::prelude::*;

const BORDERS: [Border; 6] = [
    Border::Zero,
    Border::Constant(0.75),
    Border::Replicate,
    Border::Reflect,
    Border::Reflect101,
    Border::Wrap,
];

/// Reads `I(p, q)` under `border`, by its own rules (mirroring by repeated reflection,
/// not by the engine's periodic formula).
fn read(img: &Image, p: isize, q: isize, border: Border) -> f64 {
    fn fold(mut i: isize, n: isize, border: Border) -> Option<isize> {
        match border {
            Border::Zero | Border::Constant(_) => (0..n).contains(&i).then_some(i),
            Border::Replicate => Some(i.clamp(0, n - 1)),
            Border::Wrap => Some(((i % n) + n) % n),
            Border::Reflect => {
                while !(0..n).contains(&i) {
                    i = if i < 0 { -i - 1 } else { 2 * n - 1 - i };
                }
                Some(i)
            }
            Border::Reflect101 => {
                if n == 1 {
                    return Some(0);
                }
                while !(0..n).contains(&i) {
                    i = if i < 0 { -i } else { 2 * n - 2 - i };
                }
                Some(i)
            }
        }
    }
    let (n, m) = (img.rows() as isize, img.cols() as isize);
    match (fold(p, n, border), fold(q, m, border)) {
        (Some(a), Some(b)) => f64::from(img[(a as usize, b as usize)]),
        _ => match border {
            Border::Constant(c) => f64::from(c),
            _ => 0.0,
        },
    }
}

/// The homework's equation (3), literally: `Σ_i Σ_j F(i, j) I(x − i, y − j)`, in `f64`.
fn naive_convolve(img: &Image, k: &Kernel, border: Border) -> Vec<f64> {
    let (m, n) = k.radius();
    let (m, n) = (m as isize, n as isize);
    let mut out = Vec::with_capacity(img.data().len());
    for x in 0..img.rows() as isize {
        for y in 0..img.cols() as isize {
            let mut s = 0.0;
            for i in -m..=m {
                for j in -n..=n {
                    s += f64::from(k.at(i, j)) * read(img, x - i, y - j, border);
                }
            }
            out.push(s);
        }
    }
    out
}

/// Rounding bound for a sum of `taps` products in `f32`: `γ_taps · Σ|F| · max|I|`
/// (Higham's bound for recursive summation, with one more ε for the products and the
/// rounding of the kernel entries themselves).
fn bound(img: &Image, k: &Kernel, border: Border) -> f64 {
    let taps = (k.rows() * k.cols()) as f64;
    let abs_sum: f64 = k.data().iter().map(|v| f64::from(v.abs())).sum();
    let max_i = img.data().iter().fold(f64::from(border.constant().abs()), |a, &v| a.max(f64::from(v.abs())));
    (taps + 2.0) * f64::from(f32::EPSILON) * abs_sum * max_i.max(1e-30)
}

fn assert_close(got: &Image, want: &[f64], tol: f64, what: &str) {
    for (p, (&g, &w)) in got.data().iter().zip(want).enumerate() {
        assert!(
            (f64::from(g) - w).abs() <= tol,
            "{what}: pixel ({}, {}) = {g}, want {w} (tol {tol:e})",
            p / got.cols(),
            p % got.cols()
        );
    }
}

fn asym3() -> Kernel {
    Kernel::from_rows([[1., 2., 3.], [4., 5., 6.], [7., 8., 9.]]).unwrap()
}

/// The homework's 4x4 image `I(x, y) = 4x + y` with `F = [1 2 3; 4 5 6; 7 8 9]`, zero
/// padded. Every entry computed by hand from equation (3) (and cross-checked with
/// `scipy.signal.convolve2d(I, F, mode="same", boundary="fill")`). For example
/// `(0, 0)`: only `F(−1,−1)·I(1,1) + F(−1,0)·I(1,0) + F(0,−1)·I(0,1) + F(0,0)·I(0,0)
/// = 5 + 8 + 4 + 0 = 17` stay inside the image.
#[test]
fn seed_4x4_example_every_pixel() {
    let img = Image::from_fn(4, 4, |x, y| (4 * x + y) as f32);
    let out = convolve(&img, &asym3(), Border::Zero).unwrap();
    let want =
        [[17., 41., 62., 59.], [72., 147., 192., 165.], [180., 327., 372., 297.], [239., 407., 446., 337.]];
    for x in 0..4 {
        for y in 0..4 {
            assert_eq!(out[(x, y)], want[x][y], "({x}, {y})");
        }
    }
    // and the correlation (no flip), e.g. (0, 0) = 5·0 + 6·1 + 8·4 + 9·5 = 83
    let cor = correlate(&img, &asym3(), Border::Zero).unwrap();
    let want = [
        [83., 139., 178., 121.],
        [198., 303., 348., 225.],
        [330., 483., 528., 333.],
        [181., 253., 274., 163.],
    ];
    for x in 0..4 {
        for y in 0..4 {
            assert_eq!(cor[(x, y)], want[x][y], "({x}, {y})");
        }
    }
}

/// The impulse response pins the flip: a convolution of a single 1 lays the kernel down
/// as its matrix is written (`out(x₀ + i, y₀ + j) = F(i, j)`), a correlation lays it
/// down rotated by 180°.
#[test]
fn delta_pins_the_flip() {
    let k = Kernel::new(3, 5, (1..=15).map(|v| v as f32).collect()).unwrap();
    let mut delta = Image::zeros(7, 9);
    delta[(3, 4)] = 1.0;
    let conv = convolve(&delta, &k, Border::Zero).unwrap();
    let corr = correlate(&delta, &k, Border::Zero).unwrap();
    for i in -1..=1isize {
        for j in -2..=2isize {
            let (x, y) = ((3 + i) as usize, (4 + j) as usize);
            assert_eq!(conv[(x, y)], k.at(i, j), "convolve at offset ({i}, {j})");
            assert_eq!(corr[(x, y)], k.at(-i, -j), "correlate at offset ({i}, {j})");
        }
    }
    let total: f32 = conv.data().iter().sum();
    assert_eq!(total, 120.0, "nothing outside the footprint");
}

#[test]
fn convolve_is_correlate_of_flipped_exactly() {
    let img = Image::from_fn(23, 70, |x, y| ((x * 31 + y * 17) % 13) as f32 / 13.0 - 0.4);
    let k = Kernel::new(5, 3, (0..15).map(|v| (v as f32 * 0.37).sin()).collect()).unwrap();
    let s = SeparableKernel::new(vec![0.1, -0.7, 0.3], vec![0.5, 0.2, -0.1, 0.9, 0.4]).unwrap();
    for b in BORDERS {
        assert_eq!(convolve(&img, &k, b).unwrap(), correlate(&img, &k.flipped(), b).unwrap(), "{b:?}");
        assert_eq!(convolve(&img, &s, b).unwrap(), correlate(&img, &s.flipped(), b).unwrap(), "{b:?}");
    }
}

/// Wide images take the vector path, several column strips and the overlapping tail;
/// each border rule against the naive sum.
#[test]
fn wide_images_match_naive_on_every_border() {
    let img = Image::from_fn(9, 1300, |x, y| (((x * 7919 + y * 104729) % 1000) as f32 / 1000.0) - 0.3);
    let full = Kernel::new(7, 7, (0..49).map(|v| ((v * 37 % 11) as f32 - 5.0) / 9.0).collect()).unwrap();
    let sep = kernels::gaussian(2.0).unwrap();
    let sep_full = sep.to_kernel();
    let asym_sep =
        SeparableKernel::new(vec![0.2, 0.5, 0.3], (0..9).map(|v| v as f32 - 3.5).collect()).unwrap();
    for b in BORDERS {
        let got = convolve(&img, &full, b).unwrap();
        assert_close(&got, &naive_convolve(&img, &full, b), bound(&img, &full, b), "7x7");
        let got = convolve(&img, &sep, b).unwrap();
        // two passes round twice: one bound per pass
        assert_close(
            &got,
            &naive_convolve(&img, &sep_full, b),
            2.0 * bound(&img, &sep_full, b),
            "gaussian(2)",
        );
        let k = asym_sep.to_kernel();
        let got = convolve(&img, &asym_sep, b).unwrap();
        assert_close(&got, &naive_convolve(&img, &k, b), 2.0 * bound(&img, &k, b), "3x9 separable");
    }
}

/// Whole rows through an L2-sized ring (the default where it fits, and what the
/// allocating calls append) and L1-sized column strips (forced here with
/// `FORCE_STRIPS`, as for wider images) only decide which pixels are computed together,
/// so the bits must agree: on images narrower and wider than a strip (3,000 columns: two
/// or more strips for every kernel here), for every kernel path and border.
#[test]
fn allocating_and_into_calls_give_the_same_bits() {
    let kernels_2d: Vec<Kernel> = [(3, 3), (5, 5), (7, 7), (1, 9), (3, 5)]
        .into_iter()
        .map(|(r, c)| {
            Kernel::new(r, c, (0..r * c).map(|v| ((v * 37 % 11) as f32 - 5.0) / 9.0).collect()).unwrap()
        })
        .collect();
    let separable = [
        kernels::gaussian(1.0).unwrap(),
        kernels::gaussian(2.0).unwrap(),
        kernels::gaussian(4.0).unwrap(),
        SeparableKernel::new(vec![0.2, 0.5, 0.3], (0..9).map(|v| v as f32 - 3.5).collect()).unwrap(),
    ];
    for (rows, cols) in [(7, 3000), (30, 700), (3, 5)] {
        let img = Image::from_fn(rows, cols, |x, y| (((x * 7919 + y * 104729) % 1000) as f32 / 1000.0) - 0.3);
        for b in BORDERS {
            let mut into = Image::zeros(rows, cols);
            let strips = |f: &mut dyn FnMut()| {
                crate::engine::FORCE_STRIPS.with(|s| s.set(true));
                f();
                crate::engine::FORCE_STRIPS.with(|s| s.set(false));
            };
            for k in &kernels_2d {
                strips(&mut || convolve_into(&img, k, b, &mut into).unwrap());
                assert_eq!(
                    convolve(&img, k, b).unwrap(),
                    into,
                    "{}x{} on {rows}x{cols}, {b:?}",
                    k.rows(),
                    k.cols()
                );
            }
            for (i, k) in separable.iter().enumerate() {
                strips(&mut || convolve_into(&img, k, b, &mut into).unwrap());
                assert_eq!(convolve(&img, k, b).unwrap(), into, "separable #{i} on {rows}x{cols}, {b:?}");
            }
        }
    }
}

/// `f32` rows read in place (by the unrolled 3x3 and 5x5 kernels, and by the horizontal
/// pass of separable filters) and the same rows streamed through border-extended copies
/// (forced here with `FORCE_RING`;
/// 8-bit input always takes it) give the same bits: on images narrower than a vector
/// chunk, as wide as one and wider, for every border, against both rules' edges.
#[test]
fn rows_read_in_place_give_the_ring_bits() {
    let borders = BORDERS.iter().copied().chain([Border::Constant(0.7)]);
    let asym = |n: usize| (0..n).map(|v| ((v * 37 % 11) as f32 - 5.0) / 9.0).collect::<Vec<_>>();
    let separable = [
        SeparableKernel::new(asym(3), asym(3)).unwrap(),
        SeparableKernel::new(asym(1), asym(7)).unwrap(),
        kernels::gaussian(2.0).unwrap(),
        kernels::gaussian(4.0).unwrap(),
    ];
    let full = [(3, 3), (5, 5)].map(|(r, c)| Kernel::new(r, c, asym(r * c)).unwrap());
    let filters =
        full.iter().map(|k| k as &dyn crate::Filter).chain(separable.iter().map(|k| k as &dyn crate::Filter));
    for k in filters {
        let (r, c) = k.shape();
        for b in borders.clone() {
            for (rows, cols) in [(1, 1), (2, 3), (4, 33), (9, 36), (17, 70), (6, 1000)] {
                let img = Image::from_fn(rows, cols, |x, y| {
                    (((x * 7919 + y * 104729) % 1000) as f32 / 1000.0) - 0.3
                });
                crate::engine::FORCE_RING.with(|s| s.set(true));
                let ring = convolve(&img, k, b).unwrap();
                crate::engine::FORCE_RING.with(|s| s.set(false));
                let direct = convolve(&img, k, b).unwrap();
                assert_eq!(direct.data().len(), ring.data().len());
                for (i, (d, g)) in direct.data().iter().zip(ring.data()).enumerate() {
                    assert_eq!(d.to_bits(), g.to_bits(), "{r}x{c} on {rows}x{cols}, {b:?}, pixel {i}");
                }
            }
        }
    }
}

/// The vertical pass of a separable filter in blocks of rows (the default) and one row
/// at a time (forced here with `FORCE_ONE_ROW`) gives the same bits: for heights that
/// leave every remainder of a block, widths below, at and beyond a vector chunk and in
/// column strips, `f32` and 8-bit input, every border, symmetric taps (the blocked
/// kernel), asymmetric ones and taps longer than the unrolled kernels.
#[test]
fn vertical_blocks_give_the_row_by_row_bits() {
    let asym = |n: usize| (0..n).map(|v| ((v * 37 % 11) as f32 - 5.0) / 9.0).collect::<Vec<_>>();
    let kernels = [
        kernels::gaussian_with_radius(0.8, 1).unwrap(),
        kernels::gaussian(1.0).unwrap(),
        kernels::gaussian(2.0).unwrap(),
        kernels::gaussian_with_radius(3.0, 12).unwrap(),
        kernels::gaussian(4.0).unwrap(),
        SeparableKernel::new(asym(3), asym(5)).unwrap(),
        SeparableKernel::new(asym(5), asym(3)).unwrap(),
        SeparableKernel::new(asym(7), asym(7)).unwrap(),
    ];
    let borders = BORDERS.iter().copied().chain([Border::Constant(0.7)]);
    for k in &kernels {
        for b in borders.clone() {
            // (rows, cols, column strips forced): 3,000 columns in strips of 256 or more
            let sizes =
                (1..=19).map(|r| (r, 33, false)).chain([(8, 1, false), (9, 31, false), (16, 32, false)]);
            for (rows, cols, strips) in sizes.chain([(25, 100, false), (11, 3000, true)]) {
                let bytes: Vec<u8> = (0..rows * cols).map(|i| (i * 7919 % 251) as u8).collect();
                let (img, bytes) = (
                    Image::from_fn(rows, cols, |x, y| {
                        (((x * 7919 + y * 104729) % 1000) as f32 / 1000.0) - 0.3
                    }),
                    crate::ImageView::new(rows, cols, &bytes[..]).unwrap(),
                );
                crate::engine::FORCE_STRIPS.with(|s| s.set(strips));
                crate::engine::FORCE_ONE_ROW.with(|s| s.set(true));
                let one = [convolve(&img, k, b).unwrap(), convolve(bytes, k, b).unwrap()];
                crate::engine::FORCE_ONE_ROW.with(|s| s.set(false));
                let blocks = [convolve(&img, k, b).unwrap(), convolve(bytes, k, b).unwrap()];
                let mut into = Image::zeros(rows, cols);
                convolve_into(&img, k, b, &mut into).unwrap();
                crate::engine::FORCE_STRIPS.with(|s| s.set(false));
                for (input, (one, blocks)) in ["f32", "u8"].iter().zip(one.iter().zip(&blocks)) {
                    let into = if *input == "f32" { &into } else { blocks };
                    for (i, ((o, g), t)) in one.data().iter().zip(blocks.data()).zip(into.data()).enumerate()
                    {
                        let what =
                            format!("{} taps on {rows}x{cols} {input}, {b:?}, pixel {i}", k.col().len());
                        assert_eq!(o.to_bits(), g.to_bits(), "{what}");
                        assert_eq!(o.to_bits(), t.to_bits(), "{what}, into");
                    }
                }
            }
        }
    }
}

#[test]
fn kernels_larger_than_the_image() {
    let img = Image::from_fn(2, 3, |x, y| (x * 3 + y) as f32 + 1.0);
    let k = Kernel::new(7, 9, (0..63).map(|v| (v % 5) as f32 - 2.0).collect()).unwrap();
    for b in BORDERS {
        let got = convolve(&img, &k, b).unwrap();
        assert_close(&got, &naive_convolve(&img, &k, b), bound(&img, &k, b), &format!("{b:?}"));
        let one = Image::filled(1, 1, 2.0);
        let got = convolve(&one, &k, b).unwrap();
        assert_close(&got, &naive_convolve(&one, &k, b), bound(&one, &k, b), &format!("1x1 {b:?}"));
    }
}

#[test]
fn bad_input_is_typed() {
    let k = kernels::gaussian3();
    let empty = Image::zeros(0, 5);
    assert_eq!(convolve(&empty, &k, Border::Zero).unwrap_err(), ConvError::EmptyImage { rows: 0, cols: 5 });
    let img = Image::zeros(3, 4);
    let mut wrong = Image::zeros(4, 3);
    assert_eq!(
        convolve_into(&img, &k, Border::Zero, &mut wrong).unwrap_err(),
        ConvError::ShapeMismatch { rows: 3, cols: 4, got_rows: 4, got_cols: 3 }
    );
    assert!(matches!(
        convolve(&img, &k, Border::Constant(f32::INFINITY)).unwrap_err(),
        ConvError::NonFiniteBorder { .. }
    ));
    assert!(matches!(
        ImageView::new(2, 2, &[0.0; 3]).unwrap_err(),
        ConvError::BufferLength { expected: 4, got: 3, .. }
    ));
}

/// An image of `rows × cols` values in `[−1, 1]`.
fn image(max_rows: usize, max_cols: usize) -> impl Strategy<Value = Image> {
    (1..=max_rows, 1..=max_cols).prop_flat_map(|(r, c)| {
        proptest::collection::vec(-1.0f32..1.0, r * c).prop_map(move |d| Image::new(r, c, d).unwrap())
    })
}

/// A kernel of odd size up to 7x7 with entries in `[−1, 1]`.
fn kernel() -> impl Strategy<Value = Kernel> {
    (0usize..4, 0usize..4).prop_flat_map(|(m, n)| {
        let (r, c) = (2 * m + 1, 2 * n + 1);
        proptest::collection::vec(-1.0f32..1.0, r * c).prop_map(move |d| Kernel::new(r, c, d).unwrap())
    })
}

fn odd_vec(max_radius: usize) -> impl Strategy<Value = Vec<f32>> {
    (0..=max_radius).prop_flat_map(|r| proptest::collection::vec(-1.0f32..1.0, 2 * r + 1))
}

fn border() -> impl Strategy<Value = Border> {
    (0usize..6).prop_map(|i| BORDERS[i])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn every_border_matches_naive(img in image(12, 150), k in kernel(), b in border()) {
        let got = convolve(&img, &k, b).unwrap();
        let want = naive_convolve(&img, &k, b);
        let tol = bound(&img, &k, b);
        for (g, w) in got.data().iter().zip(&want) {
            prop_assert!((f64::from(*g) - w).abs() <= tol, "{g} vs {w} (tol {tol:e})");
        }
    }

    #[test]
    fn separable_equals_full(img in image(10, 140), c in odd_vec(4), r in odd_vec(4), b in border()) {
        let s = SeparableKernel::new(c, r).unwrap();
        let full = s.to_kernel();
        let a = convolve(&img, &s, b).unwrap();
        let f = convolve(&img, &full, b).unwrap();
        // both are within their rounding bound of the exact sum
        let tol = 3.0 * bound(&img, &full, b);
        for (x, y) in a.data().iter().zip(f.data()) {
            prop_assert!((f64::from(*x) - f64::from(*y)).abs() <= tol);
        }
    }

    #[test]
    fn linearity((img, img2) in image(8, 100).prop_flat_map(|i| {
            let (r, c) = (i.rows(), i.cols());
            (Just(i), proptest::collection::vec(-1.0f32..1.0, r * c).prop_map(move |d| Image::new(r, c, d).unwrap()))
        }),
        k in kernel(), alpha in -2.0f32..2.0, b in prop_oneof![Just(Border::Zero), Just(Border::Reflect), Just(Border::Wrap)]) {
        // F * (αI + J) = α(F * I) + F * J for the homogeneous (non-constant) borders
        let mix = Image::new(img.rows(), img.cols(),
            img.data().iter().zip(img2.data()).map(|(a, c)| alpha * a + c).collect()).unwrap();
        let lhs = convolve(&mix, &k, b).unwrap();
        let (fi, fj) = (convolve(&img, &k, b).unwrap(), convolve(&img2, &k, b).unwrap());
        let tol = 4.0 * bound(&mix, &k, b) * (1.0 + f64::from(alpha.abs()));
        for p in 0..lhs.data().len() {
            let rhs = f64::from(alpha) * f64::from(fi.data()[p]) + f64::from(fj.data()[p]);
            prop_assert!((f64::from(lhs.data()[p]) - rhs).abs() <= tol);
        }
    }

    #[test]
    fn shift_equivariance(img in image(12, 90), k in kernel(), dx in 0usize..3, dy in 0usize..3) {
        // shifting the input by (dx, dy) shifts the output, wherever the kernel does
        // not reach the border in either image; same arithmetic, so exactly
        let shifted = Image::from_fn(img.rows(), img.cols(), |x, y| {
            if x >= dx && y >= dy { img[(x - dx, y - dy)] } else { 0.0 }
        });
        let (a, s) = (convolve(&img, &k, Border::Zero).unwrap(), convolve(&shifted, &k, Border::Zero).unwrap());
        let (m, n) = k.radius();
        for x in (m + dx)..img.rows().saturating_sub(m) {
            for y in (n + dy)..img.cols().saturating_sub(n) {
                prop_assert_eq!(s[(x, y)], a[(x - dx, y - dy)]);
            }
        }
    }

    #[test]
    fn separate_round_trips(c in odd_vec(4), r in odd_vec(4)) {
        let s = SeparableKernel::new(c, r).unwrap();
        let k = s.to_kernel();
        let back = k.separate().expect("an outer product is rank 1").to_kernel();
        let scale = k.data().iter().fold(0.0f32, |a, v| a.max(v.abs()));
        for (a, b) in k.data().iter().zip(back.data()) {
            // SEPARABLE_TOL relative to σ₁ ≥ max|F|, plus f32 rounding of the factors
            prop_assert!((a - b).abs() <= 1e-5 * scale.max(1e-30), "{a} vs {b}");
        }
    }

    #[test]
    fn rank_two_does_not_separate(a in odd_vec(3), b in odd_vec(3)) {
        prop_assume!(a.len() == b.len() && a.len() >= 3);
        // a aᵀ + e eᵀ with e the centre unit vector and a orthogonal enough to e
        let n = a.len();
        let mut d: Vec<f32> = (0..n * n).map(|p| a[p / n] * a[p % n]).collect();
        let mid = n / 2;
        prop_assume!(a.iter().enumerate().filter(|(i, _)| *i != mid).map(|(_, v)| v * v).sum::<f32>() > 0.1);
        d[mid * n + mid] += 1.0 + a[mid].abs() * 3.0;
        let _ = b;
        prop_assert!(Kernel::new(n, n, d).unwrap().separate().is_none());
    }
}

/// Automatic separation: a rank-1 kernel larger than 3x3 runs as its factors, bit for
/// bit, and agrees with the full 2-D sum to rounding; 3x3, 1-D and rank-2 kernels stay
/// whole.
#[test]
fn rank_one_kernels_separate_automatically() {
    let img = Image::from_fn(37, 150, |x, y| (((x * 7919 + y * 104_729) % 1000) as f32 / 1000.0) - 0.3);
    let c = [0.1f32, -0.4, 1.0, 0.3, 0.2];
    let r = [0.5f32, 0.25, -0.75];
    let matrix: Vec<f32> = c.iter().flat_map(|&a| r.iter().map(move |&b| a * b)).collect();
    let k = Kernel::new(5, 3, matrix).unwrap();
    let s = k.separable().expect("a 5x3 rank-1 kernel separates");
    for border in [Border::Zero, Border::Reflect101, Border::Wrap] {
        let auto = convolve(&img, &k, border).unwrap();
        assert_eq!(auto, convolve(&img, s, border).unwrap(), "the factors' bits, {border:?}");
        let full = convolve(&img, &k.clone().never_separate(), border).unwrap();
        let want = naive_convolve(&img, &k, border);
        for p in 0..auto.data().len() {
            let exact = want[p];
            // the bound of the docs: SEPARABLE_TOL·‖F‖_F + (rows + cols)·ε·Σ|F|, times max|I| = 1
            let sum_abs: f64 = k.data().iter().map(|v| f64::from(v.abs())).sum();
            let frob: f64 = k.data().iter().map(|v| f64::from(*v).powi(2)).sum::<f64>().sqrt();
            let bound = SEPARABLE_TOL * frob + 8.0 * f64::from(f32::EPSILON) * sum_abs;
            assert!((f64::from(auto.data()[p]) - exact).abs() <= bound, "separated at {p}");
            assert!((f64::from(full.data()[p]) - exact).abs() <= bound, "whole at {p}");
        }
        // the correlation flips both factors
        assert_eq!(
            correlate(&img, &k, border).unwrap(),
            convolve(&img, &k.flipped(), border).unwrap(),
            "{border:?}"
        );
    }
    assert!(kernels::gaussian3().separable().is_none());
    assert!(Kernel::new(1, 5, vec![1.0; 5]).unwrap().separable().is_none());
    let rank2 = Kernel::new(5, 5, (0..25).map(|i| if i % 6 == 0 { 1.0 } else { 0.0 }).collect()).unwrap();
    assert!(rank2.separable().is_none());
    // equality is of the matrices, whether they separate or not
    assert_eq!(k.clone().never_separate(), k);
}
