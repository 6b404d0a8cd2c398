//! Pyramids and pyramidal Lucas–Kanade with arbitrary images (some pixels NaN or huge),
//! borders, levels, windows, iteration limits, points and guesses (inside, on the edge,
//! far outside, non-finite): never a panic or a hang; a tracked point lies in the image's
//! pixel area
//! with a finite error; the pyramid's levels have OpenCV's sizes.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_conv::{Border, Image, Pyramid, pyr_down_size, sample_bilinear};
use vesta_features::{Corner, TrackParams, TrackStatus, track_features};

fn pixel(u: &mut Unstructured<'_>) -> Result<f32> {
    Ok(if u.ratio(1, 64)? { f32::from_bits(u32::arbitrary(u)?) } else { f32::from(u8::arbitrary(u)?) / 255.0 })
}

fn coord(u: &mut Unstructured<'_>, n: usize) -> Result<f32> {
    Ok(if u.ratio(1, 16)? { f32::from_bits(u32::arbitrary(u)?) } else { u.int_in_range(-400i32..=(n as i32 * 100 + 400))? as f32 / 100.0 })
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (rows, cols) = (u.int_in_range(1..=40usize)?, u.int_in_range(1..=40usize)?);
    let a = Image::new(rows, cols, (0..rows * cols).map(|_| pixel(u)).collect::<Result<_>>()?).expect("sized");
    let b = Image::new(rows, cols, (0..rows * cols).map(|_| pixel(u)).collect::<Result<_>>()?).expect("sized");
    let border = [Border::Zero, Border::Constant(0.25), Border::Replicate, Border::Reflect, Border::Reflect101, Border::Wrap]
        [u.int_in_range(0..=5usize)?];
    let levels = u.int_in_range(0..=5usize)?;
    let (Ok(pa), Ok(pb)) = (Pyramid::build(a.view(), levels, border), Pyramid::build(b.view(), levels, border)) else {
        return Ok(());
    };
    let (mut r, mut c) = (rows, cols);
    for k in 1..pa.len() {
        (r, c) = pyr_down_size(r, c);
        let l = pa.level(k).expect("a level");
        assert_eq!((l.rows(), l.cols()), (r, c));
    }
    let _ = sample_bilinear(a.view(), f64::from(coord(u, rows)?), f64::from(coord(u, cols)?));
    let params = TrackParams {
        window: u.int_in_range(0..=15usize)?,
        max_level: u.int_in_range(0..=levels + 1)?,
        max_iterations: u.int_in_range(0..=40usize)?,
        epsilon: f64::from(u.int_in_range(-1i32..=100)?) / 1000.0,
        min_eigenvalue: f64::from(u.int_in_range(-1i32..=100)?) / 1e6,
        forward_backward: if bool::arbitrary(u)? { Some(f64::from(u.int_in_range(-1i32..=100)?) / 10.0) } else { None },
    };
    let n = u.int_in_range(0..=6usize)?;
    let mut pts = Vec::with_capacity(n);
    for _ in 0..n {
        pts.push(Corner { row: coord(u, rows)?, col: coord(u, cols)?, response: 0.0 });
    }
    let guesses: Option<Vec<Corner>> = if bool::arbitrary(u)? {
        Some(pts.iter().map(|p| Corner { row: p.row + 1.5, col: p.col - 2.0, response: 0.0 }).collect())
    } else {
        None
    };
    if let Ok(tracks) = track_features(&pa, &pb, &pts, guesses.as_deref(), &params) {
        assert_eq!(tracks.len(), pts.len());
        for t in &tracks {
            if t.status == TrackStatus::Tracked {
                // within the image's pixel area (pixel centres at integers)
                assert!(t.row >= -0.5 && t.col >= -0.5 && t.row <= rows as f32 - 0.5 && t.col <= cols as f32 - 0.5, "{t:?}");
                assert!(t.error.is_finite() || a.data().iter().chain(b.data()).any(|v| !v.is_finite()), "{t:?}");
            }
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
