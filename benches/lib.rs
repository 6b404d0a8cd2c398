//! Inputs for the benchmark suite, made on the spot from `assets/` so that the
//! benchmarks run on a fresh clone: the camera photograph resized to the sizes that
//! `../shared/peers/make_inputs.py` uses (bilinear with half-pixel centres, as
//! `cv2.resize(..., INTER_LINEAR)`), as `f32` in `[0, 1]`.

use vesta_conv::Image;

/// The repository's `assets/` folder.
pub fn assets_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// `assets/camera.png` (512x512, 8-bit) as floats in `[0, 1]`.
pub fn camera() -> Image {
    let g = image::open(assets_dir().join("camera.png")).expect("assets/camera.png decodes").to_luma8();
    Image::from_luma8(&g)
}

/// Bilinear resize with half-pixel centres: destination pixel `d` samples the source at
/// `(d + ½)·(n_src / n_dst) − ½`, clamped to the image.
pub fn resize_bilinear(src: &Image, rows: usize, cols: usize) -> Image {
    let axis = |d: usize, n_dst: usize, n_src: usize| {
        let s = ((d as f64 + 0.5) * n_src as f64 / n_dst as f64 - 0.5).max(0.0);
        let i0 = (s.floor() as usize).min(n_src - 1);
        let i1 = (i0 + 1).min(n_src - 1);
        (i0, i1, (s - i0 as f64).min(1.0) as f32)
    };
    let xs: Vec<_> = (0..rows).map(|x| axis(x, rows, src.rows())).collect();
    let ys: Vec<_> = (0..cols).map(|y| axis(y, cols, src.cols())).collect();
    Image::from_fn(rows, cols, |x, y| {
        let (x0, x1, fx) = xs[x];
        let (y0, y1, fy) = ys[y];
        let top = src[(x0, y0)] * (1.0 - fy) + src[(x0, y1)] * fy;
        let bottom = src[(x1, y0)] * (1.0 - fy) + src[(x1, y1)] * fy;
        (top * (1.0 - fx) + bottom * fx).clamp(0.0, 1.0)
    })
}

/// The benchmark sizes: `(label, rows, cols)`.
pub const SIZES: [(&str, usize, usize); 2] = [("1080p", 1080, 1920), ("4K", 2160, 3840)];

/// An `_into` call: the input, then the images it writes.
pub type IntoCall = Box<dyn Fn(&Image, &mut [Image])>;

/// An allocating call and its `_into` twin on the same input (issue #14: the allocating
/// call may cost at most 5 % more). `alloc` drops what it returns; `into` writes into
/// `outputs` images of the input's shape.
pub struct Twin {
    /// The operation, as the criterion group and the interleaved table name it.
    pub name: &'static str,
    /// How many images the `_into` call writes.
    pub outputs: usize,
    /// The allocating call.
    pub alloc: Box<dyn Fn(&Image)>,
    /// The `_into` twin.
    pub into: IntoCall,
}

