//! SVG figures for the evaluation, on the `plotters` crate: a [`Figure`] is one or more
//! [`Panel`]s stacked top to bottom, each with its axis labels (units in them), any number of
//! [`Line`]s with a legend, ±σ [`Band`]s (the area between a lower and an upper line),
//! shaded x-intervals (GNSS outages) and, for a trajectory, equal axes.
//!
//! ```no_run
//! use ins_eval::plot::{Figure, Line, Panel};
//! let t_s = [0.0, 1.0, 2.0];
//! let est_v = [0.0, 0.1, 0.15];
//! let sigma_v = [0.2, 0.1, 0.05];
//! Figure::new("Offset of the yaw gyro")
//!     .panel(
//!         Panel::new("offset", "time, s", "b − b_nom, V")
//!             .estimate("estimate", &t_s, &est_v, &sigma_v, 2.0)
//!             .line(Line::truth("truth", t_s.iter().map(|&t| (t, 0.1 * t)).collect()))
//!             .shade("GNSS outage", &[(0.5, 1.5)]),
//!     )
//!     .write_svg(std::path::Path::new("offset.svg"))?;
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! Series longer than [`MAX_POINTS_PER_SERIES`] are thinned to the minimum and maximum of
//! each bucket of points, so spikes stay visible and a file stays small; points with a
//! non-finite coordinate are left out.

use std::path::Path;

use anyhow::{Context as _, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Most points drawn of one line or band edge (min/max thinning beyond).
pub const MAX_POINTS_PER_SERIES: usize = 2_000;

/// Default width of a figure, px.
pub const DEFAULT_WIDTH_PX: u32 = 1_000;
/// Default height of one panel, px.
pub const DEFAULT_PANEL_HEIGHT_PX: u32 = 320;

const MARGIN_PX: u32 = 12;
const X_LABEL_AREA_PX: u32 = 45;
const Y_LABEL_AREA_PX: u32 = 80;
const FONT: &str = "sans-serif";

/// A colour, 8-bit sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black: the truth.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// Grey: shaded intervals.
    pub const GREY: Rgb = Rgb(150, 150, 150);

    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Colours given in turn to series without one (Tableau 10, which stays apart for most
/// colour-blind readers).
pub const PALETTE: [Rgb; 8] = [
    Rgb(31, 119, 180),
    Rgb(214, 39, 40),
    Rgb(44, 160, 44),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(23, 190, 207),
];

/// One line series.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry (empty: none).
    pub name: String,
    /// Points `(x, y)` in axis units, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Colour; `None` takes the next of [`PALETTE`].
    pub color: Option<Rgb>,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Stroke width, px.
    pub width_px: u32,
}

impl Line {
    /// A solid line in the next palette colour.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            color: None,
            dashed: false,
            width_px: 1,
        }
    }

    /// The truth: black and dashed, drawn over the estimates.
    pub fn truth(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, points).color(Rgb::BLACK).dashed()
    }

    /// A line from separate x and y slices (the shorter one sets the length).
    pub fn from_xy(name: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self::new(name, x.iter().copied().zip(y.iter().copied()).collect())
    }

    /// With this colour.
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// With this stroke width, px.
    pub fn width_px(mut self, width_px: u32) -> Self {
        self.width_px = width_px.max(1);
        self
    }
}

/// The area between two lines over the same x, filled (a ±σ band).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend entry (empty: none).
    pub name: String,
    /// Abscissae, ascending.
    pub x: Vec<f64>,
    /// Lower edge at each `x`.
    pub lower: Vec<f64>,
    /// Upper edge at each `x`.
    pub upper: Vec<f64>,
    /// Colour (drawn translucent); `None` takes the next of [`PALETTE`].
    pub color: Option<Rgb>,
}

impl Band {
    /// A band between `lower` and `upper` over `x` (the shortest slice sets the length).
    pub fn new(name: impl Into<String>, x: &[f64], lower: &[f64], upper: &[f64]) -> Self {
        let n = x.len().min(lower.len()).min(upper.len());
        Self {
            name: name.into(),
            x: x[..n].to_vec(),
            lower: lower[..n].to_vec(),
            upper: upper[..n].to_vec(),
            color: None,
        }
    }

