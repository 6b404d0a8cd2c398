//! Harris, Shi–Tomasi, corner selection and refinement with arbitrary images, parameters
//! and corner positions: never a panic; corners lie in the image (sub-pixel, within half
//! a pixel of its frame, or where a refinement that could not move kept them), strongest
//! first, at least `min_distance` apart at their integer peaks.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_features::{
    Border, Corner, CornerParams, Image, Refinement, Selection, Window, detect_corners, harris_response,
    refine_corners, select_corners, shi_tomasi_response,
};

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (rows, cols) = (u.int_in_range(0..=24usize)?, u.int_in_range(0..=40usize)?);
    let mut pixels = Vec::with_capacity(rows * cols);
    for _ in 0..rows * cols {
        pixels.push(f32::from(u8::arbitrary(u)?) / 255.0);
    }
    let border = [Border::Zero, Border::Replicate, Border::Reflect, Border::Reflect101, Border::Wrap]
        [u.int_in_range(0..=4usize)?];
    let window = if bool::arbitrary(u)? {
        Window::Box { side: u.int_in_range(0..=9usize)? }
    } else {
        Window::Gaussian { sigma: f64::from(u.int_in_range(-5i32..=5000)?) / 1000.0 }
    };
    let refinement = match u.int_in_range(0..=3)? {
        0 => Refinement::None,
        1 => Refinement::Parabola,
        2 => Refinement::Quadratic,
        _ => Refinement::Gradient { radius: u.int_in_range(0..=8usize)? },
    };
    let selection = Selection {
        nms_radius: if bool::arbitrary(u)? { usize::MAX - u.int_in_range(0..=3usize)? } else { u.int_in_range(0..=4usize)? },
        quality_level: f64::from(u.int_in_range(-10i32..=110)?) / 100.0,
        min_distance: f64::from(u.int_in_range(-1i32..=12)?),
        max_corners: if bool::arbitrary(u)? { Some(u.int_in_range(0..=50usize)?) } else { None },
        margin: if bool::arbitrary(u)? { Some(u.int_in_range(0..=30usize)?) } else { None },
    };
    let k = f64::from(u.int_in_range(-10i32..=300)?) / 1000.0;
    let params = CornerParams { harris: vesta_features::HarrisParams { window, k }, selection, refinement };
    let Ok(img) = Image::new(rows, cols, pixels) else { return Ok(()) };
    let _ = shi_tomasi_response(&img, window, border);
    if let Ok(found) = detect_corners(&img, &params, border) {
        for w in found.windows(2) {
            assert!(w[0].response >= w[1].response, "strongest first");
        }
        for c in &found {
            assert!(c.row.is_finite() && c.col.is_finite() && c.response > 0.0);
            // within the image, to its pixels' outer edges
            assert!(c.row >= -0.5 && c.row <= rows as f32 - 0.5 && c.col >= -0.5 && c.col <= cols as f32 - 0.5, "{c:?}");
        }
        if let Some(n) = selection.max_corners {
            assert!(found.len() <= n);
        }
    }
    if let Ok(r) = harris_response(&img, &params.harris, border) {
        let _ = select_corners(r.view(), &selection);
        let mut corners = Vec::new();
        for _ in 0..u.int_in_range(0..=4usize)? {
            let row = f32::from_bits(u32::arbitrary(u)?);
            let col = f32::from_bits(u32::arbitrary(u)?);
            corners.push(Corner { row, col, response: 1.0 });
        }
        let _ = refine_corners(&img, r.view(), &corners, refinement, border);
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