/// Every image operation of `vesta-conv` and `vesta-features` that has both forms, with
/// the peer kit's parameters: zero padding, the asymmetric 3x3 kernel, `gaussian3`,
/// σ = 2, Sobel, Harris with a 3x3 box and with a σ = 1 Gaussian window, Shi–Tomasi, the
/// structure tensor, `smooth`, `correlate`; then the threaded forms (`par`) of σ = 2, the
/// gradient magnitude and Harris.
pub fn twins() -> Vec<Twin> {
    use std::hint::black_box;
    use vesta_conv::{Border::Zero, Kernel, kernels, par};
    use vesta_features::{self as f, HarrisParams, Window, par as fpar};
    let asym = Kernel::new(3, 3, (1..=9).map(|v| v as f32 / 45.0).collect()).expect("valid kernel");
    let g3 = kernels::gaussian3();
    let g2 = kernels::gaussian(2.0).expect("valid sigma");
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.04 };
    let gauss1 = HarrisParams::default();
    let win = Window::Box { side: 3 };
    macro_rules! twin {
        ($name:literal, $n:literal, |$i:ident| $alloc:expr, |$j:ident, $o:ident| $into:expr) => {
            Twin {
                name: $name,
                outputs: $n,
                alloc: Box::new(move |$i: &Image| drop(black_box($alloc.expect("valid")))),
                into: Box::new(move |$j: &Image, $o: &mut [Image]| $into.expect("valid")),
            }
        };
    }
    let (a1, a2, g3a, g3b, g2a, g2b, g2c, g2d, g2e, g2f) =
        (asym.clone(), asym, g3.clone(), g3, g2.clone(), g2.clone(), g2.clone(), g2.clone(), g2.clone(), g2);
    vec![
        twin!("conv3x3_zeropad_asym", 1, |i| vesta_conv::convolve(i, &a1, Zero), |i, o| {
            vesta_conv::convolve_into(i, &a2, Zero, &mut o[0])
        }),
        twin!("gauss3x3_zeropad", 1, |i| vesta_conv::convolve(i, &g3a, Zero), |i, o| {
            vesta_conv::convolve_into(i, &g3b, Zero, &mut o[0])
        }),
        twin!("gauss_sigma2_zeropad", 1, |i| vesta_conv::convolve(i, &g2a, Zero), |i, o| {
            vesta_conv::convolve_into(i, &g2b, Zero, &mut o[0])
        }),
        twin!("sobel_gradients_zeropad", 2, |i| f::gradients(i, Zero), |i, o| {
            let (h, v) = o.split_at_mut(1);
            f::gradients_into(i, Zero, &mut h[0], &mut v[0])
        }),
        twin!("sobel_magnitude_zeropad", 1, |i| f::gradient_magnitude(i, Zero), |i, o| {
            f::gradient_magnitude_into(i, Zero, &mut o[0])
        }),
        twin!("sobel_orientation_zeropad", 1, |i| f::gradient_orientation(i, Zero), |i, o| {
            f::gradient_orientation_into(i, Zero, &mut o[0])
        }),
        twin!("harris_box3_zeropad", 1, |i| f::harris_response(i, &box3, Zero), |i, o| {
            f::harris_response_into(i, &box3, Zero, &mut o[0])
        }),
        twin!("harris_gauss1_zeropad", 1, |i| f::harris_response(i, &gauss1, Zero), |i, o| {
            f::harris_response_into(i, &gauss1, Zero, &mut o[0])
        }),
        twin!("shi_tomasi_box3_zeropad", 1, |i| f::shi_tomasi_response(i, win, Zero), |i, o| {
            f::shi_tomasi_response_into(i, win, Zero, &mut o[0])
        }),
        twin!("structure_tensor_box3_zeropad", 3, |i| f::structure_tensor(i, win, Zero), |i, o| {
            // the caller's three images, moved in and back out
            let [a, b, c] = [0, 1, 2].map(|k| std::mem::take(&mut o[k]));
            let mut m = f::StructureTensor { a, b, c };
            let r = f::structure_tensor_into(i, win, Zero, &mut m);
            [o[0], o[1], o[2]] = [m.a, m.b, m.c];
            r
        }),
        twin!("smooth_average3_zeropad", 1, |i| f::smooth(i, f::Smoothing::Average3, Zero), |i, o| {
            f::smooth_into(i, f::Smoothing::Average3, Zero, &mut o[0])
        }),
        twin!("correlate_sigma2_zeropad", 1, |i| vesta_conv::correlate(i, &g2e, Zero), |i, o| {
            vesta_conv::correlate_into(i, &g2f, Zero, &mut o[0])
        }),
        twin!("gauss_sigma2_zeropad_2threads", 1, |i| par::convolve(i, &g2c, Zero), |i, o| {
            par::convolve_into(i, &g2d, Zero, &mut o[0])
        }),
        twin!("sobel_magnitude_zeropad_2threads", 1, |i| fpar::gradient_magnitude(i, Zero), |i, o| {
            fpar::gradient_magnitude_into(i, Zero, &mut o[0])
        }),
        twin!("harris_box3_zeropad_2threads", 1, |i| fpar::harris_response(i, &box3, Zero), |i, o| {
            fpar::harris_response_into(i, &box3, Zero, &mut o[0])
        }),
    ]
}

/// A call on an image whose result is dropped (shareable, to run two copies at once).
pub type ImageCall = Box<dyn Fn(&Image) + Send + Sync>;