    /// `centre ± k·sigma` over `x`.
    pub fn around(
        name: impl Into<String>,
        x: &[f64],
        centre: &[f64],
        sigma: &[f64],
        k: f64,
    ) -> Self {
        let lower: Vec<f64> = centre.iter().zip(sigma).map(|(c, s)| c - k * s).collect();
        let upper: Vec<f64> = centre.iter().zip(sigma).map(|(c, s)| c + k * s).collect();
        Self::new(name, x, &lower, &upper)
    }

    /// With this colour.
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }
}

/// Shaded x-intervals spanning the panel's height (GNSS outages, stops).
#[derive(Debug, Clone, PartialEq)]
pub struct Shade {
    /// Legend entry (empty: none).
    pub name: String,
    /// Intervals `(x_start, x_end)`.
    pub intervals: Vec<(f64, f64)>,
    /// Colour (drawn translucent).
    pub color: Rgb,
}

/// One panel of a figure: a pair of axes and what is drawn on them.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the panel (empty: none).
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// Lines, drawn after bands and shades.
    pub lines: Vec<Line>,
    /// Bands, drawn under the lines.
    pub bands: Vec<Band>,
    /// Shaded intervals, drawn first.
    pub shades: Vec<Shade>,
    /// One unit is as long on both axes (a trajectory in metres).
    pub equal_axes: bool,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Height, px.
    pub height_px: u32,
}

impl Panel {
    /// An empty panel with its caption and axis labels (put the unit in each label).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            lines: Vec::new(),
            bands: Vec::new(),
            shades: Vec::new(),
            equal_axes: false,
            x_range: None,
            y_range: None,
            height_px: DEFAULT_PANEL_HEIGHT_PX,
        }
    }

    /// An x–y trajectory panel: equal axes, square-ish.
    pub fn trajectory(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        let mut panel = Self::new(title, x_label, y_label);
        panel.equal_axes = true;
        panel.height_px = 640;
        panel
    }

    /// Adds a line.
    pub fn line(mut self, line: Line) -> Self {
        self.lines.push(line);
        self
    }

    /// Adds a band.
    pub fn band(mut self, band: Band) -> Self {
        self.bands.push(band);
        self
    }

    /// Shades the x-intervals `(start, end)`, with one legend entry `name`.
    pub fn shade(mut self, name: impl Into<String>, intervals: &[(f64, f64)]) -> Self {
        self.shades.push(Shade {
            name: name.into(),
            intervals: intervals.to_vec(),
            color: Rgb::GREY,
        });
        self
    }

    /// An estimate with its `±k·σ` band in one colour: the line `name` and the band
    /// "`name` ±kσ".
    pub fn estimate(self, name: &str, x: &[f64], value: &[f64], sigma: &[f64], k: f64) -> Self {
        let color = PALETTE[(self.lines.len() + self.bands.len()) % PALETTE.len()];
        let band = Band::around(format!("{name} ±{k}σ"), x, value, sigma, k).color(color);
        self.band(band)
            .line(Line::from_xy(name, x, value).color(color))
    }

    /// Equal axes.
    pub fn equal_axes(mut self) -> Self {
        self.equal_axes = true;
        self
    }

    /// Fixes the x range.
    pub fn x_range(mut self, min: f64, max: f64) -> Self {
        self.x_range = Some((min, max));
        self
    }

    /// Fixes the y range.
    pub fn y_range(mut self, min: f64, max: f64) -> Self {
        self.y_range = Some((min, max));
        self
    }

    /// Sets the height, px.
    pub fn height_px(mut self, height_px: u32) -> Self {
        self.height_px = height_px.max(100);
        self
    }

    /// Data ranges: x over lines, bands and shades; y over lines and bands.
    fn data_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut x = Extent::default();
        let mut y = Extent::default();
        for line in &self.lines {
            for &(px, py) in &line.points {
                if px.is_finite() && py.is_finite() {
                    x.add(px);
                    y.add(py);
                }
            }
        }
        for band in &self.bands {
            for ((&bx, &lo), &hi) in band.x.iter().zip(&band.lower).zip(&band.upper) {
                if bx.is_finite() && lo.is_finite() && hi.is_finite() {
                    x.add(bx);
                    y.add(lo);
                    y.add(hi);
                }
            }
        }
        if x.is_empty() {
            for shade in &self.shades {
                for &(a, b) in &shade.intervals {
                    x.add(a);
                    x.add(b);
                }
            }
        }
        let (y0, y1) = y.padded(0.05);
        // Room above the data for the legend box in the upper right corner.
        let legend_rows = self.lines.iter().filter(|l| !l.name.is_empty()).count()
            + self.bands.iter().filter(|b| !b.name.is_empty()).count()
            + self.shades.iter().filter(|s| !s.name.is_empty()).count();
        let headroom = if legend_rows == 0 || self.equal_axes {
            0.0
        } else {
            0.08 * legend_rows as f64
        };
        (x.padded(0.0), (y0, y1 + headroom * (y1 - y0)))
    }
}

