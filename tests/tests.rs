//! Cross-crate integration tests. Module tree:
//! - `assets`: the sample photographs load, convert and filter end to end.
//! - `bad_input`: every crate's public API walked through bad input, error variants asserted.
//! - `corners`: the strongest corners of the sample photographs, pinned.
//! - `kalman_kit`: the Kalman filter on the first 2,000 steps of the peer kit's data
//!   (`fixtures/`), against filterpy's estimates.
//! - `pyramid`: Gaussian pyramids against OpenCV's `pyrDown` (`fixtures/`) and the
//!   definition, bilinear sampling.
//! - `ransac_kit`: RANSAC on the peer kit's 10,000 points (`fixtures/`).
//! - `nonlinear_filterpy`: the extended and unscented filters against filterpy's on a robot
//!   crossing ±π and a radar (`fixtures/`).
//! - `par`: the threaded filters give the single-threaded bits.
//! - `track`: pyramidal Lucas–Kanade on known motions.
//! - `simd_levels`: every SIMD level gives the baseline's bits.
mod assets;
mod bad_input;
mod bank;
mod corners;
mod kalman_kit;
mod nonlinear_filterpy;
mod par;
mod pyramid;
mod ransac_kit;
mod simd_levels;
mod track;
mod u8_input;
