//! The README's Rust blocks, compiled by `build.rs` and run here from the project root
//! (where the README's relative paths, such as `assets/camera.png`, point).

include!(concat!(env!("OUT_DIR"), "/readme_examples.rs"));

#[test]
fn readme_examples_run() {
    std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).expect("the project root");
    assert!(EXAMPLES.len() >= 5, "the README shows one example per crate");
    for (name, example) in EXAMPLES {
        if let Err(e) = example() {
            panic!("{name}: {e}");
        }
    }
}
