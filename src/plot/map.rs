//! Fields on a triangle mesh drawn in material (reference) coordinates.
//!
//! Nodes are placed at their `x, y` (the `z` of `positions` is ignored)
//! with equal scales on both axes, material `y` pointing up. Continuous
//! fields get a colour bar; label fields get a caption with the label count.

use crate::plot::canvas::{Align, BLACK, Canvas, Rgb, WHITE, text_height, text_width};
use crate::plot::chart::{format_ticks, linear_ticks, nice_step};
use crate::plot::colormap::{ColorScale, Colormap, Field, categorical};

/// Options for [`render_map`].
#[derive(Clone, Debug, PartialEq)]
pub struct MapOptions {
    /// Title above the map (empty for none).
    pub title: String,
    /// Colour-bar label (continuous fields) or caption prefix (label fields).
    pub label: String,
    /// Colour map for continuous fields.
    pub colormap: Colormap,
    /// Explicit value range `(lo, hi)`; `None` spans the finite values.
    pub range: Option<(f64, f64)>,
    /// Make the range symmetric about zero (`±max|v|`), for diverging maps.
    pub symmetric: bool,
    /// Background colour.
    pub background: Rgb,
    /// Integer text magnification; `None` picks `max(1, round(min(w, h)/400))`.
    pub font_scale: Option<u32>,
}

impl Default for MapOptions {
    fn default() -> Self {
        Self {
            title: String::new(),
            label: String::new(),
            colormap: Colormap::Viridis,
            range: None,
            symmetric: false,
            background: WHITE,
            font_scale: None,
        }
    }
}

impl MapOptions {
    /// Options with a title and a colour-bar label (viridis, automatic range).
    pub fn new(title: &str, label: &str) -> Self {
        Self {
            title: title.to_string(),
            label: label.to_string(),
            ..Default::default()
        }
    }

    /// Use the blue–white–red map with a range symmetric about zero.
    pub fn diverging(mut self) -> Self {
        self.colormap = Colormap::BlueWhiteRed;
        self.symmetric = true;
        self
    }

    /// Fix the value range.
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// Geometry of a rendered map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapLayout {
    /// Material bounding box `[xmin, ymin, xmax, ymax]` (length units).
    pub bounds: [f64; 4],
    /// Pixels per length unit (same on both axes).
    pub scale: f64,
    /// Pixel position of the material point `(xmin, ymax)` (top-left corner).
    pub origin: [f64; 2],
    /// Colour-bar rectangle `[x0, y0, x1, y1)` in pixels, if drawn.
    pub colorbar: Option<[i64; 4]>,
    /// Value-to-colour scale, for continuous fields.
    pub color_scale: Option<ColorScale>,
}

impl MapLayout {
    /// Pixel coordinates of the material point `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> [f64; 2] {
        [
            self.origin[0] + (x - self.bounds[0]) * self.scale,
            self.origin[1] + (self.bounds[3] - y) * self.scale,
        ]
    }
}

pub(crate) fn auto_scale(width: usize, height: usize, font_scale: Option<u32>) -> u32 {
    font_scale
        .unwrap_or(((width.min(height) as f64 / 400.0).round() as u32).max(1))
        .max(1)
}

pub(crate) fn check_mesh(nodes: usize, triangles: &[[u32; 3]], field: &Field) {
    if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i as usize >= nodes)) {
        panic!("triangle {t:?} refers to a node beyond the {nodes} positions");
    }
    field.check(nodes, triangles.len());
}

fn colorbar_ticks(scale: &ColorScale, bar_h: i64, s: u32) -> (Vec<f64>, Vec<String>) {
    let target = ((bar_h as f64 / (40.0 * s as f64)).round() as usize).clamp(2, 8);
    let ticks = linear_ticks(scale.lo, scale.hi, target);
    let labels = format_ticks(&ticks, nice_step(scale.hi - scale.lo, target));
    (ticks, labels)
}

