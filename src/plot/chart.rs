//! 2D charts: line, marker and histogram series on linear or log10 axes,
//! with title, axis labels, ticks, grid and legend.
//!
//! Build a [`Chart`] (builder methods or public fields), then
//! [`render`] it to a [`Canvas`]. [`render_with_layout`] also returns the
//! data-to-pixel mapping, and [`Chart::to_csv`] the plotted numbers.

use crate::plot::canvas::{Align, BLACK, Canvas, Marker, Rgb, WHITE, mix, text_height, text_width};
use crate::plot::colormap::series_color;

/// Axis scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AxisScale {
    /// Linear axis.
    #[default]
    Linear,
    /// Base-10 logarithmic axis (non-positive values are not drawn).
    Log10,
}

/// One chart axis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Axis {
    /// Axis label (empty for none).
    pub label: String,
    /// Linear or logarithmic.
    pub scale: AxisScale,
    /// Explicit data range `(lo, hi)`; `None` fits the data with 5 % padding.
    pub range: Option<(f64, f64)>,
}

/// How a series is drawn. Widths and sizes are in pixels at text scale 1
/// and grow with the chart's text scale (see [`Chart::font_scale`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Straight segments between consecutive points.
    Line {
        /// Line width.
        width: f64,
    },
    /// A marker at each point.
    Markers {
        /// Marker shape.
        marker: Marker,
        /// Marker diameter / side.
        size: f64,
    },
    /// Line and markers.
    LineMarkers {
        /// Line width.
        width: f64,
        /// Marker shape.
        marker: Marker,
        /// Marker diameter / side.
        size: f64,
    },
    /// Histogram outline; `x` holds bin edges (`y.len() + 1` of them) or bin centres.
    Steps {
        /// Line width.
        width: f64,
    },
    /// Filled histogram bars; `x` holds bin edges (`y.len() + 1` of them) or bin centres.
    Bars,
}

/// A data series. Points with a non-finite coordinate (or a non-positive one
/// on a log axis) are skipped, and break lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not listed).
    pub name: String,
    /// x values (bin edges or centres for [`Style::Steps`] and [`Style::Bars`]).
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
    /// Colour; `None` picks [`series_color`] by position.
    pub color: Option<Rgb>,
}

const LINE_WIDTH: f64 = 1.5;
const MARKER_SIZE: f64 = 6.0;

impl Series {
    fn new(name: &str, x: &[f64], y: &[f64], style: Style) -> Self {
        Self {
            name: name.to_string(),
            x: x.to_vec(),
            y: y.to_vec(),
            style,
            color: None,
        }
    }

    /// Line through `(x[i], y[i])`.
    pub fn line(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(name, x, y, Style::Line { width: LINE_WIDTH })
    }

    /// Filled circles at `(x[i], y[i])`.
    pub fn markers(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(
            name,
            x,
            y,
            Style::Markers {
                marker: Marker::Circle,
                size: MARKER_SIZE,
            },
        )
    }

    /// Line with filled circles at the points.
    pub fn line_markers(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(
            name,
            x,
            y,
            Style::LineMarkers {
                width: LINE_WIDTH,
                marker: Marker::Circle,
                size: MARKER_SIZE,
            },
        )
    }

    /// Histogram bars: `counts[i]` over `[edges[i], edges[i+1])`.
    pub fn histogram(name: &str, edges: &[f64], counts: &[f64]) -> Self {
        Self::new(name, edges, counts, Style::Bars)
    }

    /// Histogram outline: `counts[i]` over `[edges[i], edges[i+1])`.
    pub fn steps(name: &str, edges: &[f64], counts: &[f64]) -> Self {
        Self::new(name, edges, counts, Style::Steps { width: LINE_WIDTH })
    }

    /// Line through `f` sampled at `n ≥ 2` points from `lo` to `hi`, evenly
    /// spaced in `x` or (for [`AxisScale::Log10`]) in `log10 x` — e.g. a fitted curve.
    pub fn function(name: &str, lo: f64, hi: f64, n: usize, spacing: AxisScale, f: impl Fn(f64) -> f64) -> Self {
        let n = n.max(2);
        let x: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / (n - 1) as f64;
                match spacing {
                    AxisScale::Linear => lo + (hi - lo) * t,
                    AxisScale::Log10 => 10f64.powf(lo.log10() + (hi.log10() - lo.log10()) * t),
                }
            })
            .collect();
        let y: Vec<f64> = x.iter().map(|&v| f(v)).collect();
        Self::new(name, &x, &y, Style::Line { width: LINE_WIDTH })
    }

    /// Set the colour.
    pub fn color(mut self, c: Rgb) -> Self {
        self.color = Some(c);
        self
    }

    /// Set the line width (line, line+markers and step styles).
    pub fn width(mut self, w: f64) -> Self {
        match &mut self.style {
            Style::Line { width } | Style::LineMarkers { width, .. } | Style::Steps { width } => *width = w,
            _ => {}
        }
        self
    }

    /// Set the marker shape and size (marker styles; turns a line into line+markers).
    pub fn marker(mut self, m: Marker, s: f64) -> Self {
        self.style = match self.style {
            Style::Markers { .. } => Style::Markers { marker: m, size: s },
            Style::Line { width } | Style::LineMarkers { width, .. } => Style::LineMarkers {
                width,
                marker: m,
                size: s,
            },
            other => other,
        };
        self
    }

    fn is_binned(&self) -> bool {
        matches!(self.style, Style::Bars | Style::Steps { .. })
    }

    /// Bin edges of a binned series (`y.len() + 1` values).
    fn edges(&self) -> Vec<f64> {
        let n = self.y.len();
        if self.x.len() == n + 1 {
            return self.x.clone();
        }
        let c = &self.x[..self.x.len().min(n)];
        match c.len() {
            0 => Vec::new(),
            1 => vec![c[0] - 0.5, c[0] + 0.5],
            m => {
                let mut e = Vec::with_capacity(m + 1);
                e.push(c[0] - (c[1] - c[0]) / 2.0);
                e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
                e.push(c[m - 1] + (c[m - 1] - c[m - 2]) / 2.0);
                e
            }
        }
    }
}

