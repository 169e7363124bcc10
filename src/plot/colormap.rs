//! Colour maps, value-to-colour scales, categorical palettes and the
//! [`Field`] type shared by [`map`](crate::plot::map) and
//! [`render3d`](crate::plot::render3d).

use crate::plot::canvas::Rgb;

/// Colour for NaN or otherwise missing values (medium grey).
pub const NAN_COLOR: Rgb = [150, 150, 150];

/// Label value meaning "no label" (grey), matching crumple's facet `NO_LABEL`.
pub const NO_LABEL: u32 = u32::MAX;

/// Viridis at t = k/9 (k = 0..9).
const VIRIDIS: [Rgb; 10] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x28, 0x78],
    [0x3E, 0x4A, 0x89],
    [0x31, 0x68, 0x8E],
    [0x26, 0x82, 0x8E],
    [0x1F, 0x9E, 0x89],
    [0x35, 0xB7, 0x79],
    [0x6D, 0xCD, 0x59],
    [0xB4, 0xDE, 0x2C],
    [0xFD, 0xE7, 0x25],
];

/// ColorBrewer RdBu (reversed, blue low) with a pure-white centre, t = k/10.
const BLUE_WHITE_RED: [Rgb; 11] = [
    [0x05, 0x30, 0x61],
    [0x21, 0x66, 0xAC],
    [0x43, 0x93, 0xC3],
    [0x92, 0xC5, 0xDE],
    [0xD1, 0xE5, 0xF0],
    [0xFF, 0xFF, 0xFF],
    [0xFD, 0xDB, 0xC7],
    [0xF4, 0xA5, 0x82],
    [0xD6, 0x60, 0x4D],
    [0xB2, 0x18, 0x2B],
    [0x67, 0x00, 0x1F],
];

/// Default colours for chart series (the "tab10" palette).
pub const SERIES_COLORS: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Default colour of the `i`-th chart series (cycles through [`SERIES_COLORS`]).
pub fn series_color(i: usize) -> Rgb {
    SERIES_COLORS[i % SERIES_COLORS.len()]
}

fn piecewise(stops: &[Rgb], t: f64) -> Rgb {
    if t.is_nan() {
        return NAN_COLOR;
    }
    let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let k = (x.floor() as usize).min(stops.len() - 2);
    crate::plot::canvas::mix(stops[k], stops[k + 1], x - k as f64)
}

/// A continuous colour map from `t ∈ [0, 1]` to a colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Colormap {
    /// Perceptually uniform sequential map, dark purple → yellow.
    #[default]
    Viridis,
    /// Diverging map: blue (t = 0) → white (t = ½) → red (t = 1).
    BlueWhiteRed,
    /// Sequential grey ramp, black → white.
    Greys,
}

impl Colormap {
    /// Colour at `t` (clamped to `[0, 1]`; NaN gives [`NAN_COLOR`]).
    pub fn at(self, t: f64) -> Rgb {
        match self {
            Colormap::Viridis => piecewise(&VIRIDIS, t),
            Colormap::BlueWhiteRed => piecewise(&BLUE_WHITE_RED, t),
            Colormap::Greys => piecewise(&[[0, 0, 0], [255, 255, 255]], t),
        }
    }

    /// Whether the map is diverging (meant for ranges symmetric about zero).
    pub fn is_diverging(self) -> bool {
        matches!(self, Colormap::BlueWhiteRed)
    }
}

fn hsv(h: f64, s: f64, v: f64) -> Rgb {
    let h6 = h.rem_euclid(1.0) * 6.0;
    let i = h6.floor();
    let f = h6 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match i as i32 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [r, g, b].map(|c| (c * 255.0).round() as u8)
}

