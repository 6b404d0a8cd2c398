//! Cross-crate integration tests. Module tree:
//! - `assets`: the sample photographs load, convert and filter end to end.
//! - `par`: the threaded filters give the single-threaded bits.
mod assets;
mod par;
