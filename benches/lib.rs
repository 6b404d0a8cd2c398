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