/// Colour for an integer category `label` (e.g. a facet index).
///
/// Hues step by the golden ratio (≈ 222.5° per label), so consecutive
/// labels get clearly different hues; saturation and brightness cycle with
/// periods 2 and 3 to separate labels of similar hue. [`NO_LABEL`] gives
/// [`NAN_COLOR`].
pub fn categorical(label: u32) -> Rgb {
    if label == NO_LABEL {
        return NAN_COLOR;
    }
    const GOLDEN: f64 = 0.618_033_988_749_894_9;
    let h = 0.58 + label as f64 * GOLDEN;
    let s = [0.75, 0.50][label as usize % 2];
    let v = [0.92, 0.75, 0.60][label as usize / 2 % 3];
    hsv(h, s, v)
}

/// Maps data values to colours: `lo → t = 0`, `hi → t = 1` of `map`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorScale {
    /// The colour map.
    pub map: Colormap,
    /// Value shown at the low end of the map.
    pub lo: f64,
    /// Value shown at the high end of the map.
    pub hi: f64,
}

impl ColorScale {
    /// Scale from `lo` to `hi` (swapped if reversed; a degenerate range is widened by ±½).
    pub fn new(map: Colormap, lo: f64, hi: f64) -> Self {
        let (mut lo, mut hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 1.0);
        }
        if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
            (lo, hi) = (lo - 0.5, hi + 0.5);
        }
        Self { map, lo, hi }
    }

    /// Scale symmetric about zero, `−max_abs … +max_abs` (for diverging maps).
    pub fn symmetric(map: Colormap, max_abs: f64) -> Self {
        let m = max_abs.abs();
        let m = if m.is_finite() && m > 0.0 { m } else { 1.0 };
        Self { map, lo: -m, hi: m }
    }

    /// Scale spanning the finite values (or `range` if given). With
    /// `symmetric`, the range becomes `±max(|lo|, |hi|)`.
    pub fn fit(map: Colormap, values: &[f64], range: Option<(f64, f64)>, symmetric: bool) -> Self {
        let (lo, hi) = range.unwrap_or_else(|| {
            let mut r = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in values.iter().filter(|v| v.is_finite()) {
                r = (r.0.min(v), r.1.max(v));
            }
            if r.0 > r.1 { (0.0, 1.0) } else { r }
        });
        if symmetric {
            Self::symmetric(map, lo.abs().max(hi.abs()))
        } else {
            Self::new(map, lo, hi)
        }
    }

    /// Position of `v` on the map, `(v − lo)/(hi − lo)` (not clamped; NaN stays NaN).
    pub fn normalize(&self, v: f64) -> f64 {
        (v - self.lo) / (self.hi - self.lo)
    }

    /// Colour of value `v` (clamped to the range; NaN gives [`NAN_COLOR`]).
    pub fn color(&self, v: f64) -> Rgb {
        self.map.at(self.normalize(v))
    }

    /// A lookup table of `n ≥ 2` colours evenly spaced over the range.
    pub fn lut(&self, n: usize) -> Vec<Rgb> {
        (0..n).map(|k| self.map.at(k as f64 / (n - 1).max(1) as f64)).collect()
    }
}

