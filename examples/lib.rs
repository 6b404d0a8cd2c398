//! Runnable examples of vesta; see `pipeline.rs` (`cargo run --example pipeline`).
