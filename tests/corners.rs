//! Regression: the strongest Harris corners of the two sample photographs, pinned.
//! The default response and selection (Gaussian σ = 1 window, k = 0.04, 1 % quality, 5 px
//! apart), with the parabola refinement and no margin (the defaults before the gradient
//! refinement and the detector's margin became the defaults), and OpenCV's default
//! border, `Reflect101`. `default_corners_avoid_the_frame` checks today's defaults.
//! A change here is a change of behaviour: explain it in the commit that updates them
//! (`VESTA_PRINT_GOLDEN=1 cargo test -p vesta-tests corners -- --nocapture` prints the
//! current values; nothing is rewritten automatically).

use vesta_features::{Border, CornerParams, Refinement, detect_corners};
use vesta_tests::load;

fn strongest(name: &str, n: usize) -> Vec<(f32, f32, f32)> {
    let img = load(name);
    let params = CornerParams::default().with_refinement(Refinement::Parabola).with_margin(0);
    let corners = detect_corners(&img, &params, Border::Reflect101).unwrap();
    corners.iter().take(n).map(|k| (k.row, k.col, k.response)).collect()
}

fn check(name: &str, want: &[(f32, f32, f32)]) {
    let got = strongest(name, want.len());
    if std::env::var_os("VESTA_PRINT_GOLDEN").is_some() {
        eprintln!("{name}: {:?}", strongest(name, 6));
    }
    assert_eq!(got.len(), want.len(), "{name}");
    for (g, w) in got.iter().zip(want) {
        assert!((g.0 - w.0).abs() < 1e-3 && (g.1 - w.1).abs() < 1e-3, "{name}: got {g:?}, want {w:?}");
        assert!((g.2 - w.2).abs() <= 1e-4 * w.2.abs(), "{name}: got {g:?}, want {w:?}");
    }
}

#[test]
fn camera_strongest_corners() {
    // the tripod and camera (rows 200–340, columns 170–330), then the man's coat
    check(
        "camera.png",
        &[
            (331.81573, 286.91925, 5.5197983),
            (209.19298, 178.55716, 3.6805587),
            (262.79956, 284.24066, 3.3787835),
            (331.00937, 309.27307, 3.189888),
            (503.30426, 237.8387, 2.494262),
            (231.55992, 325.7835, 2.3120978),
        ],
    );
}

#[test]
fn text_strongest_corners() {
    check(
        "text.png",
        &[
            (69.830505, 310.9807, 0.70350444),
            (55.94825, 65.16375, 0.5021298),
            (84.931694, 86.639305, 0.43745863),
            (91.14024, 389.8458, 0.42453957),
            (50.264347, 427.23276, 0.39872068),
            (66.00307, 43.37745, 0.3781461),
        ],
    );
}

#[test]
fn default_corners_avoid_the_frame() {
    // the documented defaults, border included (zero padding): no corner is made of the
    // image frame, while with no margin the frame's corners are found
    let img = load("camera.png");
    let (rows, cols) = (img.rows() as f32, img.cols() as f32);
    let near_frame =
        |k: &vesta_features::Corner| k.row < 5.0 || k.col < 5.0 || k.row > rows - 6.0 || k.col > cols - 6.0;
    let found = detect_corners(&img, &CornerParams::default(), Border::default()).unwrap();
    assert!(found.len() > 50, "{} corners", found.len());
    assert!(!found.iter().any(near_frame), "{:?}", found.iter().find(|k| near_frame(k)));
    let unguarded = detect_corners(&img, &CornerParams::default().with_margin(0), Border::Zero).unwrap();
    assert!(
        unguarded.iter().filter(|k| near_frame(k)).count() >= 3,
        "the frame's corners appear without the margin"
    );
}