/// What colours a triangle mesh.
#[derive(Clone, Copy, Debug)]
pub enum Field<'a> {
    /// One colour everywhere.
    Uniform(Rgb),
    /// One value per node, interpolated linearly across triangles.
    Nodes(&'a [f64]),
    /// One value per triangle (flat).
    Triangles(&'a [f64]),
    /// One integer label per node ([`NO_LABEL`] for none); each pixel takes the
    /// label of the nearest vertex of its triangle.
    NodeLabels(&'a [u32]),
    /// One integer label per triangle ([`NO_LABEL`] for none).
    TriangleLabels(&'a [u32]),
}

impl Field<'_> {
    /// The scalar values, if the field is continuous.
    pub fn values(&self) -> Option<&[f64]> {
        match self {
            Field::Nodes(v) | Field::Triangles(v) => Some(v),
            _ => None,
        }
    }

    /// The labels, if the field is categorical.
    pub fn labels(&self) -> Option<&[u32]> {
        match self {
            Field::NodeLabels(v) | Field::TriangleLabels(v) => Some(v),
            _ => None,
        }
    }

    /// Number of distinct labels other than [`NO_LABEL`] (0 for continuous fields).
    pub fn label_count(&self) -> usize {
        let mut l: Vec<u32> = self
            .labels()
            .unwrap_or(&[])
            .iter()
            .copied()
            .filter(|&x| x != NO_LABEL)
            .collect();
        l.sort_unstable();
        l.dedup();
        l.len()
    }

    /// Panic with a clear message unless the field length fits the mesh.
    pub fn check(&self, nodes: usize, triangles: usize) {
        let (len, want, what) = match self {
            Field::Uniform(_) => return,
            Field::Nodes(v) => (v.len(), nodes, "per-node values"),
            Field::Triangles(v) => (v.len(), triangles, "per-triangle values"),
            Field::NodeLabels(v) => (v.len(), nodes, "per-node labels"),
            Field::TriangleLabels(v) => (v.len(), triangles, "per-triangle labels"),
        };
        assert_eq!(len, want, "field has {len} {what} but the mesh needs {want}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: Rgb, b: Rgb) -> f64 {
        (0..3).map(|k| (a[k] as f64 - b[k] as f64).powi(2)).sum::<f64>().sqrt()
    }

    #[test]
    fn endpoints_and_nan() {
        assert_eq!(Colormap::Viridis.at(0.0), [68, 1, 84]);
        assert_eq!(Colormap::Viridis.at(1.0), [253, 231, 37]);
        assert_eq!(Colormap::Viridis.at(-3.0), [68, 1, 84]);
        assert_eq!(Colormap::Viridis.at(7.0), [253, 231, 37]);
        assert_eq!(Colormap::Viridis.at(f64::NAN), NAN_COLOR);
        let (b, w, r) = (
            Colormap::BlueWhiteRed.at(0.0),
            Colormap::BlueWhiteRed.at(0.5),
            Colormap::BlueWhiteRed.at(1.0),
        );
        assert!(b[2] > b[0] + 50, "low end is blue: {b:?}");
        assert!(r[0] > r[2] + 50, "high end is red: {r:?}");
        assert_eq!(w, [255, 255, 255]);
        assert_eq!(Colormap::Greys.at(0.0), [0, 0, 0]);
        assert_eq!(Colormap::Greys.at(1.0), [255, 255, 255]);
    }

    #[test]
    fn viridis_luminance_increases() {
        let lum = |c: Rgb| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = -1.0;
        for k in 0..=100 {
            let l = lum(Colormap::Viridis.at(k as f64 / 100.0));
            assert!(l > last, "luminance not increasing at {k}");
            last = l;
        }
    }

    #[test]
    fn symmetric_scale_centres_zero() {
        let s = ColorScale::fit(Colormap::BlueWhiteRed, &[-0.5, 2.0, f64::NAN], None, true);
        assert_eq!((s.lo, s.hi), (-2.0, 2.0));
        assert_eq!(s.color(0.0), [255, 255, 255]);
        assert_eq!(s.color(f64::NAN), NAN_COLOR);
        let c = ColorScale::fit(Colormap::Viridis, &[3.0, 3.0], None, false);
        assert!(c.lo < 3.0 && c.hi > 3.0);
        let e = ColorScale::fit(Colormap::Viridis, &[f64::NAN], None, false);
        assert_eq!((e.lo, e.hi), (0.0, 1.0));
    }

    #[test]
    fn categorical_neighbours_are_distinct() {
        assert_eq!(categorical(NO_LABEL), NAN_COLOR);
        for i in 0..2000u32 {
            let d = dist(categorical(i), categorical(i + 1));
            assert!(d > 60.0, "labels {i} and {} too similar ({d})", i + 1);
            assert!(dist(categorical(i), NAN_COLOR) > 20.0, "label {i} looks like missing");
        }
        let f = Field::TriangleLabels(&[3, 3, 7, NO_LABEL, 0]);
        assert_eq!(f.label_count(), 3);
    }
}