/// A single-threaded call and its threaded twin (`par`, rayon's threads) on the same
/// input, for issue #14's "≥ 1.85x on 2 cores at 4K".
pub struct ThreadPair {
    /// The operation.
    pub name: &'static str,
    /// On this thread.
    pub one: ImageCall,
    /// On rayon's threads.
    pub all: ImageCall,
}

/// The kit's kernels: the asymmetric 3x3 (`arange(1, 10) / 45`), `gaussian3` and
/// `gaussian(2.0)`, leaked so that every closure can hold them by reference (a few bytes
/// per call of the table builders below).
fn kit_kernels()
-> (&'static vesta_conv::Kernel, &'static vesta_conv::Kernel, &'static vesta_conv::SeparableKernel) {
    use vesta_conv::{Kernel, kernels};
    let asym = Kernel::new(3, 3, (1..=9).map(|v| v as f32 / 45.0).collect()).expect("valid kernel");
    (
        Box::leak(Box::new(asym)),
        Box::leak(Box::new(kernels::gaussian3())),
        Box::leak(Box::new(kernels::gaussian(2.0).expect("valid sigma"))),
    )
}

/// Every image operation with a threaded path, allocating, with the peer kit's
/// parameters (zero padding), and corner detection also under `Reflect101`: under zero
/// padding the photograph's frame holds the largest responses, so that no inner corner
/// reaches 1 % of them and the selection has nothing to space out.
pub fn thread_pairs() -> Vec<ThreadPair> {
    use std::hint::black_box;
    use vesta_conv::{Border, par};
    use vesta_features::{self as f, CornerParams, HarrisParams, Refinement, Window, par as fpar};
    let z = Border::Zero;
    let (asym, g3, g2) = kit_kernels();
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.04 };
    let gauss1 = HarrisParams::default();
    let corners: &'static CornerParams = Box::leak(Box::new(CornerParams {
        harris: gauss1,
        refinement: Refinement::Parabola,
        ..CornerParams::default()
    }));
    macro_rules! pair {
        ($name:literal, |$i:ident| $one:expr, $all:expr) => {
            ThreadPair {
                name: $name,
                one: Box::new(move |$i: &Image| drop(black_box($one.expect("valid")))),
                all: Box::new(move |$i: &Image| drop(black_box($all.expect("valid")))),
            }
        };
    }
    vec![
        pair!("conv3x3_zeropad_asym", |i| vesta_conv::convolve(i, asym, z), par::convolve(i, asym, z)),
        pair!("gauss3x3_zeropad", |i| vesta_conv::convolve(i, g3, z), par::convolve(i, g3, z)),
        pair!("gauss_sigma2_zeropad", |i| vesta_conv::convolve(i, g2, z), par::convolve(i, g2, z)),
        pair!("sobel_gradients_zeropad", |i| f::gradients(i, z), fpar::gradients(i, z)),
        pair!("sobel_magnitude_zeropad", |i| f::gradient_magnitude(i, z), fpar::gradient_magnitude(i, z)),
        pair!("harris_box3_zeropad", |i| f::harris_response(i, &box3, z), fpar::harris_response(i, &box3, z)),
        pair!(
            "harris_gauss1_zeropad",
            |i| f::harris_response(i, &gauss1, z),
            fpar::harris_response(i, &gauss1, z)
        ),
        pair!(
            "corners_harris_gauss1",
            |i| f::detect_corners(i, corners, z),
            fpar::detect_corners(i, corners, z)
        ),
        pair!(
            "corners_harris_gauss1_reflect101",
            |i| f::detect_corners(i, corners, Border::Reflect101),
            fpar::detect_corners(i, corners, Border::Reflect101)
        ),
    ]
}

/// An operation on an 8-bit image two ways: reading the bytes directly
/// (`ImageView<'_, u8>`, converted row by row) and converting the whole image first with
/// `Image::from_luma8` (the same bits; issue #14 asks the first to be at least as fast).
pub struct BytePair {
    /// The operation.
    pub name: &'static str,
    /// On the bytes.
    pub direct: ByteCall,
    /// Converting first.
    pub convert_first: ByteCall,
    /// The `f32` call on an image converted beforehand (what reading bytes is measured
    /// against when the conversion is not counted).
    pub on_f32: ImageCall,
}