/// Total width in pixels of a colour bar drawn by [`draw_colorbar`] with a
/// bar of `bar_h` pixels (bar, ticks, tick labels and the label).
pub fn colorbar_width(scale: &ColorScale, label: &str, s: u32, bar_h: i64) -> i64 {
    let si = s as i64;
    let (_, labels) = colorbar_ticks(scale, bar_h, s);
    let lw = labels.iter().map(|l| text_width(l, s)).max().unwrap_or(0) as i64;
    let label_w = if label.is_empty() {
        0
    } else {
        6 * si + text_height(s) as i64
    };
    16 * si + 4 * si + 2 * si + lw + label_w
}

/// Draw a vertical colour bar for `scale` with its top-left corner at `(x, y)`
/// and a bar of `bar_h` pixels: gradient (low at the bottom), frame, ticks
/// with labels on the right, and `label` written vertically beside them.
/// Text uses integer scale `s`. Returns the bar rectangle `[x0, y0, x1, y1)`.
pub fn draw_colorbar(c: &mut Canvas, x: i64, y: i64, bar_h: i64, scale: &ColorScale, label: &str, s: u32) -> [i64; 4] {
    let si = s as i64;
    let bar_h = bar_h.max(2);
    let (x0, y0, x1, y1) = (x, y, x + 16 * si, y + bar_h);
    for r in y0..y1 {
        let t = 1.0 - (r - y0) as f64 / (bar_h - 1) as f64;
        let col = scale.map.at(t);
        c.fill_rect(x0 as f64, r as f64, x1 as f64, (r + 1) as f64, col);
    }
    c.rect_outline(x0, y0, x1, y1, 1, BLACK);
    let (ticks, labels) = colorbar_ticks(scale, bar_h, s);
    let mut lw = 0;
    for (v, l) in ticks.iter().zip(&labels) {
        let py = (y1 as f64 - 0.5 - scale.normalize(*v) * (bar_h - 1) as f64).floor();
        c.fill_rect(x1 as f64, py, (x1 + 4 * si) as f64, py + 1.0, BLACK);
        c.text_aligned(
            (x1 + 6 * si) as f64,
            py + 0.5,
            l,
            s,
            BLACK,
            (Align::Start, Align::Center),
        );
        lw = lw.max(text_width(l, s) as i64);
    }
    if !label.is_empty() {
        let lx = x1 + 6 * si + lw + 6 * si;
        c.text_vertical_aligned(
            lx as f64,
            (y0 + y1) as f64 / 2.0,
            label,
            s,
            BLACK,
            (Align::Start, Align::Center),
        );
    }
    [x0, y0, x1, y1]
}

/// Render `field` on the mesh (`positions` x, y; `triangles` as node
/// indices) into a `width × height` canvas.
///
/// # Panics
/// If a triangle refers to a missing node or the field length does not
/// match the mesh (see [`Field::check`]).
pub fn render_map(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    field: &Field,
    opts: &MapOptions,
    width: usize,
    height: usize,
) -> Canvas {
    render_map_with_layout(positions, triangles, field, opts, width, height).0
}

