//! `cargo xtask report`: the homework report, every artifact and every answer.
//!
//! The report is built in a fresh sibling folder (`<out>.partial-<pid>`) and moved to
//! `<out>` only when everything succeeded, so a failed run never leaves a folder that
//! looks complete. Each problem module returns its blocks and records its artifacts and
//! the checks that back its answers; `cargo xtask ci` runs the report into a temporary
//! folder and verifies them.

mod beyond;
mod doc;
mod p1;
mod p2;
mod p3;
mod p4;
mod plot;
mod tracking;

use anyhow::{Context, Result, anyhow, bail};
use std::path::{Path, PathBuf};
use std::time::Instant;
use vesta_conv::Image;

/// What the user asked for.
#[derive(Clone)]
pub(crate) struct Options {
    /// Output folder.
    pub(crate) out: PathBuf,
    /// A photograph to run Problem 1 on instead of `assets/camera.png`.
    pub(crate) image: Option<PathBuf>,
    /// Seed of every random draw.
    pub(crate) seed: u64,
    /// Print a line per artifact.
    pub(crate) verbose: bool,
}

/// A number that backs an answer, with the bound it must meet.
pub(crate) struct Check {
    /// What is checked.
    pub(crate) name: String,
    /// The value computed.
    pub(crate) value: f64,
    /// The bound, as text.
    pub(crate) bound: String,
    /// Whether it holds.
    pub(crate) ok: bool,
}

/// What a run produced.
pub(crate) struct Summary {
    /// Where the report is.
    pub(crate) dir: PathBuf,
    /// The files written (relative to `dir`).
    pub(crate) artifacts: Vec<String>,
    /// The checks.
    pub(crate) checks: Vec<Check>,
    /// Wall time.
    pub(crate) seconds: f64,
}

/// Shared state of a run: where to write, the seed, what was written and checked.
pub(crate) struct Ctx {
    dir: PathBuf,
    seed: u64,
    verbose: bool,
    artifacts: Vec<String>,
    checks: Vec<Check>,
}

impl Ctx {
    fn wrote(&mut self, name: &str) {
        if self.verbose {
            println!("  [report] {name}");
        }
        self.artifacts.push(name.to_string());
    }

    /// Records a check.
    fn check(&mut self, name: &str, value: f64, bound: &str, ok: bool) {
        self.checks.push(Check { name: name.to_string(), value, bound: bound.to_string(), ok });
    }

    /// A check that depends on a photograph: a check on the repository's own, an
    /// observation (recorded, never a failure) on a user's `--image`.
    fn check_on(&mut self, photo: &p1::Photo, name: &str, value: f64, bound: &str, ok: bool) {
        if photo.own {
            self.check(name, value, bound, ok);
        } else {
            let seen = if ok { "met" } else { "not met" };
            self.check(name, value, &format!("{bound} (observed on your image: {seen})"), true);
        }
    }

    /// Records a check that `value ≥ min`.
    fn at_least(&mut self, name: &str, value: f64, min: f64) {
        self.check(name, value, &format!("≥ {}", show(min)), value >= min);
    }

    /// Records a check that `value ≤ max`.
    fn at_most(&mut self, name: &str, value: f64, max: f64) {
        self.check(name, value, &format!("≤ {}", show(max)), value <= max);
    }

    /// Writes a grey image (clamped to [0, 1]) as 8-bit PNG.
    fn gray(&mut self, img: &Image, name: &str) -> Result<()> {
        img.to_luma8().save(self.dir.join(name)).with_context(|| format!("writing {name}"))?;
        self.wrote(name);
        Ok(())
    }

    /// Writes a grey image as PNG scaled to its own range (`Image::to_luma8_scaled`).
    fn gray_scaled(&mut self, img: &Image, name: &str) -> Result<()> {
        img.to_luma8_scaled().save(self.dir.join(name)).with_context(|| format!("writing {name}"))?;
        self.wrote(name);
        Ok(())
    }

    /// Writes an RGB image as PNG.
    fn rgb(&mut self, img: &image::RgbImage, name: &str) -> Result<()> {
        img.save(self.dir.join(name)).with_context(|| format!("writing {name}"))?;
        self.wrote(name);
        Ok(())
    }

    /// Grey images of one height side by side, 8 px of white between them.
    fn side_by_side(&mut self, imgs: &[&Image], name: &str) -> Result<()> {
        let h = imgs.iter().map(|i| i.rows()).max().unwrap_or(0);
        let w: usize = imgs.iter().map(|i| i.cols()).sum::<usize>() + 8 * imgs.len().saturating_sub(1);
        let mut out = Image::filled(h, w, 1.0);
        let mut y0 = 0;
        for img in imgs {
            for x in 0..img.rows() {
                for y in 0..img.cols() {
                    out.data_mut()[x * w + y0 + y] = img.get(x, y).unwrap_or(0.0);
                }
            }
            y0 += img.cols() + 8;
        }
        self.gray(&out, name)
    }

