//! Cross-crate integration tests. Module tree:
//! - `assets`: the sample photographs load, convert and filter end to end.
//! - `corners`: the strongest corners of the sample photographs, pinned.
//! - `par`: the threaded filters give the single-threaded bits.
mod assets;
mod corners;
mod par;
