//! `cargo xtask`: the project's automation, in Rust rather than shell scripts.
//!
//! - `cargo xtask ci`: every check that gates main, stopping at the first failure, then the
//!   report built into a temporary folder and verified.
//! - `cargo xtask report [--out DIR] [--image PATH] [--seed N]`: the homework report.

mod report;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn main() {
    if let Err(e) = dispatch() {
        // one line: the error and its causes
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn dispatch() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("ci") => ci(),
        Some("deep") => deep(&args[1..]),
        Some("fuzz") => fuzz(&args[1..]),
        Some("report") => report_cmd(&args[1..]),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown task `{other}`\n\n{USAGE}"),
    }
}

const USAGE: &str = "usage: cargo xtask <task>

tasks:
  ci       fmt, clippy (-D warnings), tests (with doctests), docs (-D warnings), benches compile,
           then the report into a temporary folder, verified
  deep     the property tests with many more cases and a random seed (the seed is printed
           on failure), optimised: cargo xtask deep [CASES] (default 4096)
  fuzz     every cargo-fuzz target in fuzz/ for a while each (nightly and cargo-fuzz needed,
           not run by ci): cargo xtask fuzz [--time SECONDS] [TARGET…] (default 60 s each)
  report   the homework report: index.html, REPORT.md and every figure
           --out DIR     where to write it (default target/report)
           --image PATH  run Problem 1 on your own photograph instead of assets/camera.png
           --seed N      seed of every random draw (default 2024)";

fn parse_report_args(args: &[String]) -> Result<report::Options> {
    let mut opts =
        report::Options { out: project_root().join("target/report"), image: None, seed: 2024, verbose: true };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().cloned().with_context(|| format!("{name} needs a value"));
        match a.as_str() {
            "--out" => opts.out = PathBuf::from(value("--out")?),
            "--image" => opts.image = Some(PathBuf::from(value("--image")?)),
            "--seed" => {
                let v = value("--seed")?;
                opts.seed = v.parse().with_context(|| format!("--seed {v} is not a non-negative integer"))?;
            }
            other => bail!("unknown option `{other}` for report\n\n{USAGE}"),
        }
    }
    if let Some(p) = opts.image.as_ref().filter(|p| !p.is_file()) {
        bail!("--image {}: no such file", p.display());
    }
    Ok(opts)
}

fn report_cmd(args: &[String]) -> Result<()> {
    let opts = parse_report_args(args)?;
    println!("building the report in {}", opts.out.display());
    let summary = report::run(&opts)?;
    let failed = summary.checks.iter().filter(|c| !c.ok).count();
    println!(
        "report written to {} ({} files, {} checks, {} failed) in {:.1} s; open {}",
        summary.dir.display(),
        summary.artifacts.len(),
        summary.checks.len(),
        failed,
        summary.seconds,
        summary.dir.join("index.html").display()
    );
    // every file decodes, every formula renders, every check holds
    report::verify(&summary)?;
    Ok(())
}

/// The workspace root: the parent of this crate's manifest directory.
/// The checkout this run works in, found at run time: the nearest folder, from the
/// working directory up, that holds vesta's workspace manifest and `assets/` (with a
/// shared `CARGO_TARGET_DIR` or a moved checkout, the path the binary was built from may
/// be another checkout, or none).
fn project_root() -> PathBuf {
    let is_root = |d: &Path| {
        d.join("assets/camera.png").is_file()
            && std::fs::read_to_string(d.join("Cargo.toml")).is_ok_and(|t| t.contains("[workspace]"))
    };
    let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    if let Some(d) = cwd.ancestors().find(|d| is_root(d)) {
        return d.to_path_buf();
    }
    // run from outside the checkout (an installed xtask): the folder it was built in
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf);
    built.filter(|d| is_root(d)).unwrap_or(cwd)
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
    // property tests with a fixed seed: a red CI run is reproducible, never a coin toss
    Step { name: "tests", args: &["test", "--workspace"], env: &[("PROPTEST_RNG_SEED", PROPTEST_SEED)] },
    Step {
        name: "docs",
        args: &["doc", "--workspace", "--no-deps"],
        env: &[("RUSTDOCFLAGS", "-D warnings")],
    },
    Step { name: "benches compile", args: &["bench", "--workspace", "--no-run"], env: &[] },
    Step { name: "pipeline example", args: &["run", "--quiet", "--example", "pipeline"], env: &[] },
];