    /// Writes a chart as PNG and SVG; returns the PNG's name.
    fn chart(&mut self, chart: &plot::Chart, stem: &str) -> Result<String> {
        let files = chart.save(&self.dir, stem)?;
        for f in &files {
            self.wrote(f);
        }
        Ok(files[0].clone())
    }
}

fn load_photo(path: &Path, name: &str, stem: &str, own: bool) -> Result<p1::Photo> {
    let img = image::open(path).map_err(|e| anyhow!("cannot read image {}: {e}", path.display()))?;
    let gray = img.to_luma8();
    if gray.width() < 16 || gray.height() < 16 {
        bail!(
            "image {} is too small ({}x{}); Problem 1 needs at least 16x16",
            path.display(),
            gray.width(),
            gray.height()
        );
    }
    Ok(p1::Photo { name: name.to_string(), stem: stem.to_string(), image: Image::from_luma8(&gray), own })
}

/// The file that marks a folder as a report this command wrote (and may replace).
const MARKER: &str = ".vesta-report";

/// What the marker file says.
const MARKER_TEXT: &str =
    "This folder was written by `cargo xtask report`, which replaces it on its next run.\n";

/// Checks that `out` may receive a report: absent, an empty folder, or a folder holding
/// an earlier report (its marker file present). Anything else, a user's folder or a file,
/// is refused: the report never removes what it did not write.
fn check_destination(out: &Path) -> Result<()> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        bail!("--out {} is a file, not a folder: choose a new or empty folder", out.display());
    }
    if out.join(MARKER).is_file() {
        return Ok(());
    }
    let mut entries =
        std::fs::read_dir(out).with_context(|| format!("--out {}: cannot read the folder", out.display()))?;
    if entries.next().is_some() {
        bail!(
            "--out {} holds files that are not a vesta report (it has no {MARKER} marker); \
             nothing was written: choose a new or empty folder",
            out.display()
        );
    }
    Ok(())
}

