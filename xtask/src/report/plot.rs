//! Plots through `plotters`, each written as PNG (rendered in memory, encoded by the
//! `image` crate) and SVG. Text is drawn with the bundled DejaVu Sans through `ab_glyph`:
//! no system font or font library is involved.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font once; every call reports whether that succeeded.
fn register() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT).is_ok()) {
        Ok(())
    } else {
        Err(anyhow!("the bundled font does not load"))
    }
}

/// What a series draws.
pub(crate) enum Kind {
    /// A polyline.
    Line(Vec<(f64, f64)>),
    /// A dashed polyline.
    Dashed(Vec<(f64, f64)>),
    /// Markers of the given size.
    Points(Vec<(f64, f64)>, u32),
    /// A shaded band: `(x, low, high)`.
    Band(Vec<(f64, f64, f64)>),
}

/// One series with its legend entry.
pub(crate) struct Series {
    /// Legend text.
    pub(crate) name: String,
    /// What to draw.
    pub(crate) kind: Kind,
    /// Its colour.
    pub(crate) color: RGBColor,
    /// Stroke width of lines, in pixels (default 2).
    pub(crate) width: u32,
}

impl Series {
    /// A series.
    pub(crate) fn new(name: &str, color: RGBColor, kind: Kind) -> Self {
        Self { name: name.to_string(), kind, color, width: 2 }
    }

    /// The same series drawn with lines `width` pixels wide (a wide pale line under the
    /// others keeps a reference, the truth, visible beneath them).
    pub(crate) fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// Every `(x, y)` the series draws, lines sampled along their segments.
    fn points(&self) -> Vec<(f64, f64)> {
        match &self.kind {
            Kind::Points(p, _) => p.clone(),
            Kind::Line(p) | Kind::Dashed(p) => {
                let mut out = p.clone();
                for w in p.windows(2) {
                    let ((x0, y0), (x1, y1)) = (w[0], w[1]);
                    out.extend((1..16).map(|i| {
                        let t = f64::from(i) / 16.0;
                        (x0 + t * (x1 - x0), y0 + t * (y1 - y0))
                    }));
                }
                out
            }
            // the band's area, not only its edges: a legend must not cover it either
            Kind::Band(b) => b
                .iter()
                .flat_map(|&(x, lo, hi)| (0..=8).map(move |i| (x, lo + (hi - lo) * f64::from(i) / 8.0)))
                .collect(),
        }
    }
}

/// The label of a tick at `v` on an axis spanning `span`: as many decimals as the tick
/// spacing (about a tenth of the span) needs, never `-0`, and on an axis of whole numbers
/// (`integer`) only the whole ticks, without decimals.
fn tick_label(v: f64, span: f64, integer: bool) -> String {
    if integer {
        return if (v - v.round()).abs() < 1e-9 { format!("{}", v.round() as i64) } else { String::new() };
    }
    let step = span / 10.0;
    let decimals = if step > 0.0 { (-step.log10().floor()).clamp(0.0, 6.0) as usize } else { 1 };
    let s = format!("{v:.decimals$}");
    // zero as the other ticks are written, never as -0
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        format!("{:.decimals$}", 0.0)
    } else {
        s.replace('-', "\u{2212}")
    }
}

/// `true` if every value is a whole number and there are few enough of them for a tick each.
fn whole(values: impl Iterator<Item = f64>) -> bool {
    let mut any = false;
    for v in values {
        if (v - v.round()).abs() > 1e-9 {
            return false;
        }
        any = true;
    }
    any
}

/// A 2-D chart.
pub(crate) struct Chart {
    /// Title.
    pub(crate) title: String,
    /// Axis labels.
    pub(crate) x_label: String,
    /// Axis labels.
    pub(crate) y_label: String,
    /// The series, drawn in order.
    pub(crate) series: Vec<Series>,
    /// Pixel size.
    pub(crate) size: (u32, u32),
    /// Make one unit the same length on both axes (trajectories, point clouds).
    pub(crate) equal_aspect: bool,
}

