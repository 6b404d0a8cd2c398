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
}

impl Series {
    /// A series.
    pub(crate) fn new(name: &str, color: RGBColor, kind: Kind) -> Self {
        Self { name: name.to_string(), kind, color }
    }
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {}: {e:?}", self.title);
        root.fill(&WHITE).map_err(err)?;
        let (xr, yr) = self.bounds();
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
            .light_line_style(RGBColor(246, 246, 246))
            .draw()
            .map_err(err)?;
        for s in &self.series {
            let color = s.color;
            let legend_line =
                move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3));
            match &s.kind {
                Kind::Line(p) => {
                    chart
                        .draw_series(LineSeries::new(p.iter().copied(), color.stroke_width(2)))
                        .map_err(err)?
                        .label(&s.name)
                        .legend(legend_line);
                }
                Kind::Dashed(p) => {
                    chart
                        .draw_series(DashedLineSeries::new(p.iter().copied(), 6, 4, color.stroke_width(2)))
                        .map_err(err)?
                        .label(&s.name)
                        .legend(legend_line);
                }
                Kind::Points(p, size) => {
                    let size = *size;
                    chart
                        .draw_series(p.iter().map(|&q| Circle::new(q, size, color.filled())))
                        .map_err(err)?
                        .label(&s.name)
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
                }
                Kind::Band(b) => {
                    let mut poly: Vec<(f64, f64)> = b.iter().map(|&(x, _, hi)| (x, hi)).collect();
                    poly.extend(b.iter().rev().map(|&(x, lo, _)| (x, lo)));
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.25).filled())))
                        .map_err(err)?
                        .label(&s.name)
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.mix(0.25).filled())
                        });
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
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
