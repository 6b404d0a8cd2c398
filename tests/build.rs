//! Turns every ```rust block of the project's README.md into a function of the `readme`
//! test, so that the README's examples compile and run as written. Each block becomes
//! the body of a `fn() -> Result<(), Box<dyn Error>>` with only the `use` lines it shows;
//! a block whose `use` lines name more than one vesta crate, or whose code reaches a crate
//! it did not import (say `image::open` without importing `image` from the vesta crate),
//! fails the build: a README example must need exactly one dependency.

use std::fmt::Write as _;
use std::path::Path;

/// Crates a user would have to add to their manifest to name them: the workspace's own
/// and every dependency of the tests crate (which is what the examples compile against).
const EXTERN: &[&str] = &[
    "image",
    "glam",
    "rand",
    "rand_distr",
    "faer",
    "proptest",
    "vesta_linalg",
    "vesta_conv",
    "vesta_features",
    "vesta_ransac",
    "vesta_estimate",
    "vesta_kalman",
];

fn main() {
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md");
    println!("cargo:rerun-if-changed={}", readme.display());
    let text = std::fs::read_to_string(&readme).unwrap_or_else(|e| panic!("{}: {e}", readme.display()));
    let mut blocks = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match &mut current {
            None if line.trim_start() == "```rust" => current = Some((i + 1, String::new())),
            Some((start, body)) => {
                if line.trim_start() == "```" {
                    blocks.push((*start, std::mem::take(body)));
                    current = None;
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
            None => {}
        }
    }
    assert!(current.is_none(), "README.md: an unclosed ```rust block");
    assert!(!blocks.is_empty(), "README.md has no ```rust block");
    let mut out = String::new();
    let mut names = Vec::new();
    for (start, body) in &blocks {
        check_one_dependency(*start, body);
        let name = format!("readme_line_{start}");
        writeln!(out, "/// README.md, the block at line {start}.").unwrap();
        writeln!(out, "fn {name}() -> Result<(), Box<dyn std::error::Error>> {{\n{body}    Ok(())\n}}\n")
            .unwrap();
        names.push(name);
    }
    writeln!(out, "/// One README block as a function.").unwrap();
    writeln!(out, "pub(crate) type Example = fn() -> Result<(), Box<dyn std::error::Error>>;\n").unwrap();
    writeln!(out, "/// Every README block, with the line it starts at.").unwrap();
    writeln!(out, "pub(crate) const EXAMPLES: &[(&str, Example)] = &[").unwrap();
    for n in &names {
        writeln!(out, "    (\"{n}\", {n}),").unwrap();
    }
    writeln!(out, "];").unwrap();
    let dest = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("readme_examples.rs");
    std::fs::write(dest, out).expect("writing the README examples");
}

fn check_one_dependency(start: usize, body: &str) {
    let uses: Vec<&str> = body.lines().map(str::trim).filter(|l| l.starts_with("use ")).collect();
    let roots: std::collections::BTreeSet<&str> =
        uses.iter().map(|u| u[4..].split("::").next().unwrap_or("").trim()).collect();
    let vesta: Vec<&&str> = roots.iter().filter(|r| r.starts_with("vesta_")).collect();
    assert!(
        vesta.len() <= 1 && roots.iter().all(|r| r.starts_with("vesta_") || *r == "std"),
        "README.md line {start}: the block's use lines name {roots:?}; an example must need one vesta crate only"
    );
    // every path root that is a crate must have been imported by name
    let imported: String = uses.join(" ");
    let code: String = body.lines().filter(|l| !l.trim().starts_with("use ")).collect::<Vec<_>>().join("\n");
    for krate in EXTERN {
        let mut rest = code.as_str();
        while let Some(at) = rest.find(&format!("{krate}::")) {
            let head = &rest[..at];
            let before = head.chars().next_back();
            // `krate::…` at the start of a path, or `::krate::…` (an absolute path)
            let absolute = head.ends_with("::")
                && !head[..head.len() - 2]
                    .chars()
                    .next_back()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_');
            if absolute || !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                let named = imported.contains(&format!("{krate},"))
                    || imported.contains(&format!("{krate}}}"))
                    || imported.contains(&format!(" {krate};"))
                    || imported.contains(&format!("::{krate};"));
                assert!(
                    named,
                    "README.md line {start}: `{krate}::` is used without being imported from the example's vesta crate"
                );
            }
            rest = &rest[at + krate.len() + 2..];
        }
    }
}
