//! Shared fixtures for the integration tests.

use vesta_conv::Image;

/// `assets/<name>` decoded to 8-bit grey.
pub fn load_gray(name: &str) -> image::GrayImage {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets").join(name);
    image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_luma8()
}

/// `assets/<name>` as floats in `[0, 1]`.
pub fn load(name: &str) -> Image {
    Image::from_luma8(&load_gray(name))
}
