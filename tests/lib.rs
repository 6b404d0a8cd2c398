//! Shared fixtures for the integration tests.

use vesta_conv::{Border, Image};

/// Every border rule, with a constant that is neither 0 nor an image value.
pub const BORDERS: [Border; 6] = [
    Border::Zero,
    Border::Constant(-0.5),
    Border::Replicate,
    Border::Reflect,
    Border::Reflect101,
    Border::Wrap,
];

/// `assets/<name>` decoded to 8-bit grey.
pub fn load_gray(name: &str) -> image::GrayImage {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets").join(name);
    image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_luma8()
}

/// `assets/<name>` as floats in `[0, 1]`.
pub fn load(name: &str) -> Image {
    Image::from_luma8(&load_gray(name))
}

/// A file of the peer kit's data (`bash ../shared/peers/setup.sh` writes it to
/// `$PEERS_WORK/data`, by default `~/.cache/vesta-peers/data`), if it is on this machine.
pub fn kit_file(name: &str) -> Option<std::path::PathBuf> {
    let dir = match std::env::var_os("PEERS_WORK") {
        Some(w) => std::path::PathBuf::from(w).join("data"),
        None => std::path::PathBuf::from(std::env::var_os("HOME")?).join(".cache/vesta-peers/data"),
    };
    let path = dir.join(name);
    path.is_file().then_some(path)
}

/// The numeric columns after the first `skip` of a CSV with a header line.
///
/// # Panics
/// If the file cannot be read or holds a field that is not a number (a broken fixture).
pub fn read_csv(path: &std::path::Path, skip: usize) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').skip(skip).map(|v| v.parse().expect("a number")).collect())
        .collect()
}

/// A xorshift64 stream from `seed` (0 is moved to 1): cheap deterministic pixels for
/// property tests, whose shrinking then acts on the seed.
pub fn xorshift(seed: u64) -> impl FnMut() -> u64 {
    let mut s = seed | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    }
}
