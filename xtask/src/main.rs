//! `cargo xtask`: the project's automation, in Rust rather than shell scripts.
//!
//! - `cargo xtask ci`: every check that gates main, stopping at the first failure.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("ci") => ci(),
        Some("report") => {
            bail!("`cargo xtask report` is not built yet: it lands with issue #7 once the five crates exist")
        }
        Some("help") | Some("--help") | Some("-h") | None => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown task `{other}`\n\n{USAGE}"),
    }
}

const USAGE: &str = "usage: cargo xtask <task>

tasks:
  ci       fmt, clippy (-D warnings), tests (with doctests), docs (-D warnings), benches compile";

/// The workspace root: the parent of this crate's manifest directory.
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// One CI step: a name, a cargo command line, and extra environment.
struct Step {
    name: &'static str,
    args: &'static [&'static str],
    env: &'static [(&'static str, &'static str)],
}

const STEPS: &[Step] = &[
    Step { name: "format", args: &["fmt", "--all", "--check"], env: &[] },
    Step {
        name: "clippy",
        args: &["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"],
        env: &[],
    },
    Step { name: "tests", args: &["test", "--workspace"], env: &[] },
    Step {
        name: "docs",
        args: &["doc", "--workspace", "--no-deps"],
        env: &[("RUSTDOCFLAGS", "-D warnings")],
    },
    Step { name: "benches compile", args: &["bench", "--workspace", "--no-run"], env: &[] },
];

fn ci() -> Result<()> {
    let root = project_root();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let start = Instant::now();
    for (i, step) in STEPS.iter().enumerate() {
        eprintln!("==> [{}/{}] {}: cargo {}", i + 1, STEPS.len(), step.name, step.args.join(" "));
        let t = Instant::now();
        let status = Command::new(&cargo)
            .args(step.args)
            .envs(step.env.iter().copied())
            .current_dir(&root)
            .status()
            .with_context(|| format!("could not run cargo for step `{}`", step.name))?;
        if !status.success() {
            bail!(
                "ci failed at step `{}` (cargo {}, {status}); fix it and rerun `cargo xtask ci`",
                step.name,
                step.args.join(" ")
            );
        }
        eprintln!("    ok in {:.1} s", t.elapsed().as_secs_f64());
    }
    eprintln!("ci passed: {} steps in {:.1} s", STEPS.len(), start.elapsed().as_secs_f64());
    Ok(())
}