/// Legend placement inside the plot area.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// No legend.
    None,
    /// Top-right corner.
    #[default]
    TopRight,
    /// Top-left corner.
    TopLeft,
    /// Bottom-right corner.
    BottomRight,
    /// Bottom-left corner.
    BottomLeft,
}

/// A 2D chart description.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// Title above the plot (empty for none).
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series, drawn in order.
    pub series: Vec<Series>,
    /// Legend placement (only named series are listed).
    pub legend: LegendPos,
    /// Integer text magnification; `None` picks `max(1, round(min(w, h)/400))`.
    pub font_scale: Option<u32>,
    /// Hide the grid lines at the ticks.
    pub no_grid: bool,
}

impl Chart {
    /// An empty chart with a title.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            ..Default::default()
        }
    }

    /// Set the x-axis label.
    pub fn x_label(mut self, s: &str) -> Self {
        self.x.label = s.to_string();
        self
    }

    /// Set the y-axis label.
    pub fn y_label(mut self, s: &str) -> Self {
        self.y.label = s.to_string();
        self
    }

    /// Make the x axis logarithmic.
    pub fn log_x(mut self) -> Self {
        self.x.scale = AxisScale::Log10;
        self
    }

    /// Make the y axis logarithmic.
    pub fn log_y(mut self) -> Self {
        self.y.scale = AxisScale::Log10;
        self
    }

    /// Fix the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x.range = Some((lo, hi));
        self
    }

    /// Fix the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y.range = Some((lo, hi));
        self
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Set the legend position.
    pub fn legend(mut self, pos: LegendPos) -> Self {
        self.legend = pos;
        self
    }

    /// Fix the integer text scale.
    pub fn font_scale(mut self, s: u32) -> Self {
        self.font_scale = Some(s.max(1));
        self
    }

    /// The plotted numbers as CSV with header `series,x,y,x_end`: one row per
    /// point; for binned series `x`/`x_end` are the bin edges. Numbers use
    /// Rust's shortest round-trip formatting ([`csv_number`]), so they parse
    /// back exactly.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("series,x,y,x_end\n");
        for s in &self.series {
            let name = csv_field(&s.name);
            if s.is_binned() {
                let e = s.edges();
                for (i, y) in s.y.iter().enumerate().take(e.len().saturating_sub(1)) {
                    out += &format!(
                        "{name},{},{},{}\n",
                        csv_number(e[i]),
                        csv_number(*y),
                        csv_number(e[i + 1])
                    );
                }
            } else {
                for (x, y) in s.x.iter().zip(&s.y) {
                    out += &format!("{name},{},{},\n", csv_number(*x), csv_number(*y));
                }
            }
        }
        out
    }
}

/// A number for CSV that parses back to the same bits: Rust's shortest
/// round-trip form, in exponent notation for very small or large magnitudes
/// (`1.5e-12` rather than `0.0000000000015`).
pub fn csv_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() < 1e-4 || v.abs() >= 1e15) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Exactly the double nearest to `m·10^e`.
fn decade(m: u32, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// A 1-2-5 step (×10^k) giving about `target` intervals over `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span.abs() / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let e = raw.log10().floor() as i32;
    for e in [e - 1, e, e + 1] {
        for m in [1, 2, 5] {
            let s = decade(m, e);
            if s >= raw * (1.0 - 1e-9) {
                return s;
            }
        }
    }
    decade(1, e + 2)
}

/// Linear ticks: multiples of [`nice_step`]`(hi − lo, target)` within `[lo, hi]`.
pub fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let step = nice_step(hi - lo, target);
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    // The double nearest to the decimal tick (3 × 0.2 is 0.6000000000000001).
    (k0..=k1.min(k0 + 1000))
        .map(|k| {
            if k == 0 {
                0.0
            } else {
                let v = k as f64 * step;
                format!("{v:.12e}").parse().unwrap_or(v)
            }
        })
        .collect()
}