/// [`render_map`], also returning the [`MapLayout`].
pub fn render_map_with_layout(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    field: &Field,
    opts: &MapOptions,
    width: usize,
    height: usize,
) -> (Canvas, MapLayout) {
    check_mesh(positions.len(), triangles, field);
    let (w, h) = (width as i64, height as i64);
    let s = auto_scale(width, height, opts.font_scale);
    let si = s as i64;
    let pad = 6 * si;
    let th = text_height(s) as i64;
    let color_scale = field
        .values()
        .map(|v| ColorScale::fit(opts.colormap, v, opts.range, opts.symmetric));
    let caption = field.labels().map(|_| {
        let n = field.label_count();
        let noun = if n == 1 { "label" } else { "labels" };
        if opts.label.is_empty() {
            format!("{n} {noun}")
        } else {
            format!("{}: {n} {noun}", opts.label)
        }
    });

    let top = pad
        + if opts.title.is_empty() {
            0
        } else {
            text_height(s + 1) as i64 + pad
        };
    let bottom = pad + if caption.is_some() { th + pad } else { 0 };
    let avail_h = (h - top - bottom).max(1);
    let cb_w = color_scale
        .as_ref()
        .map(|cs| colorbar_width(cs, &opts.label, s, avail_h) + 2 * pad)
        .unwrap_or(0);
    let avail_w = (w - 2 * pad - cb_w).max(1);

    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for p in positions.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        b = [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])];
    }
    if b[0] > b[2] {
        b = [0.0, 0.0, 1.0, 1.0];
    }
    let (dx, dy) = ((b[2] - b[0]).max(1e-300), (b[3] - b[1]).max(1e-300));
    let scale = (avail_w as f64 / dx).min(avail_h as f64 / dy);
    let (mw, mh) = (dx * scale, dy * scale);
    let origin = [
        pad as f64 + (avail_w as f64 - mw) / 2.0,
        top as f64 + (avail_h as f64 - mh) / 2.0,
    ];
    let mut layout = MapLayout {
        bounds: b,
        scale,
        origin,
        colorbar: None,
        color_scale,
    };

    let mut c = Canvas::new(width, height, opts.background);
    let px: Vec<[f64; 2]> = positions.iter().map(|p| layout.to_pixel(p[0], p[1])).collect();
    for (k, t) in triangles.iter().enumerate() {
        let i = t.map(|i| i as usize);
        let p = [px[i[0]], px[i[1]], px[i[2]]];
        match (field, &color_scale) {
            (Field::Nodes(v), Some(cs)) => {
                let (a, bb, cc) = (v[i[0]], v[i[1]], v[i[2]]);
                c.fill_triangle_with(p, |w0, w1, w2| Some(cs.color(w0 * a + w1 * bb + w2 * cc)));
            }
            (Field::Triangles(v), Some(cs)) => {
                let col = cs.color(v[k]);
                c.fill_triangle_with(p, |_, _, _| Some(col));
            }
            (Field::NodeLabels(l), _) => {
                let cols = [categorical(l[i[0]]), categorical(l[i[1]]), categorical(l[i[2]])];
                c.fill_triangle_with(p, |w0, w1, w2| {
                    Some(if w0 >= w1 && w0 >= w2 {
                        cols[0]
                    } else if w1 >= w2 {
                        cols[1]
                    } else {
                        cols[2]
                    })
                });
            }
            (Field::TriangleLabels(l), _) => {
                let col = categorical(l[k]);
                c.fill_triangle_with(p, |_, _, _| Some(col));
            }
            (Field::Uniform(col), _) => c.fill_triangle_with(p, |_, _, _| Some(*col)),
            _ => {}
        }
    }
    if let Some(cs) = &color_scale {
        let bar_h = (mh.round() as i64).max(2 * th).min(avail_h);
        let by = top + (avail_h - bar_h) / 2;
        layout.colorbar = Some(draw_colorbar(&mut c, w - cb_w + pad, by, bar_h, cs, &opts.label, s));
    }
    if !opts.title.is_empty() {
        c.text_aligned(
            w as f64 / 2.0,
            pad as f64,
            &opts.title,
            s + 1,
            BLACK,
            (Align::Center, Align::Start),
        );
    }
    if let Some(cap) = caption {
        c.text_aligned(
            w as f64 / 2.0,
            (h - pad) as f64,
            &cap,
            s,
            BLACK,
            (Align::Center, Align::End),
        );
    }
    (c, layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `nx × ny` grid of squares on `[0, lx] × [0, ly]`, two triangles each.
    fn grid(nx: usize, ny: usize, lx: f64, ly: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                p.push([lx * i as f64 / nx as f64, ly * j as f64 / ny as f64, 0.0]);
            }
        }
        let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (p, t)
    }

    fn invert_viridis(c: Rgb) -> f64 {
        let d = |k: usize| {
            let m = Colormap::Viridis.at(k as f64 / 1000.0);
            (0..3).map(|j| (m[j] as f64 - c[j] as f64).powi(2)).sum::<f64>()
        };
        (0..=1000).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap() as f64 / 1000.0
    }

    #[test]
    fn linear_field_gives_monotone_colours_along_a_row() {
        let (p, t) = grid(20, 10, 2.0, 1.0);
        let v: Vec<f64> = p.iter().map(|q| q[0]).collect();
        let tv: Vec<f64> = t
            .iter()
            .map(|tr| tr.iter().map(|&i| p[i as usize][0]).sum::<f64>() / 3.0)
            .collect();
        // (field, monotonicity tolerance, allowed deviation from x/2: flat triangles are 0.1 wide).
        for (field, tol, dev) in [(Field::Nodes(&v), 0.01, 0.01), (Field::Triangles(&tv), 0.0, 0.06)] {
            let (c, l) = render_map_with_layout(&p, &t, &field, &MapOptions::new("x", "x"), 500, 300);
            assert_eq!((c.width, c.height), (500, 300));
            let [xa, y] = l.to_pixel(0.01, 0.5);
            let [xb, _] = l.to_pixel(1.99, 0.5);
            let cols = xa.ceil() as usize..xb.floor() as usize;
            let row: Vec<f64> = cols
                .clone()
                .map(|x| invert_viridis(c.get(x, y as usize).unwrap()))
                .collect();
            for (x, t) in cols.zip(&row) {
                let material_x = l.bounds[0] + (x as f64 + 0.5 - l.origin[0]) / l.scale;
                assert!((t - material_x / 2.0).abs() < dev, "colour {t} at x = {material_x}");
            }
            assert!(row.len() > 200, "map too narrow: {}", row.len());
            for w in row.windows(2) {
                assert!(w[1] >= w[0] - tol, "colour not monotone: {} then {}", w[0], w[1]);
            }
            assert!(
                row[0] < 0.06 && *row.last().unwrap() > 0.94,
                "{} .. {}",
                row[0],
                row.last().unwrap()
            );
            // Aspect ratio: 2:1 in material units, so pixels per unit agree and the map is twice as wide.
            let [x0, y0] = l.to_pixel(0.0, 1.0);
            let [x1, y1] = l.to_pixel(2.0, 0.0);
            assert!(((x1 - x0) / (y1 - y0) - 2.0).abs() < 1e-12);
            assert_eq!(c.get(((x0 + x1) / 2.0) as usize, (y0 - 3.0) as usize), Some(WHITE));
            assert!(l.colorbar.is_some());
        }
    }

    #[test]
    fn diverging_map_is_white_at_zero() {
        let (p, t) = grid(10, 10, 1.0, 1.0);
        let v: Vec<f64> = p.iter().map(|q| 3.0 * (q[0] - 0.5)).collect();
        let opts = MapOptions::new("", "h").diverging();
        let (c, l) = render_map_with_layout(&p, &t, &Field::Nodes(&v), &opts, 300, 200);
        assert_eq!(l.color_scale.map(|s| (s.lo, s.hi)), Some((-1.5, 1.5)));
        let [x, y] = l.to_pixel(0.5, 0.5);
        let mid = c.get(x as usize, y as usize).unwrap();
        assert!(mid.iter().all(|&ch| ch > 245), "{mid:?}");
        let [x, y] = l.to_pixel(0.02, 0.5);
        let left = c.get(x as usize, y as usize).unwrap();
        assert!(left[2] > left[0] + 100, "{left:?}");
    }

    #[test]
    fn degenerate_maps_render_without_panicking() {
        let c = render_map(&[], &[], &Field::Nodes(&[]), &MapOptions::new("empty", "v"), 200, 100);
        assert_eq!((c.width, c.height), (200, 100));
        let p = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]];
        let c = render_map(
            &p,
            &[[0, 1, 2]],
            &Field::Nodes(&[1.0, 1.0, 1.0]),
            &MapOptions::default(),
            3,
            2,
        );
        assert_eq!((c.width, c.height), (3, 2));
    }

    #[test]
    fn labels_use_categorical_colours() {
        let (p, t) = grid(4, 1, 4.0, 1.0);
        let labels: Vec<u32> = (0..t.len() as u32).map(|k| k / 2).collect();
        let opts = MapOptions::new("facets", "facets");
        let (c, l) = render_map_with_layout(&p, &t, &Field::TriangleLabels(&labels), &opts, 400, 200);
        assert!(l.colorbar.is_none());
        for sq in 0..4 {
            let [x, y] = l.to_pixel(sq as f64 + 0.5, 0.5);
            assert_eq!(c.get(x as usize, y as usize), Some(categorical(sq)));
        }
    }
}
