//! Cross-crate integration tests. Module tree:
//! - `assets`: the sample photographs load, convert and filter end to end.
mod assets;