/// Log10 ticks for `0 < lo < hi`: `(major, minor)`.
///
/// Majors are the decades `10^e` in the range (every k-th decade if there
/// are more than 8); minors are `2..9 × 10^e` when every decade is a major,
/// else the skipped decades. Ranges holding fewer than two decades use
/// `1, 2, 5 × 10^e` as majors, and very narrow ranges fall back to
/// [`linear_ticks`]. Values are the doubles nearest to their decimal form.
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(lo > 0.0 && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let (e_lo, e_hi) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades: Vec<i32> = (e_lo..=e_hi).filter(|&e| inside(decade(1, e))).collect();
    if decades.len() >= 2 {
        let k = decades.len().div_ceil(8) as i32;
        let (major, skipped): (Vec<i32>, Vec<i32>) = decades.iter().copied().partition(|&e| e.rem_euclid(k) == 0);
        let minor = if k == 1 {
            (e_lo..=e_hi)
                .flat_map(|e| (2..=9).map(move |m| decade(m, e)))
                .filter(|&v| inside(v))
                .collect()
        } else {
            skipped.into_iter().map(|e| decade(1, e)).collect()
        };
        return (major.into_iter().map(|e| decade(1, e)).collect(), minor);
    }
    let all = |ms: &'static [u32]| -> Vec<f64> {
        (e_lo..=e_hi)
            .flat_map(|e| ms.iter().map(move |&m| decade(m, e)))
            .filter(|&v| inside(v))
            .collect()
    };
    let major = all(&[1, 2, 5]);
    if major.len() >= 3 {
        (major, all(&[3, 4, 6, 7, 8, 9]))
    } else {
        (
            linear_ticks(lo, hi, 5).into_iter().filter(|&v| v > 0.0).collect(),
            Vec::new(),
        )
    }
}

/// Labels for linear ticks with spacing `step`: fixed-point with just enough
/// decimals, or scientific (`2.5e-4`) when the largest magnitude is ≥ 10⁵ or < 10⁻³.
pub fn format_ticks(values: &[f64], step: f64) -> Vec<String> {
    let max = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let sci = max >= 1e5 || (max > 0.0 && max < 1e-3);
    let step_e = step.abs().log10().floor();
    values
        .iter()
        .map(|&v| {
            if v == 0.0 || step_e.is_nan() {
                "0".to_string()
            } else if sci {
                let digits = (v.abs().log10().floor() - step_e).clamp(0.0, 6.0) as usize;
                format!("{v:.digits$e}")
            } else {
                let decimals = (-step_e).clamp(0.0, 12.0) as usize;
                format!("{v:.decimals$}")
            }
        })
        .collect()
}

fn format_plain(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A tick label: plain text or a power of ten drawn as `10` with a raised exponent.
#[derive(Clone, Debug, PartialEq)]
enum TickLabel {
    Text(String),
    Power(i32),
}

fn sup_scale(s: u32) -> u32 {
    (s * 2 / 3).max(1)
}

impl TickLabel {
    fn size(&self, s: u32) -> (usize, usize) {
        match self {
            TickLabel::Text(t) => (text_width(t, s), text_height(s)),
            TickLabel::Power(e) => {
                let ss = sup_scale(s);
                (
                    text_width("10", s) + s as usize + text_width(&e.to_string(), ss),
                    text_height(s) + text_height(ss) / 2,
                )
            }
        }
    }

    fn draw(&self, c: &mut Canvas, x: i64, y: i64, s: u32, color: Rgb) {
        match self {
            TickLabel::Text(t) => c.text(x, y, t, s, color),
            TickLabel::Power(e) => {
                let ss = sup_scale(s);
                c.text(x, y + (text_height(ss) / 2) as i64, "10", s, color);
                c.text(
                    x + (text_width("10", s) + s as usize) as i64,
                    y,
                    &e.to_string(),
                    ss,
                    color,
                );
            }
        }
    }
}

struct Ticks {
    major: Vec<f64>,
    minor: Vec<f64>,
    labels: Vec<TickLabel>,
}

fn axis_ticks(scale: AxisScale, lo: f64, hi: f64, target: usize) -> Ticks {
    match scale {
        AxisScale::Linear => {
            let major = linear_ticks(lo, hi, target);
            let labels = format_ticks(&major, nice_step(hi - lo, target))
                .into_iter()
                .map(TickLabel::Text)
                .collect();
            Ticks {
                major,
                minor: Vec::new(),
                labels,
            }
        }
        AxisScale::Log10 => {
            let (major, minor) = log_ticks(lo, hi);
            let decades_only = major.len() >= 2 && major.iter().all(|&v| v == decade(1, v.log10().round() as i32));
            let labels = major
                .iter()
                .map(|&v| {
                    if decades_only {
                        TickLabel::Power(v.log10().round() as i32)
                    } else {
                        TickLabel::Text(format_plain(v))
                    }
                })
                .collect();
            Ticks { major, minor, labels }
        }
    }
}

/// Maps data values on one axis to pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisMap {
    /// Axis scale.
    pub scale: AxisScale,
    /// Data value at the low end.
    pub lo: f64,
    /// Data value at the high end.
    pub hi: f64,
    /// Pixel coordinate of `lo`.
    pub p_lo: f64,
    /// Pixel coordinate of `hi`.
    pub p_hi: f64,
}