/// Builds the report. On error nothing is left at `opts.out` that was not there before,
/// and no partial folder is left beside it; a folder that holds anything but an earlier
/// report (one with the marker file) is never replaced.
pub(crate) fn run(opts: &Options) -> Result<Summary> {
    let start = Instant::now();
    let root = super::project_root();
    let assets = root.join("assets");
    // inputs first: a bad --image fails before anything is written
    let main = match &opts.image {
        Some(p) => {
            let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("photo");
            let stem: String =
                stem.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
            // the file's name only: a user's folders stay out of the report
            let file =
                p.file_name().map_or_else(|| "photograph".to_string(), |f| f.to_string_lossy().into_owned());
            load_photo(p, &format!("photograph {file}"), &stem, false)?
        }
        None => {
            load_photo(&assets.join("camera.png"), "camera photograph (assets/camera.png)", "camera", true)?
        }
    };
    let second = load_photo(&assets.join("text.png"), "text photograph (assets/text.png)", "text", true)?;
    // the tracking appendix follows the repository's photograph, whatever --image is
    let camera = if main.own {
        main.image.clone()
    } else {
        load_photo(&assets.join("camera.png"), "camera photograph (assets/camera.png)", "camera", true)?.image
    };
    let out = &opts.out;
    // refuse a destination that holds anything but an earlier report, before writing a byte
    check_destination(out)?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if let Some(file) = parent.ancestors().find(|a| a.is_file()) {
        bail!("--out {}: {} is a file, not a folder", out.display(), file.display());
    }
    std::fs::create_dir_all(&parent)
        .with_context(|| format!("--out {}: cannot create the folder {}", out.display(), parent.display()))?;
    let file_name = out.file_name().ok_or_else(|| anyhow!("--out {} has no folder name", out.display()))?;
    let partial = parent.join(format!("{}.partial-{}", file_name.to_string_lossy(), std::process::id()));
    if partial.exists() {
        std::fs::remove_dir_all(&partial).ok();
    }
    std::fs::create_dir(&partial)
        .with_context(|| format!("--out {}: cannot write in {}", out.display(), parent.display()))?;
    let mut ctx = Ctx {
        dir: partial.clone(),
        seed: opts.seed,
        verbose: opts.verbose,
        artifacts: Vec::new(),
        checks: Vec::new(),
    };
    let finished = build(&mut ctx, &main, &second, &camera, opts)
        .and_then(|()| {
            std::fs::write(partial.join(MARKER), MARKER_TEXT).context("writing the report's marker file")
        })
        // checked again: the destination may have changed while the report was built
        .and_then(|()| check_destination(out))
        .and_then(|()| {
            if out.exists() {
                std::fs::remove_dir_all(out)
                    .with_context(|| format!("cannot replace the earlier report {}", out.display()))?;
            }
            std::fs::rename(&partial, out)
                .with_context(|| format!("cannot move the report to {}", out.display()))
        });
    if let Err(e) = finished {
        // every failure removes what this run wrote, and only that
        std::fs::remove_dir_all(&partial).ok();
        return Err(e);
    }
    Ok(Summary {
        dir: out.clone(),
        artifacts: ctx.artifacts,
        checks: ctx.checks,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn build(ctx: &mut Ctx, main: &p1::Photo, second: &p1::Photo, camera: &Image, opts: &Options) -> Result<()> {
    let mut blocks = vec![
        doc::heading(1, "vesta: the vision and estimation homework, computed"),
        doc::para(format!(
            "Every figure, table and number below was computed by the vesta crates when this report was built \
             (`cargo xtask report --seed {}`); the same seed gives the same files. Equation numbers are the homework's. \
             Each answer carries the numbers that back it; the checks, each a computed quantity against its bound, \
             are listed in the table at the end.",
            opts.seed
        )),
    ];
    blocks.extend(p1::run(ctx, main, second)?);
    blocks.extend(p2::run(ctx, main)?);
    blocks.extend(p3::run(ctx)?);
    blocks.extend(p4::run(ctx)?);
    blocks.extend(beyond::run(ctx)?);
    blocks.extend(tracking::run(ctx, camera)?);
    blocks.push(doc::heading(2, "Checks"));
    blocks.push(doc::para(
        "Each number the answers rely on, recomputed in this run, with the bound it must meet.",
    ));
    blocks.push(doc::Block::Table(
        vec!["check".into(), "value".into(), "bound".into(), "holds".into()],
        ctx.checks
            .iter()
            .map(|c| {
                vec![
                    c.name.clone(),
                    show(c.value),
                    c.bound.clone(),
                    if c.ok { "yes".into() } else { "**NO**".into() },
                ]
            })
            .collect(),
    ));
    let md = doc::markdown(&blocks);
    std::fs::write(ctx.dir.join("REPORT.md"), md).context("writing REPORT.md")?;
    ctx.wrote("REPORT.md");
    let html = doc::html("vesta: the homework report", &blocks, &ctx.dir)?;
    std::fs::write(ctx.dir.join("index.html"), html).context("writing index.html")?;
    ctx.wrote("index.html");
    Ok(())
}

/// A number for the checks table: integers as such, tiny or huge values in scientific
/// notation with at most three significant digits (`1e-12`, `2.34e-15`), the rest with
/// at most four decimals.
fn show(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() < 1e-3 || v.abs() >= 1e6 {
        let s = format!("{v:.2e}");
        match s.split_once('e') {
            Some((mantissa, exp)) => {
                format!("{}e{exp}", mantissa.trim_end_matches('0').trim_end_matches('.'))
            }
            None => s,
        }
    } else {
        format!("{v:.4}").trim_end_matches('0').to_string()
    }
}

/// Verifies a finished report: every artifact exists and decodes, and every check
/// holds. Used by `cargo xtask ci`.
pub(crate) fn verify(summary: &Summary) -> Result<()> {
    for a in &summary.artifacts {
        let path = summary.dir.join(a);
        let bytes = std::fs::read(&path).with_context(|| format!("artifact {a} is missing"))?;
        if a.ends_with(".png") {
            image::load_from_memory(&bytes).with_context(|| format!("artifact {a} does not decode"))?;
        } else if a.ends_with(".svg") {
            let text =
                String::from_utf8(bytes.clone()).with_context(|| format!("artifact {a} is not UTF-8"))?;
            if !(text.contains("<svg") && text.trim_end().ends_with("</svg>")) {
                bail!("artifact {a} is not a complete SVG");
            }
        } else if bytes.is_empty() {
            bail!("artifact {a} is empty");
        }
        // every formula renders: no renderer error, no formula left as code
        if a.ends_with(".html") {
            let text = String::from_utf8_lossy(&bytes);
            let bad = text.matches("tex-error").count() + text.matches("PARSE ERROR").count();
            if bad > 0 {
                bail!("artifact {a} has {bad} formula(s) the renderer could not parse");
            }
        }
    }
    let failed: Vec<&Check> = summary.checks.iter().filter(|c| !c.ok).collect();
    if !failed.is_empty() {
        let list: Vec<String> =
            failed.iter().map(|c| format!("{} = {} (needs {})", c.name, c.value, c.bound)).collect();
        bail!("{} report check(s) failed:\n  {}", failed.len(), list.join("\n  "));
    }
    for required in [
        "index.html",
        "REPORT.md",
        "p1q2_smoothed.png",
        "p2q3_ransac.png",
        "p3q3_car_estimate.png",
        "p4q3_trajectory.png",
    ] {
        if !summary.artifacts.iter().any(|a| a == required) {
            bail!("the report did not write {required}");
        }
    }
    Ok(())
}

/// The README's promise that a seed gives the same files: builds the report again with
/// the options of `summary`'s run into a sibling folder and compares every file, byte for
/// byte; the sibling is removed whatever the outcome.
pub(crate) fn verify_reproducible(summary: &Summary, opts: &Options) -> Result<()> {
    let again = summary.dir.with_file_name(format!(
        "{}.again-{}",
        summary.dir.file_name().map_or("report".into(), |n| n.to_string_lossy().into_owned()),
        std::process::id()
    ));
    let result = (|| {
        let second = run(&Options { out: again.clone(), ..opts.clone() })?;
        if second.artifacts != summary.artifacts {
            bail!("a second build with seed {} wrote other files: {:?}", opts.seed, second.artifacts);
        }
        for a in &summary.artifacts {
            let (x, y) = (std::fs::read(summary.dir.join(a))?, std::fs::read(again.join(a))?);
            if x != y {
                bail!("{a} differs between two builds with seed {}", opts.seed);
            }
        }
        Ok(())
    })();
    std::fs::remove_dir_all(&again).ok();
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder under the system's temporary folder.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vesta-report-test-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&d).ok();
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn opts(out: PathBuf) -> Options {
        Options { out, image: None, seed: 2024, verbose: false }
    }

    /// The error of a run that must fail.
    fn failure(out: PathBuf) -> String {
        match run(&opts(out)) {
            Ok(s) => panic!("the report was written to {}", s.dir.display()),
            Err(e) => format!("{e:#}"),
        }
    }

    /// Nothing named `*.partial-*` beside `dir`'s contents.
    fn no_partial(dir: &Path) -> bool {
        std::fs::read_dir(dir)
            .unwrap()
            .all(|e| !e.unwrap().file_name().to_string_lossy().contains(".partial-"))
    }

    #[test]
    fn a_users_folder_is_never_replaced() {
        let base = scratch("user");
        let out = base.join("mine");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("thesis.tex"), "my work").unwrap();
        let e = failure(out.clone());
        assert!(e.contains("not a vesta report"), "{e}");
        assert_eq!(std::fs::read_to_string(out.join("thesis.tex")).unwrap(), "my work");
        assert!(no_partial(&base));
        std::fs::remove_dir_all(&base).ok();
    }

    #[test]
    fn a_file_is_never_replaced_and_nothing_is_left_beside_it() {
        let base = scratch("file");
        let out = base.join("notes.txt");
        std::fs::write(&out, "keep me").unwrap();
        let e = failure(out.clone());
        assert!(e.contains("is a file"), "{e}");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
        // under a file: said so, and nothing created
        let e = failure(out.join("report"));
        assert!(e.contains("is a file, not a folder"), "{e}");
        assert!(no_partial(&base));
        std::fs::remove_dir_all(&base).ok();
    }

    #[test]
    fn a_photograph_without_straight_edges_is_written_and_passes() {
        let base = scratch("flat");
        let photo = base.join("flat.png");
        image::GrayImage::from_pixel(40, 30, image::Luma([128])).save(&photo).unwrap();
        let out = base.join("report");
        let summary =
            run(&Options { out: out.clone(), image: Some(photo), seed: 2024, verbose: false }).unwrap();
        verify(&summary).unwrap();
        assert!(summary.checks.iter().all(|c| c.ok), "an optional check failed the run");
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert!(html.contains("No straight feature was found in the photograph flat.png"));
        // the user's folders stay out of the report: the file's name only
        assert!(!html.contains(&base.display().to_string()));
        std::fs::remove_dir_all(&base).ok();
    }

    #[test]
    fn destinations_that_may_be_written() {
        let base = scratch("ok");
        assert!(check_destination(&base.join("new")).is_ok(), "absent");
        let empty = base.join("empty");
        std::fs::create_dir(&empty).unwrap();
        assert!(check_destination(&empty).is_ok(), "empty");
        let earlier = base.join("earlier");
        std::fs::create_dir(&earlier).unwrap();
        std::fs::write(earlier.join("index.html"), "old").unwrap();
        assert!(check_destination(&earlier).is_err(), "no marker");
        std::fs::write(earlier.join(MARKER), MARKER_TEXT).unwrap();
        assert!(check_destination(&earlier).is_ok(), "an earlier report");
        std::fs::remove_dir_all(&base).ok();
    }
}