/// A call on an 8-bit image whose result is dropped.
pub type ByteCall = Box<dyn Fn(&image::GrayImage)>;

/// The kit's image operations on 8-bit input (`../shared/peers` times OpenCV's on
/// `CV_8U`), each read directly and converted first.
pub fn byte_pairs() -> Vec<BytePair> {
    use std::hint::black_box;
    use vesta_conv::{Border::Zero, ImageView};
    use vesta_features::{self as f, HarrisParams, Window};
    let (asym, g3, g2) = kit_kernels();
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.04 };
    macro_rules! pair {
        ($name:literal, |$i:ident| $call:expr) => {
            BytePair {
                name: $name,
                direct: Box::new(move |g: &image::GrayImage| {
                    let $i = ImageView::from_luma8(g);
                    drop(black_box($call.expect("valid")));
                }),
                convert_first: Box::new(move |g: &image::GrayImage| {
                    let converted = Image::from_luma8(g);
                    let $i = &converted;
                    drop(black_box($call.expect("valid")));
                }),
                on_f32: Box::new(move |$i: &Image| drop(black_box($call.expect("valid")))),
            }
        };
    }
    vec![
        pair!("conv3x3_zeropad_asym", |i| vesta_conv::convolve(i, asym, Zero)),
        pair!("gauss3x3_zeropad", |i| vesta_conv::convolve(i, g3, Zero)),
        pair!("gauss_sigma2_zeropad", |i| vesta_conv::convolve(i, g2, Zero)),
        pair!("sobel_magnitude_zeropad", |i| f::gradient_magnitude(i, Zero)),
        pair!("harris_box3_zeropad", |i| f::harris_response(i, &box3, Zero)),
    ]
}

/// An `_into` call shareable across threads (each thread with its own output).
pub type IntoShared = Box<dyn Fn(&Image, &mut Image) + Send + Sync>;

/// A single-threaded `_into` call and its threaded twin: [`thread_pairs`] without the
/// allocation, so that the speed-up of the threads is measured apart from what fresh
/// memory costs.
pub struct ThreadIntoPair {
    /// The operation.
    pub name: &'static str,
    /// On this thread.
    pub one: IntoShared,
    /// On rayon's threads.
    pub all: IntoShared,
}

/// The operations of [`thread_pairs`] that have `_into` forms.
pub fn thread_into_pairs() -> Vec<ThreadIntoPair> {
    use vesta_conv::{Border::Zero, par};
    use vesta_features::{self as f, HarrisParams, Window, par as fpar};
    let (asym, g3, g2) = kit_kernels();
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.04 };
    let gauss1 = HarrisParams::default();
    macro_rules! pair {
        ($name:literal, |$i:ident, $o:ident| $one:expr, $all:expr) => {
            ThreadIntoPair {
                name: $name,
                one: Box::new(move |$i: &Image, $o: &mut Image| $one.expect("valid")),
                all: Box::new(move |$i: &Image, $o: &mut Image| $all.expect("valid")),
            }
        };
    }
    vec![
        pair!(
            "conv3x3_zeropad_asym",
            |i, o| vesta_conv::convolve_into(i, asym, Zero, o),
            par::convolve_into(i, asym, Zero, o)
        ),
        pair!(
            "gauss3x3_zeropad",
            |i, o| vesta_conv::convolve_into(i, g3, Zero, o),
            par::convolve_into(i, g3, Zero, o)
        ),
        pair!(
            "gauss_sigma2_zeropad",
            |i, o| vesta_conv::convolve_into(i, g2, Zero, o),
            par::convolve_into(i, g2, Zero, o)
        ),
        pair!(
            "sobel_magnitude_zeropad",
            |i, o| f::gradient_magnitude_into(i, Zero, o),
            fpar::gradient_magnitude_into(i, Zero, o)
        ),
        pair!(
            "harris_box3_zeropad",
            |i, o| f::harris_response_into(i, &box3, Zero, o),
            fpar::harris_response_into(i, &box3, Zero, o)
        ),
        pair!(
            "harris_gauss1_zeropad",
            |i, o| f::harris_response_into(i, &gauss1, Zero, o),
            fpar::harris_response_into(i, &gauss1, Zero, o)
        ),
    ]
}