impl AxisMap {
    /// Fraction of the way from `lo` to `hi` (NaN for non-positive values on a log axis).
    pub fn fraction(&self, v: f64) -> f64 {
        match self.scale {
            AxisScale::Linear => (v - self.lo) / (self.hi - self.lo),
            AxisScale::Log10 if v > 0.0 => (v / self.lo).log10() / (self.hi / self.lo).log10(),
            AxisScale::Log10 => f64::NAN,
        }
    }

    /// Pixel coordinate of data value `v` (NaN if it cannot be drawn).
    pub fn to_pixel(&self, v: f64) -> f64 {
        self.p_lo + self.fraction(v) * (self.p_hi - self.p_lo)
    }
}

/// Geometry of a rendered chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Plot area `[x0, y0, x1, y1)` in pixels; the frame occupies its border pixels.
    pub plot: [i64; 4],
    /// Horizontal mapping (`lo` at the centre of column `x0`, `hi` at column `x1 − 1`).
    pub x: AxisMap,
    /// Vertical mapping (`lo` at the centre of row `y1 − 1`, `hi` at row `y0`).
    pub y: AxisMap,
    /// Major tick values on x.
    pub x_ticks: Vec<f64>,
    /// Major tick values on y.
    pub y_ticks: Vec<f64>,
    /// Integer text scale used.
    pub text_scale: u32,
}

impl Layout {
    /// Pixel coordinates `[px, py]` of the data point `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> [f64; 2] {
        [self.x.to_pixel(x), self.y.to_pixel(y)]
    }
}

