//! The sample photographs in `assets/` load through the `image` crate, convert to
//! floats and back exactly, and filter end to end.

use vesta_conv::{Border, Image, convolve, kernels, par};

fn load(name: &str) -> image::GrayImage {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets").join(name);
    image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_luma8()
}

#[test]
fn photographs_round_trip_and_smooth() {
    for (name, rows, cols) in [("camera.png", 512, 512), ("text.png", 172, 448)] {
        let g = load(name);
        let img = Image::from_luma8(&g);
        assert_eq!((img.rows(), img.cols()), (rows, cols), "{name}");
        assert_eq!(img.to_luma8(), g, "{name}: u8 -> f32 -> u8 must be exact");
        let smooth = convolve(&img, &kernels::gaussian(1.5).unwrap(), Border::Reflect).unwrap();
        // smoothing with a unit-sum kernel and a reflecting border keeps the mean (up to
        // the tails the reflection folds back: none are lost) within rounding
        let mean = |i: &Image| i.data().iter().map(|&v| f64::from(v)).sum::<f64>() / i.data().len() as f64;
        assert!((mean(&smooth) - mean(&img)).abs() < 1e-5, "{name}");
        // and the threaded path gives the same bits
        let threaded = par::convolve(&img, &kernels::gaussian(1.5).unwrap(), Border::Reflect).unwrap();
        assert_eq!(threaded, smooth, "{name}");
    }
}
