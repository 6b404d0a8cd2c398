//! Cross-crate integration tests. Module tree:
//! - `assets`: the sample photographs load, convert and filter end to end.
//! - `corners`: the strongest corners of the sample photographs, pinned.
//! - `kalman_kit`: the Kalman filter on the peer kit's own data, when it is present.
//! - `ransac_kit`: RANSAC on the peer kit's own points, when they are present.
//! - `par`: the threaded filters give the single-threaded bits.
mod assets;
mod corners;
mod kalman_kit;
mod par;
mod ransac_kit;