/// Data range of one axis: explicit, or fitted to the drawable values with padding.
fn axis_range(chart: &Chart, horizontal: bool) -> (f64, f64) {
    let axis = if horizontal { &chart.x } else { &chart.y };
    let log = axis.scale == AxisScale::Log10;
    if let Some((a, b)) = axis.range {
        let (a, b) = (a.min(b), a.max(b));
        if a.is_finite() && b.is_finite() && b > a && (!log || a > 0.0) {
            return (a, b);
        }
    }
    let ok = |v: f64| v.is_finite() && (!log || v > 0.0);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut baseline_zero = false;
    for s in &chart.series {
        let vals: Vec<f64> = match (horizontal, s.is_binned()) {
            (true, true) => s.edges(),
            (true, false) => s.x.clone(),
            (false, _) => s.y.clone(),
        };
        for v in vals.into_iter().filter(|&v| ok(v)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        baseline_zero |= !horizontal && !log && s.is_binned();
    }
    if baseline_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if lo > hi {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (mut a, mut b) = (lo.log10(), hi.log10());
        if b - a < 1e-9 {
            (a, b) = (a - 0.5, b + 0.5);
        }
        let pad = 0.05 * (b - a);
        return (10f64.powf(a - pad), 10f64.powf(b + pad));
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    let lo2 = if baseline_zero && lo == 0.0 { 0.0 } else { lo - pad };
    let hi2 = if baseline_zero && hi == 0.0 { 0.0 } else { hi + pad };
    (lo2, hi2)
}

/// Ticks whose labels fit along an axis of `length` pixels.
fn fitted_ticks(scale: AxisScale, lo: f64, hi: f64, length: f64, s: u32, horizontal: bool) -> Ticks {
    let per = if horizontal { 80.0 } else { 50.0 } * s as f64;
    let mut target = ((length / per).round() as usize).clamp(2, 10);
    loop {
        let t = axis_ticks(scale, lo, hi, target);
        let need = t
            .labels
            .iter()
            .map(|l| {
                let (w, h) = l.size(s);
                if horizontal { w } else { h }
            })
            .max()
            .unwrap_or(0) as f64
            + 4.0 * s as f64;
        let spacing = length / t.major.len().max(1) as f64;
        if spacing >= need || target <= 2 || scale == AxisScale::Log10 {
            return t;
        }
        target -= 1;
    }
}

/// Render `chart` to a `width × height` canvas.
pub fn render(chart: &Chart, width: usize, height: usize) -> Canvas {
    render_with_layout(chart, width, height).0
}

/// Render `chart` and return the canvas with its [`Layout`].
pub fn render_with_layout(chart: &Chart, width: usize, height: usize) -> (Canvas, Layout) {
    let (w, h) = (width as i64, height as i64);
    let s = chart
        .font_scale
        .unwrap_or(((width.min(height) as f64 / 400.0).round() as u32).max(1));
    let si = s as i64;
    let pad = 5 * si;
    // Title one size up, smaller if it would not fit the width.
    let ts = (1..=s + 1)
        .rev()
        .find(|&k| text_width(&chart.title, k) as i64 <= width as i64 - 2 * pad)
        .unwrap_or(1);
    let tick_len = 4 * si;
    let th = text_height(s) as i64;
    let (xr, yr) = (axis_range(chart, true), axis_range(chart, false));

    let top = pad
        + if chart.title.is_empty() {
            th / 2
        } else {
            text_height(ts) as i64 + pad
        };
    let xlabel_h = if chart.x.label.is_empty() { 0 } else { th + pad };
    let bottom = pad + tick_len + 2 * si + th * 3 / 2 + xlabel_h + pad;
    let plot_h = (h - top - bottom).max(4);
    let yt = fitted_ticks(chart.y.scale, yr.0, yr.1, plot_h as f64, s, false);
    let ytw = yt.labels.iter().map(|l| l.size(s).0).max().unwrap_or(0) as i64;
    let ylabel_w = if chart.y.label.is_empty() { 0 } else { th + pad };
    let left = pad + ylabel_w + ytw + 2 * si + tick_len;
    let mut right = 3 * pad;
    let mut xt = fitted_ticks(chart.x.scale, xr.0, xr.1, (w - left - right).max(4) as f64, s, true);
    for _ in 0..2 {
        // Leave room for half of the last x label beyond the frame.
        let x_last = xt.labels.last().map(|l| l.size(s).0 as i64 / 2 + pad).unwrap_or(0);
        if x_last <= right {
            break;
        }
        right = x_last;
        xt = fitted_ticks(chart.x.scale, xr.0, xr.1, (w - left - right).max(4) as f64, s, true);
    }
    let x0 = left.min(w - 3).max(0);
    let x1 = (w - right).max(x0 + 3).min(w);
    let y0 = top.min(h - 3).max(0);
    let y1 = (h - bottom).max(y0 + 3).min(h);
    let xmap = AxisMap {
        scale: chart.x.scale,
        lo: xr.0,
        hi: xr.1,
        p_lo: x0 as f64 + 0.5,
        p_hi: x1 as f64 - 0.5,
    };
    let ymap = AxisMap {
        scale: chart.y.scale,
        lo: yr.0,
        hi: yr.1,
        p_lo: y1 as f64 - 0.5,
        p_hi: y0 as f64 + 0.5,
    };
    let layout = Layout {
        plot: [x0, y0, x1, y1],
        x: xmap,
        y: ymap,
        x_ticks: xt.major.clone(),
        y_ticks: yt.major.clone(),
        text_scale: s,
    };

    let mut c = Canvas::new(width, height, WHITE);
    let fw = s.div_ceil(2) as i64;
    let col = |p: f64| p.floor() as i64;
    // Grid.
    if !chart.no_grid {
        let (major, minor) = ([225u8; 3], [240u8; 3]);
        for (v, g) in xt
            .minor
            .iter()
            .map(|&v| (v, minor))
            .chain(xt.major.iter().map(|&v| (v, major)))
        {
            let px = col(xmap.to_pixel(v));
            c.fill_rect(px as f64, y0 as f64, (px + 1) as f64, y1 as f64, g);
        }
        for (v, g) in yt
            .minor
            .iter()
            .map(|&v| (v, minor))
            .chain(yt.major.iter().map(|&v| (v, major)))
        {
            let py = col(ymap.to_pixel(v));
            c.fill_rect(x0 as f64, py as f64, x1 as f64, (py + 1) as f64, g);
        }
    }
    // Series.
    c.set_clip(x0, y0, x1, y1);
    for (i, ser) in chart.series.iter().enumerate() {
        draw_series(&mut c, ser, ser.color.unwrap_or(series_color(i)), &layout, s as f64);
    }
    c.reset_clip();
    // Frame, ticks and tick labels.
    c.rect_outline(x0, y0, x1, y1, fw, BLACK);
    let mark = |c: &mut Canvas, v: f64, len: i64, horizontal: bool| {
        if horizontal {
            let px = col(xmap.to_pixel(v)) - (fw - 1) / 2;
            c.fill_rect(px as f64, y1 as f64, (px + fw) as f64, (y1 + len) as f64, BLACK);
        } else {
            let py = col(ymap.to_pixel(v)) - (fw - 1) / 2;
            c.fill_rect((x0 - len) as f64, py as f64, x0 as f64, (py + fw) as f64, BLACK);
        }
    };
    for &v in &xt.minor {
        mark(&mut c, v, tick_len / 2, true);
    }
    for &v in &yt.minor {
        mark(&mut c, v, tick_len / 2, false);
    }
    for (&v, l) in xt.major.iter().zip(&xt.labels) {
        mark(&mut c, v, tick_len, true);
        let (lw, _) = l.size(s);
        l.draw(
            &mut c,
            col(xmap.to_pixel(v)) - lw as i64 / 2,
            y1 + tick_len + 2 * si,
            s,
            BLACK,
        );
    }
    for (&v, l) in yt.major.iter().zip(&yt.labels) {
        mark(&mut c, v, tick_len, false);
        let (lw, lh) = l.size(s);
        let lx = x0 - tick_len - 2 * si - lw as i64;
        l.draw(&mut c, lx, col(ymap.to_pixel(v)) - lh as i64 / 2, s, BLACK);
    }
    // Axis labels and title.
    let xc = (x0 + x1) as f64 / 2.0;
    if !chart.x.label.is_empty() {
        c.text_aligned(
            xc,
            (h - pad) as f64,
            &chart.x.label,
            s,
            BLACK,
            (Align::Center, Align::End),
        );
    }
    if !chart.y.label.is_empty() {
        let yc = (y0 + y1) as f64 / 2.0;
        c.text_vertical_aligned(pad as f64, yc, &chart.y.label, s, BLACK, (Align::Start, Align::Center));
    }
    if !chart.title.is_empty() {
        c.text_aligned(xc, pad as f64, &chart.title, ts, BLACK, (Align::Center, Align::Start));
    }
    draw_legend(&mut c, chart, &layout, s);
    (c, layout)
}

fn draw_series(c: &mut Canvas, ser: &Series, color: Rgb, l: &Layout, s: f64) {
    let below = l.plot[3] as f64 + 2.0 * s + 4.0; // off-plot baseline for log axes
    match ser.style {
        Style::Line { width } => draw_polyline(c, ser, color, l, width * s),
        Style::Markers { marker, size } => draw_markers(c, ser, color, l, marker, size * s),
        Style::LineMarkers { width, marker, size } => {
            draw_polyline(c, ser, color, l, width * s);
            draw_markers(c, ser, color, l, marker, size * s);
        }
        Style::Steps { .. } | Style::Bars => {
            let e = ser.edges();
            let base = match l.y.scale {
                AxisScale::Linear => l.y.to_pixel(0.0).clamp(l.plot[1] as f64 - 4.0, below),
                AxisScale::Log10 => below,
            };
            let py = |v: f64| {
                let p = l.y.to_pixel(v);
                if p.is_finite() { p } else { below }
            };
            let n = ser.y.len().min(e.len().saturating_sub(1));
            if matches!(ser.style, Style::Bars) {
                let fill = mix(WHITE, color, 0.55);
                for i in 0..n {
                    let (a, b) = (l.x.to_pixel(e[i]), l.x.to_pixel(e[i + 1]));
                    if a.is_finite() && b.is_finite() && ser.y[i].is_finite() {
                        c.fill_rect(a, base, b, py(ser.y[i]), fill);
                    }
                }
            }
            let width = if let Style::Steps { width } = ser.style {
                width * s
            } else {
                s.max(1.0)
            };
            // Outline: up at the first edge, across each bin, down at the last edge.
            let mut pts = Vec::with_capacity(2 * n + 2);
            for i in 0..n {
                let (a, b) = (l.x.to_pixel(e[i]), l.x.to_pixel(e[i + 1]));
                let v = if ser.y[i].is_finite() { py(ser.y[i]) } else { base };
                if i == 0 {
                    pts.push([a, base]);
                }
                pts.push([a, v]);
                pts.push([b, v]);
                if i + 1 == n {
                    pts.push([b, base]);
                }
            }
            c.polyline(&pts, width, color);
        }
    }
}

fn draw_polyline(c: &mut Canvas, ser: &Series, color: Rgb, l: &Layout, width: f64) {
    let mut run: Vec<[f64; 2]> = Vec::new();
    for (&x, &y) in ser.x.iter().zip(&ser.y) {
        let p = l.to_pixel(x, y);
        if p[0].is_finite() && p[1].is_finite() {
            run.push(p);
        } else {
            c.polyline(&run, width, color);
            run.clear();
        }
    }
    if run.len() == 1 {
        c.fill_circle(run[0][0], run[0][1], width / 2.0, color);
    }
    c.polyline(&run, width, color);
}

fn draw_markers(c: &mut Canvas, ser: &Series, color: Rgb, l: &Layout, m: Marker, size: f64) {
    for (&x, &y) in ser.x.iter().zip(&ser.y) {
        let [px, py] = l.to_pixel(x, y);
        if px.is_finite() && py.is_finite() {
            c.marker(px, py, size, m, color);
        }
    }
}

fn draw_legend(c: &mut Canvas, chart: &Chart, l: &Layout, s: u32) {
    let entries: Vec<(usize, &Series)> = chart
        .series
        .iter()
        .enumerate()
        .filter(|(_, x)| !x.name.is_empty())
        .collect();
    if entries.is_empty() || chart.legend == LegendPos::None {
        return;
    }
    let si = s as i64;
    let pad = 5 * si;
    let row = text_height(s) as i64 + 4 * si;
    let swatch = 20 * si;
    let name_w = entries.iter().map(|(_, x)| text_width(&x.name, s)).max().unwrap_or(0) as i64;
    let bw = pad + swatch + 3 * si + name_w + pad;
    let bh = pad + row * entries.len() as i64 - 4 * si + pad;
    let [x0, y0, x1, y1] = l.plot;
    let m = 3 * pad;
    let (bx, by) = match chart.legend {
        LegendPos::TopLeft => (x0 + m, y0 + m),
        LegendPos::BottomLeft => (x0 + m, y1 - m - bh),
        LegendPos::BottomRight => (x1 - m - bw, y1 - m - bh),
        _ => (x1 - m - bw, y0 + m),
    };
    c.fill_rect(bx as f64, by as f64, (bx + bw) as f64, (by + bh) as f64, WHITE);
    c.rect_outline(bx, by, bx + bw, by + bh, 1, [170; 3]);
    for (k, (i, ser)) in entries.iter().enumerate() {
        let color = ser.color.unwrap_or(series_color(*i));
        let cy = (by + pad + row * k as i64) as f64 + text_height(s) as f64 / 2.0;
        let (sx0, sx1) = ((bx + pad) as f64, (bx + pad + swatch) as f64);
        let sf = s as f64;
        match ser.style {
            Style::Line { width } | Style::Steps { width } => c.line(sx0, cy, sx1, cy, width * sf, color),
            Style::Markers { marker, size } => c.marker((sx0 + sx1) / 2.0, cy, size * sf, marker, color),
            Style::LineMarkers { width, marker, size } => {
                c.line(sx0, cy, sx1, cy, width * sf, color);
                c.marker((sx0 + sx1) / 2.0, cy, size * sf, marker, color);
            }
            Style::Bars => {
                let hh = text_height(s) as f64 / 2.0;
                c.fill_rect(sx0, cy - hh, sx1, cy + hh, mix(WHITE, color, 0.55));
                c.rect_outline(sx0 as i64, (cy - hh) as i64, sx1 as i64, (cy + hh) as i64, si, color);
            }
        }
        c.text_aligned(sx1 + 3.0 * sf, cy, &ser.name, s, BLACK, (Align::Start, Align::Center));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_exact_decades() {
        let (major, minor) = log_ticks(1e-3, 1e2);
        assert_eq!(major, vec![1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0]);
        assert_eq!(minor.len(), 5 * 8);
        assert!(minor.contains(&2e-3) && minor.contains(&9e1));
        assert!(minor.iter().all(|&v| v > 1e-3 && v < 1e2));
        // The rendered chart uses the same majors.
        let chart = Chart::new("")
            .log_y()
            .y_range(1e-3, 1e2)
            .with(Series::line("", &[0.0, 1.0], &[1e-2, 1.0]));
        let (_, l) = render_with_layout(&chart, 600, 400);
        assert_eq!(l.y_ticks, vec![1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0]);
        // Wide ranges thin the labelled decades.
        let (major, minor) = log_ticks(1e-12, 1e12);
        assert_eq!(major.len(), 7);
        assert!(major.contains(&1.0) && major.contains(&1e-12) && !major.contains(&10.0));
        assert!(minor.contains(&10.0));
        // Narrow ranges use 1-2-5 steps.
        assert_eq!(log_ticks(1.5, 9.0).0, vec![2.0, 4.0, 6.0, 8.0]);
        assert_eq!(log_ticks(0.15, 6.0).0, vec![0.2, 0.5, 1.0, 2.0, 5.0]);
    }

    #[test]
    fn linear_ticks_use_1_2_5_steps() {
        assert_eq!(linear_ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(linear_ticks(-3.7, 12.2, 4), vec![0.0, 5.0, 10.0]);
        assert_eq!(linear_ticks(-3.7, 12.2, 3), vec![0.0, 10.0]);
        assert_eq!(nice_step(0.9, 9), 0.1);
        assert_eq!(nice_step(7.0, 2), 5.0);
        let t = linear_ticks(0.0, 1.0, 5);
        assert_eq!(format_ticks(&t, 0.2), vec!["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        // Tick values are the doubles nearest to their decimal form (3 × 0.2
        // would be 0.6000000000000001), which the log-axis fallback prints plainly.
        assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(log_ticks(0.33, 1.0).0, vec![0.4, 0.6, 0.8, 1.0]);
        assert_eq!(format_ticks(&[0.0, 2e5, 4e5], 2e5), vec!["0", "2e5", "4e5"]);
        assert_eq!(
            format_ticks(&[5e-5, 1e-4, 1.5e-4], 5e-5),
            vec!["5e-5", "1.0e-4", "1.5e-4"]
        );
    }

    #[test]
    fn auto_ranges_ignore_bad_values() {
        let chart = Chart::new("").log_x().with(Series::line(
            "",
            &[-1.0, 0.0, 10.0, 1000.0, f64::NAN],
            &[1.0, 2.0, 3.0, f64::INFINITY, 5.0],
        ));
        let (lo, hi) = axis_range(&chart, true);
        assert!(lo < 10.0 && lo > 5.0 && hi > 1000.0 && hi < 2000.0, "{lo} {hi}");
        let (lo, hi) = axis_range(&chart, false);
        assert!((lo - 0.8).abs() < 1e-12 && (hi - 5.2).abs() < 1e-12, "{lo} {hi}");
        let hist = Chart::new("").with(Series::histogram("", &[0.0, 1.0, 2.0], &[3.0, 4.0]));
        assert_eq!(axis_range(&hist, false).0, 0.0);
        let (lo, hi) = axis_range(&hist, true);
        assert!((lo + 0.1).abs() < 1e-12 && (hi - 2.1).abs() < 1e-12);
    }

    fn marker_chart(log: bool) -> (Chart, [f64; 2]) {
        let mut chart = Chart::new("markers")
            .x_label("x")
            .y_label("y")
            .legend(LegendPos::BottomLeft);
        let point = if log {
            chart = chart.log_x().log_y().x_range(1.0, 1000.0).y_range(0.01, 100.0);
            [10.0, 1.0]
        } else {
            chart = chart.x_range(0.0, 10.0).y_range(0.0, 100.0);
            [3.0, 40.0]
        };
        let red = [230, 20, 20];
        chart = chart.with(Series::markers("pts", &[point[0]], &[point[1]]).color(red));
        (chart, point)
    }

    #[test]
    fn marker_lands_on_computed_pixel() {
        for log in [false, true] {
            let (chart, _) = marker_chart(log);
            let (c, l) = render_with_layout(&chart, 800, 600);
            assert_eq!((c.width, c.height), (800, 600));
            let [x0, y0, x1, y1] = l.plot.map(|v| v as f64);
            // Independent mapping: 3/10 across and 40/100 up; or 1/3 across and 1/2 up on log axes.
            let (fx, fy) = if log { (1.0 / 3.0, 0.5) } else { (0.3, 0.4) };
            let px = x0 + 0.5 + fx * (x1 - x0 - 1.0);
            let py = y1 - 0.5 - fy * (y1 - y0 - 1.0);
            let [lx, ly] = l.to_pixel(if log { 10.0 } else { 3.0 }, if log { 1.0 } else { 40.0 });
            assert!((lx - px).abs() < 1e-9 && (ly - py).abs() < 1e-9);
            let (ix, iy) = (px.floor() as usize, py.floor() as usize);
            assert_eq!(c.get(ix, iy), Some([230, 20, 20]), "log={log}");
            // The marker is small: 20 pixels away there is no series colour.
            assert_ne!(c.get(ix + 20, iy), Some([230, 20, 20]));
            assert_ne!(c.get(ix, iy - 20), Some([230, 20, 20]));
        }
    }

    #[test]
    fn degenerate_inputs_render_without_panicking() {
        let nan = f64::NAN;
        let charts = [
            Chart::new("empty"),
            Chart::new("nan").with(Series::line("a", &[nan, nan], &[nan, 1.0])),
            Chart::new("log of negatives")
                .log_x()
                .log_y()
                .with(Series::markers("a", &[-1.0, 0.0], &[-5.0, 0.0])),
            Chart::new("one point").with(Series::line_markers("a", &[2.0], &[3.0])),
            Chart::new("constant").with(Series::line("a", &[1.0, 2.0, 3.0], &[0.0, 0.0, 0.0])),
            Chart::new("huge").with(Series::line("a", &[0.0, 1.0], &[-1e300, 1e300])),
            Chart::new("bad range").x_range(5.0, 5.0).log_y().y_range(-1.0, 10.0),
            Chart::new("empty hist")
                .with(Series::histogram("h", &[], &[]))
                .with(Series::steps("s", &[1.0], &[2.0])),
            Chart::new("zero bins on log")
                .log_y()
                .with(Series::steps("s", &[0.0, 1.0, 2.0, 3.0], &[5.0, 0.0, 50.0])),
        ];
        for chart in &charts {
            for (w, h) in [(1, 1), (20, 15), (300, 200)] {
                let c = render(chart, w, h);
                assert_eq!(
                    (c.width, c.height, c.pixels.len()),
                    (w, h, w * h * 3),
                    "{}",
                    chart.title
                );
            }
        }
    }

    #[test]
    fn line_and_histogram_render() {
        let edges: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        let counts: Vec<f64> = (0..10).map(|i| (i * (10 - i)) as f64).collect();
        let chart = Chart::new("hist")
            .with(Series::histogram("counts", &edges, &counts).color([0, 0, 200]))
            .with(
                Series::function("fit", 0.0, 10.0, 50, AxisScale::Linear, |x| x * (10.0 - x))
                    .color([200, 0, 0])
                    .width(3.0),
            );
        let (c, l) = render_with_layout(&chart, 640, 480);
        // Inside the tallest bar (bin 5: 25), halfway up: the bar fill colour.
        let [px, py] = l.to_pixel(5.3, 12.0);
        assert_eq!(c.get(px as usize, py as usize), Some(mix(WHITE, [0, 0, 200], 0.55)));
        // On the fitted curve above bin 2 (curve 18.75, bar 16).
        let [px, py] = l.to_pixel(2.5, 18.75);
        assert_eq!(c.get(px as usize, py as usize), Some([200, 0, 0]));
        let csv = chart.to_csv();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows[0], "series,x,y,x_end");
        assert_eq!(rows[1], "counts,0,0,1");
        assert_eq!(rows.len(), 1 + 10 + 50);
        let last: Vec<f64> = rows[60]
            .split(',')
            .skip(1)
            .take(2)
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(last, vec![10.0, 0.0]);
    }

    #[test]
    fn csv_numbers_round_trip_and_stay_short() {
        for v in [
            0.0,
            1.0,
            -2.5,
            0.1,
            1e-4,
            8.55e-125,
            -3.2e-7,
            1e15,
            6.02e23,
            f64::MIN_POSITIVE,
            f64::NAN,
        ] {
            let t = csv_number(v);
            assert!(t.len() <= 24, "{t}");
            let back: f64 = t.parse().unwrap();
            assert!(
                back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()),
                "{v} -> {t}"
            );
        }
        assert_eq!(csv_number(8.55e-125), "8.55e-125");
        assert_eq!(csv_number(0.25), "0.25");
    }
}