/// Smallest and largest of some finite values.
#[derive(Debug, Clone, Copy)]
struct Extent {
    min: f64,
    max: f64,
}

impl Default for Extent {
    fn default() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Extent {
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
    }

    fn is_empty(&self) -> bool {
        self.min > self.max
    }

    /// The range widened by `fraction` of its width on each side; an empty range is
    /// (0, 1), a single value `v ± 1` (or ± 1 % of `v`).
    fn padded(&self, fraction: f64) -> (f64, f64) {
        if self.is_empty() {
            return (0.0, 1.0);
        }
        let width = self.max - self.min;
        if width <= f64::EPSILON * self.max.abs().max(self.min.abs()) {
            let half = if self.max == 0.0 {
                1.0
            } else {
                0.01 * self.max.abs()
            };
            return (self.min - half, self.max + half);
        }
        (self.min - fraction * width, self.max + fraction * width)
    }
}

/// Widens one of the ranges so that a unit spans as many pixels on both axes.
fn equalise(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    width_px: f64,
    height_px: f64,
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (x1 - x0, y1 - y0);
    if !(w > 0.0 && h > 0.0 && width_px > 0.0 && height_px > 0.0) {
        return ((x0, x1), (y0, y1));
    }
    let per_px_x = w / width_px;
    let per_px_y = h / height_px;
    if per_px_x > per_px_y {
        let half = per_px_x * height_px / 2.0;
        let mid = (y0 + y1) / 2.0;
        ((x0, x1), (mid - half, mid + half))
    } else {
        let half = per_px_y * width_px / 2.0;
        let mid = (x0 + x1) / 2.0;
        ((mid - half, mid + half), (y0, y1))
    }
}

/// The finite points, thinned to at most `max` points (about) by keeping each bucket's
/// minimum and maximum in their order.
fn thinned(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.len() <= max || max < 4 {
        return finite;
    }
    let buckets = max / 2;
    let size = finite.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for chunk in finite.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

/// A figure: panels stacked top to bottom under an optional title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above all panels (empty: none).
    pub title: String,
    /// Width, px.
    pub width_px: u32,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// An empty figure of [`DEFAULT_WIDTH_PX`].
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            width_px: DEFAULT_WIDTH_PX,
            panels: Vec::new(),
        }
    }

    /// Adds a panel below the others.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the width, px.
    pub fn width_px(mut self, width_px: u32) -> Self {
        self.width_px = width_px.max(200);
        self
    }

    fn title_height_px(&self) -> u32 {
        if self.title.is_empty() { 0 } else { 40 }
    }

    /// Height, px: the title's and every panel's.
    pub fn height_px(&self) -> u32 {
        self.title_height_px() + self.panels.iter().map(|p| p.height_px).sum::<u32>()
    }

    /// The figure as an SVG document.
    pub fn render_svg(&self) -> anyhow::Result<String> {
        anyhow::ensure!(!self.panels.is_empty(), "a figure needs at least one panel");
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (self.width_px, self.height_px()))
                .into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
            let mut rest = root.clone();
            if !self.title.is_empty() {
                let (top, below) = rest.split_vertically(self.title_height_px());
                top.titled(&self.title, (FONT, 20))
                    .map_err(|e| anyhow!("{e}"))?;
                rest = below;
            }
            for (i, panel) in self.panels.iter().enumerate() {
                let (area, below) = rest.split_vertically(panel.height_px);
                draw_panel(&area, panel).with_context(|| format!("panel {i}"))?;
                rest = below;
            }
            root.present().map_err(|e| anyhow!("{e}"))?;
        }
        Ok(svg)
    }

    /// Writes the figure as an SVG file.
    pub fn write_svg(&self, path: &Path) -> anyhow::Result<()> {
        let svg = self.render_svg()?;
        std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))
    }
}