/// The seed of every property test in `cargo xtask ci`.
const PROPTEST_SEED: &str = "20241214";

/// `cargo xtask deep [CASES]`: every test, optimised, with `CASES` cases per property test
/// that does not fix its own count and a fresh seed (proptest prints it with a failure).
fn deep(args: &[String]) -> Result<()> {
    let cases = match args.first() {
        Some(n) => n.parse::<u32>().with_context(|| format!("CASES must be a number, got `{n}`"))?,
        None => 4096,
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    eprintln!("==> cargo test --workspace --release, PROPTEST_CASES={cases}, random seed");
    let status = Command::new(&cargo)
        .args(["test", "--workspace", "--release"])
        .env("PROPTEST_CASES", cases.to_string())
        .env_remove("PROPTEST_RNG_SEED")
        .current_dir(project_root())
        .status()
        .context("could not run cargo test")?;
    if !status.success() {
        bail!("deep tests failed ({status})");
    }
    Ok(())
}

/// The fuzz targets of `fuzz/`, in the order `cargo xtask fuzz` runs them.
const FUZZ_TARGETS: &[&str] = &[
    "convolve",
    "smooth_gradients",
    "corners",
    "ransac",
    "conditioning",
    "kalman",
    "kalman_bank",
    "kalman_bank_kinematic",
    "kalman_nonlinear",
    "track",
    "bytes_input",
];

/// `cargo xtask fuzz [--time SECONDS] [TARGET…]`: each target in turn under libFuzzer for
/// `SECONDS` (default 60), stopping at the first crash (its input is left in
/// `fuzz/artifacts/TARGET/`; turn it into a regression test in `tests/`).
fn fuzz(args: &[String]) -> Result<()> {
    let mut time = 60u64;
    let mut targets: Vec<&str> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--time" => {
                let v = it.next().context("--time needs a number of seconds")?;
                time = v.parse().with_context(|| format!("--time must be a number of seconds, got `{v}`"))?;
            }
            other => match FUZZ_TARGETS.iter().find(|t| **t == other) {
                Some(t) => targets.push(t),
                None => bail!("unknown fuzz target `{other}` (targets: {})", FUZZ_TARGETS.join(", ")),
            },
        }
    }
    if targets.is_empty() {
        targets = FUZZ_TARGETS.to_vec();
    }
    let dir = project_root().join("fuzz");
    for t in targets {
        eprintln!("==> fuzz {t} for {time} s");
        let status = Command::new("cargo")
            .args(["+nightly", "fuzz", "run", t, "--", &format!("-max_total_time={time}")])
            .current_dir(&dir)
            .status()
            .context("could not run `cargo +nightly fuzz` (rustup toolchain install nightly; cargo install cargo-fuzz)")?;
        if !status.success() {
            bail!("fuzz target `{t}` failed ({status}): see fuzz/artifacts/{t}/");
        }
    }
    Ok(())
}

fn ci() -> Result<()> {
    let root = project_root();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let start = Instant::now();
    for (i, step) in STEPS.iter().enumerate() {
        eprintln!("==> [{}/{}] {}: cargo {}", i + 1, STEPS.len() + 1, step.name, step.args.join(" "));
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
    eprintln!(
        "==> [{}/{}] report: built into a temporary folder, verified, built again and compared byte for byte",
        STEPS.len() + 1,
        STEPS.len() + 1
    );
    let t = Instant::now();
    let dir = std::env::temp_dir().join(format!("vesta-report-ci-{}", std::process::id()));
    let opts = report::Options { out: dir.clone(), image: None, seed: 2024, verbose: false };
    let result = report::run(&opts)
        .and_then(|s| report::verify(&s).map(|()| s))
        .and_then(|s| report::verify_reproducible(&s, &opts).map(|()| s));
    std::fs::remove_dir_all(&dir).ok();
    let summary = result.context("ci failed at step `report`")?;
    eprintln!(
        "    ok in {:.1} s: {} files decoded, {} checks hold",
        t.elapsed().as_secs_f64(),
        summary.artifacts.len(),
        summary.checks.len()
    );
    eprintln!("ci passed: {} steps in {:.1} s", STEPS.len() + 1, start.elapsed().as_secs_f64());
    Ok(())
}