impl Chart {
    /// A chart of the default size (900 × 560).
    pub(crate) fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series: Vec::new(),
            size: (900, 560),
            equal_aspect: false,
        }
    }

    /// Adds a series.
    pub(crate) fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        let mut see = |x: f64, y: f64| {
            if x.is_finite() && y.is_finite() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        };
        for s in &self.series {
            match &s.kind {
                Kind::Line(p) | Kind::Dashed(p) | Kind::Points(p, _) => {
                    p.iter().for_each(|&(x, y)| see(x, y));
                }
                Kind::Band(b) => b.iter().for_each(|&(x, lo, hi)| {
                    see(x, lo);
                    see(x, hi);
                }),
            }
        }
        if !x0.is_finite() {
            return ((0.0, 1.0), (0.0, 1.0));
        }
        let pad = |a: f64, b: f64| {
            let d = if b > a { 0.05 * (b - a) } else { 0.5 };
            (a - d, b + d)
        };
        let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
        if self.equal_aspect {
            // widen the narrower range so that units match the plot area's shape
            let (w, h) = (f64::from(self.size.0) - 120.0, f64::from(self.size.1) - 110.0);
            let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
            if dx / w > dy / h {
                let c = 0.5 * (yr.0 + yr.1);
                yr = (c - 0.5 * dx * h / w, c + 0.5 * dx * h / w);
            } else {
                let c = 0.5 * (xr.0 + xr.1);
                xr = (c - 0.5 * dy * w / h, c + 0.5 * dy * w / h);
            }
        }
        (xr, yr)
    }

    /// The corner of the plot area the legend covers least data in: the one whose box (a
    /// third of the width, a quarter of the height per legend line, at most half) holds the
    /// fewest drawn points.
    fn legend_corner(
        &self,
        xr: (f64, f64),
        yr: (f64, f64),
        all: &[(f64, f64)],
    ) -> (SeriesLabelPosition, usize) {
        let h = self.legend_height();
        let inside = |left: bool, top: bool| {
            all.iter()
                .filter(|&&(x, y)| {
                    let (u, v) = ((x - xr.0) / (xr.1 - xr.0), (y - yr.0) / (yr.1 - yr.0));
                    (if left { u <= 0.36 } else { u >= 0.64 }) && (if top { v >= 1.0 - h } else { v <= h })
                })
                .count()
        };
        [
            (SeriesLabelPosition::UpperRight, inside(false, true)),
            (SeriesLabelPosition::UpperLeft, inside(true, true)),
            (SeriesLabelPosition::LowerRight, inside(false, false)),
            (SeriesLabelPosition::LowerLeft, inside(true, false)),
        ]
        .into_iter()
        .min_by_key(|&(_, n)| n)
        .unwrap_or((SeriesLabelPosition::UpperRight, 0))
    }

    /// The legend box's height as a share of the plot's, about.
    fn legend_height(&self) -> f64 {
        let labelled = self.series.iter().filter(|s| !s.name.is_empty()).count();
        (0.07 * labelled as f64 + 0.04).min(0.5)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {}: {e:?}", self.title);
        root.fill(&WHITE).map_err(err)?;
        let (xr, mut yr) = self.bounds();
        let all: Vec<(f64, f64)> = self.series.iter().flat_map(Series::points).collect();
        // no corner free of data: raise the top of the plot by the legend's height, so
        // that the legend sits above the data instead of on it
        let (mut corner, covered) = self.legend_corner(xr, yr, &all);
        if covered > 0 && !self.equal_aspect {
            let h = self.legend_height();
            yr.1 += (yr.1 - yr.0) * h / (1.0 - h);
            corner = self.legend_corner(xr, yr, &all).0;
        }
        let (x_int, y_int) = (whole(all.iter().map(|p| p.0)), whole(all.iter().map(|p| p.1)));
        let (x_span, y_span) = (xr.1 - xr.0, yr.1 - yr.0);
        let x_fmt = move |v: &f64| tick_label(*v, x_span, x_int);
        let y_fmt = move |v: &f64| tick_label(*v, y_span, y_int);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .light_line_style(RGBColor(246, 246, 246))
            .draw()
            .map_err(err)?;
        for s in &self.series {
            let (color, width) = (s.color, s.width);
            let legend_line = move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(width.max(3)))
            };
            match &s.kind {
                Kind::Line(p) => {
                    let anno = chart
                        .draw_series(LineSeries::new(p.iter().copied(), color.stroke_width(width)))
                        .map_err(err)?;
                    if !s.name.is_empty() {
                        anno.label(&s.name).legend(legend_line);
                    }
                }
                Kind::Dashed(p) => {
                    // the swatch dashed like the series: two dashes and a gap
                    let legend_dashes = move |(x, y): (i32, i32)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (7, 0)], color.stroke_width(width.max(3)))
                            + PathElement::new(vec![(11, 0), (18, 0)], color.stroke_width(width.max(3)))
                    };
                    let anno = chart
                        .draw_series(DashedLineSeries::new(
                            p.iter().copied(),
                            6,
                            4,
                            color.stroke_width(width),
                        ))
                        .map_err(err)?;
                    if !s.name.is_empty() {
                        anno.label(&s.name).legend(legend_dashes);
                    }
                }
                Kind::Points(p, size) => {
                    let size = *size;
                    let anno = chart
                        .draw_series(p.iter().map(|&q| Circle::new(q, size, color.filled())))
                        .map_err(err)?;
                    if !s.name.is_empty() {
                        anno.label(&s.name).legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
                    }
                }
                Kind::Band(b) => {
                    let mut poly: Vec<(f64, f64)> = b.iter().map(|&(x, _, hi)| (x, hi)).collect();
                    poly.extend(b.iter().rev().map(|&(x, lo, _)| (x, lo)));
                    let anno = chart
                        .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.25).filled())))
                        .map_err(err)?;
                    if !s.name.is_empty() {
                        anno.label(&s.name).legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.mix(0.25).filled())
                        });
                    }
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(corner)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }

    /// Writes `<stem>.png` and `<stem>.svg` into `dir`; returns the two file names.
    pub(crate) fn save(&self, dir: &Path, stem: &str) -> Result<Vec<String>> {
        register()?;
        let (w, h) = self.size;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            self.draw(&root)?;
        }
        let png = format!("{stem}.png");
        image::RgbImage::from_raw(w, h, buf)
            .ok_or_else(|| anyhow!("plot buffer of the wrong size"))?
            .save(dir.join(&png))
            .map_err(|e| anyhow!("writing {png}: {e}"))?;
        let svg = format!("{stem}.svg");
        {
            let path = dir.join(&svg);
            let root = SVGBackend::new(&path, (w, h)).into_drawing_area();
            self.draw(&root)?;
        }
        Ok(vec![png, svg])
    }
}

/// Colours used throughout.
pub(crate) mod colors {
    use plotters::style::RGBColor;
    /// Truth.
    pub(crate) const TRUTH: RGBColor = RGBColor(30, 30, 30);
    /// Measurements.
    pub(crate) const MEASURED: RGBColor = RGBColor(160, 160, 160);
    /// Filter, estimate, fit.
    pub(crate) const ESTIMATE: RGBColor = RGBColor(31, 119, 180);
    /// Smoother.
    pub(crate) const SMOOTHED: RGBColor = RGBColor(214, 39, 40);
    /// Inliers.
    pub(crate) const INLIER: RGBColor = RGBColor(44, 160, 44);
    /// Outliers.
    pub(crate) const OUTLIER: RGBColor = RGBColor(214, 39, 40);
    /// Bounds, predictions.
    pub(crate) const BOUND: RGBColor = RGBColor(255, 127, 14);
}