fn draw_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, panel: &Panel) -> anyhow::Result<()> {
    let area = if panel.title.is_empty() {
        area.clone()
    } else {
        area.titled(&panel.title, (FONT, 17))
            .map_err(|e| anyhow!("{e}"))?
    };
    let (data_x, data_y) = panel.data_ranges();
    let mut x = panel.x_range.unwrap_or(data_x);
    let mut y = panel.y_range.unwrap_or(data_y);
    if panel.equal_axes {
        let (w, h) = area.dim_in_pixel();
        let plot_w = f64::from(w.saturating_sub(4 * MARGIN_PX + Y_LABEL_AREA_PX));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN_PX + X_LABEL_AREA_PX));
        (x, y) = equalise(x, y, plot_w, plot_h);
    }
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN_PX)
        .margin_right(3 * MARGIN_PX)
        .x_label_area_size(X_LABEL_AREA_PX)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;

    let mut labelled = false;
    let mut next_color = 0_usize;
    let mut auto_color = |c: Option<Rgb>| {
        c.unwrap_or_else(|| {
            let c = PALETTE[next_color % PALETTE.len()];
            next_color += 1;
            c
        })
    };

    for shade in &panel.shades {
        let color = shade.color.plotters();
        let fill = color.mix(0.25).filled();
        let rects = shade
            .intervals
            .iter()
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(move |&(a, b)| Rectangle::new([(a, y.0), (b, y.1)], fill));
        let anno = chart.draw_series(rects).map_err(|e| anyhow!("{e}"))?;
        if !shade.name.is_empty() && !shade.intervals.is_empty() {
            labelled = true;
            anno.label(shade.name.as_str()).legend(move |(px, py)| {
                Rectangle::new([(px, py - 6), (px + 20, py + 6)], color.mix(0.25).filled())
            });
        }
    }

    for band in &panel.bands {
        let color = auto_color(band.color).plotters();
        let upper: Vec<(f64, f64)> = band
            .x
            .iter()
            .copied()
            .zip(band.upper.iter().copied())
            .collect();
        let lower: Vec<(f64, f64)> = band
            .x
            .iter()
            .copied()
            .zip(band.lower.iter().copied())
            .collect();
        let mut outline = thinned(&upper, MAX_POINTS_PER_SERIES);
        let mut bottom = thinned(&lower, MAX_POINTS_PER_SERIES);
        bottom.reverse();
        outline.extend(bottom);
        if outline.len() < 3 {
            continue;
        }
        let anno = chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                color.mix(0.2).filled(),
            )))
            .map_err(|e| anyhow!("{e}"))?;
        if !band.name.is_empty() {
            labelled = true;
            anno.label(band.name.as_str()).legend(move |(px, py)| {
                Rectangle::new([(px, py - 6), (px + 20, py + 6)], color.mix(0.2).filled())
            });
        }
    }

    for line in &panel.lines {
        let color = auto_color(line.color).plotters();
        let style = color.stroke_width(line.width_px);
        let points = thinned(&line.points, MAX_POINTS_PER_SERIES);
        if points.is_empty() {
            continue;
        }
        let anno = if line.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 6, 4, style))
                .map_err(|e| anyhow!("{e}"))?
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(|e| anyhow!("{e}"))?
        };
        if !line.name.is_empty() {
            labelled = true;
            anno.label(line.name.as_str()).legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 20, py)], color.stroke_width(2))
            });
        }
    }

    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    /// Checks that every element opened is closed in order (a small XML well-formedness
    /// check: tags, not attributes) and returns the element names seen.
    fn balanced_elements(svg: &str) -> Vec<String> {
        let mut stack: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        let mut rest = svg;
        while let Some(start) = rest.find('<') {
            let end = rest[start..].find('>').expect("unterminated tag") + start;
            let tag = &rest[start + 1..end];
            rest = &rest[end + 1..];
            if tag.starts_with('?') || tag.starts_with('!') {
                continue;
            }
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(name.trim()),
                    "mismatched </{name}>"
                );
            } else {
                let name = tag
                    .split(|c: char| c.is_whitespace() || c == '/')
                    .next()
                    .unwrap()
                    .to_owned();
                seen.push(name.clone());
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
        }
        assert!(stack.is_empty(), "unclosed elements {stack:?}");
        seen
    }

    fn sine(n: usize, scale: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.1;
                (t, scale * t.sin())
            })
            .collect()
    }

    #[test]
    fn a_figure_is_well_formed_svg_with_every_series() {
        let t: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.1).collect();
        let value: Vec<f64> = t.iter().map(|t| t.cos()).collect();
        let sigma = vec![0.2; t.len()];
        let figure = Figure::new("Test figure")
            .panel(
                Panel::new("errors", "time, s", "error, m")
                    .line(Line::new("north error", sine(200, 1.0)))
                    .line(Line::truth("truth", sine(200, 0.5)))
                    .shade("GNSS outage", &[(2.0, 4.0), (10.0, 12.5)]),
            )
            .panel(Panel::new("offset", "time, s", "b, V").estimate("b", &t, &value, &sigma, 2.0))
            .panel(
                Panel::trajectory("track", "east, m", "north, m")
                    .line(Line::new("solution", sine(100, 30.0)))
                    .line(Line::truth("truth", sine(100, 31.0))),
            );
        let svg = figure.render_svg().unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
        let elements = balanced_elements(&svg);
        let count = |name: &str| elements.iter().filter(|e| *e == name).count();
        // Two solid lines plus their legend swatches (plotters draws legend swatches as
        // polylines too); the dashed truths are many short paths.
        assert!(count("polyline") >= 4, "{}", count("polyline"));
        // The band.
        assert!(count("polygon") >= 1);
        // Two outage rectangles (plus the background and the legend boxes).
        assert!(count("rect") >= 3);
        for label in [
            "Test figure",
            "north error",
            "GNSS outage",
            "b ±2σ",
            "time, s",
            "north, m",
        ] {
            assert!(svg.contains(label), "{label} missing");
        }
    }

    #[test]
    fn thinning_keeps_extremes_and_drops_non_finite_points() {
        let mut points = sine(100_000, 1.0);
        points[50_000].1 = 7.0;
        points[60_000].1 = f64::NAN;
        let thin = thinned(&points, 1_000);
        assert!(thin.len() <= 1_002, "{}", thin.len());
        assert!(thin.iter().any(|p| p.1 == 7.0));
        assert!(thin.iter().all(|p| p.1.is_finite()));
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn equal_axes_give_a_unit_the_same_pixels() {
        let ((x0, x1), (y0, y1)) = equalise((0.0, 100.0), (0.0, 10.0), 800.0, 400.0);
        assert!(((x1 - x0) / 800.0 - (y1 - y0) / 400.0).abs() < 1e-12);
        assert_eq!((x0, x1), (0.0, 100.0));
        assert!((y0 + y1 - 10.0).abs() < 1e-12);
    }

    #[test]
    fn an_empty_figure_is_refused() {
        assert!(Figure::new("nothing").render_svg().is_err());
        let svg = Figure::new("")
            .panel(Panel::new("", "x, s", "y, m"))
            .render_svg()
            .unwrap();
        balanced_elements(&svg);
    }
}
