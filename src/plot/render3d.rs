//! Software rendering of a triangle mesh in 3D.
//!
//! Orthographic camera given by azimuth and elevation, automatic fit to the
//! projected mesh, z-buffer, flat two-sided Lambert shading plus ambient
//! light, optional supersampling (antialiasing) and colour bar. Colours come
//! from a [`Field`]: per-node values are interpolated per pixel.

use crate::plot::canvas::{Align, BLACK, Canvas, Rgb, WHITE, text_height};
use crate::plot::colormap::{ColorScale, Colormap, Field, NAN_COLOR, categorical};
use crate::plot::map::{auto_scale, check_mesh, colorbar_width, draw_colorbar};

/// Viewing direction of the orthographic camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Azimuth of the camera around the z axis, degrees from +x towards +y.
    pub azimuth_deg: f64,
    /// Elevation of the camera above the x–y plane, degrees (90 looks straight down).
    pub elevation_deg: f64,
}

impl Default for View {
    /// A 3/4 view from the front right and above (azimuth −60°, elevation 30°).
    fn default() -> Self {
        Self {
            azimuth_deg: -60.0,
            elevation_deg: 30.0,
        }
    }
}

impl View {
    /// Looking straight down the −z axis, with x to the right and y up.
    pub fn top() -> Self {
        Self {
            azimuth_deg: -90.0,
            elevation_deg: 90.0,
        }
    }

    /// Orthonormal camera basis `[right, up, towards_camera]` in world coordinates.
    pub fn basis(&self) -> [[f64; 3]; 3] {
        let (p, t) = (self.azimuth_deg.to_radians(), self.elevation_deg.to_radians());
        let (sp, cp, st, ct) = (p.sin(), p.cos(), t.sin(), t.cos());
        [[-sp, cp, 0.0], [-st * cp, -st * sp, ct], [ct * cp, ct * sp, st]]
    }
}

/// Options for [`render_mesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Camera direction.
    pub view: View,
    /// Colour map for continuous fields.
    pub colormap: Colormap,
    /// Explicit value range `(lo, hi)`; `None` spans the finite values.
    pub range: Option<(f64, f64)>,
    /// Make the range symmetric about zero (for diverging maps).
    pub symmetric: bool,
    /// Draw a colour bar (continuous fields only).
    pub colorbar: bool,
    /// Colour-bar label.
    pub label: String,
    /// Title (empty for none).
    pub title: String,
    /// Background colour.
    pub background: Rgb,
    /// Ambient light fraction in `[0, 1]`; the rest is Lambertian.
    pub ambient: f64,
    /// Empty border around the fitted mesh, as a fraction of the image region on each side.
    pub margin: f64,
    /// Samples per pixel along each axis (1 = no antialiasing).
    pub supersample: u32,
    /// Integer text magnification; `None` picks `max(1, round(min(w, h)/400))`.
    pub font_scale: Option<u32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            view: View::default(),
            colormap: Colormap::Viridis,
            range: None,
            symmetric: false,
            colorbar: true,
            label: String::new(),
            title: String::new(),
            background: WHITE,
            ambient: 0.3,
            margin: 0.04,
            supersample: 2,
            font_scale: None,
        }
    }
}

/// Light direction in camera coordinates (from the upper left, towards the viewer).
const LIGHT: [f64; 3] = [-0.4, 0.5, 0.768];
const LUT_SIZE: usize = 1024;

enum Paint {
    Flat(Rgb),
    Interp([f32; 3], f32),
    Nearest([Rgb; 3]),
}

struct Raster {
    w: usize,
    h: usize,
    depth: Vec<f32>,
    color: Vec<Rgb>,
}

impl Raster {
    /// Rasterise screen-space triangle `p` (`[x, y, depth]`, larger depth is nearer).
    fn triangle(&mut self, p: [[f32; 3]; 3], paint: &Paint, lut: &[Rgb]) {
        let [[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]] = p;
        let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
        if area.abs() < 1e-8 || !area.is_finite() {
            return;
        }
        let fmin = |a: f32, b: f32, c: f32| a.min(b).min(c);
        let fmax = |a: f32, b: f32, c: f32| a.max(b).max(c);
        let ix0 = ((fmin(x0, x1, x2) - 0.5).ceil().max(0.0)) as usize;
        let iy0 = ((fmin(y0, y1, y2) - 0.5).ceil().max(0.0)) as usize;
        let ix1 = (fmax(x0, x1, x2) - 0.5).floor().min(self.w as f32 - 1.0);
        let iy1 = (fmax(y0, y1, y2) - 0.5).floor().min(self.h as f32 - 1.0);
        if ix1 < ix0 as f32 || iy1 < iy0 as f32 {
            return;
        }
        let (ix1, iy1) = (ix1 as usize, iy1 as usize);
        let inv = 1.0 / area;
        // Barycentric weights are affine in (x, y): w = a·x + b·y + c.
        let (a0, b0) = (-(y2 - y1) * inv, (x2 - x1) * inv);
        let (a1, b1) = (-(y0 - y2) * inv, (x0 - x2) * inv);
        let c0 = -(a0 * x1 + b0 * y1);
        let c1 = -(a1 * x2 + b1 * y2);
        const EPS: f32 = -1e-5;
        for iy in iy0..=iy1 {
            let y = iy as f32 + 0.5;
            let row = iy * self.w;
            let xs = ix0 as f32 + 0.5;
            let mut w0 = a0 * xs + b0 * y + c0;
            let mut w1 = a1 * xs + b1 * y + c1;
            for ix in ix0..=ix1 {
                let w2 = 1.0 - w0 - w1;
                if w0 >= EPS && w1 >= EPS && w2 >= EPS {
                    let z = w0 * z0 + w1 * z1 + w2 * z2;
                    let k = row + ix;
                    if z > self.depth[k] {
                        self.depth[k] = z;
                        self.color[k] = match paint {
                            Paint::Flat(c) => *c,
                            Paint::Interp(t, shade) => {
                                let v = w0 * t[0] + w1 * t[1] + w2 * t[2];
                                let c = if v.is_nan() {
                                    NAN_COLOR
                                } else {
                                    lut[((v.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32) + 0.5) as usize]
                                };
                                c.map(|ch| (ch as f32 * shade + 0.5) as u8)
                            }
                            Paint::Nearest(c) => {
                                if w0 >= w1 && w0 >= w2 {
                                    c[0]
                                } else if w1 >= w2 {
                                    c[1]
                                } else {
                                    c[2]
                                }
                            }
                        };
                    }
                }
                w0 += a0;
                w1 += a1;
            }
        }
    }
}

fn shade_rgb(c: Rgb, s: f32) -> Rgb {
    c.map(|ch| (ch as f32 * s + 0.5) as u8)
}

/// Render the mesh (`positions` in world units, `triangles` as node indices)
/// coloured by `field` into a `width × height` canvas.
///
/// # Panics
/// If a triangle refers to a missing node or the field length does not
/// match the mesh (see [`Field::check`]).
pub fn render_mesh(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    field: &Field,
    opts: &RenderOptions,
    width: usize,
    height: usize,
) -> Canvas {
    check_mesh(positions.len(), triangles, field);
    let (w, h) = (width as i64, height as i64);
    let s = auto_scale(width, height, opts.font_scale);
    let si = s as i64;
    let pad = 6 * si;
    let color_scale = field
        .values()
        .map(|v| ColorScale::fit(opts.colormap, v, opts.range, opts.symmetric));
    let top = if opts.title.is_empty() {
        0
    } else {
        pad + text_height(s + 1) as i64 + pad
    };
    let bar_h = ((h - top) as f64 * 0.6) as i64;
    let cb_w = match &color_scale {
        Some(cs) if opts.colorbar => colorbar_width(cs, &opts.label, s, bar_h) + 2 * pad,
        _ => 0,
    };
    let (rw, rh) = ((w - cb_w).max(1) as usize, (h - top).max(1) as usize);
    let ss = opts.supersample.clamp(1, 8) as usize;
    let (bw, bh) = (rw * ss, rh * ss);

    // Project the nodes onto the camera basis.
    let [r, u, d] = opts.view.basis();
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let view: Vec<[f64; 3]> = positions.iter().map(|&p| [dot(p, r), dot(p, u), dot(p, d)]).collect();
    let mut ext = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for t in triangles {
        for &i in t {
            let v = view[i as usize];
            if v.iter().all(|c| c.is_finite()) {
                ext = [ext[0].min(v[0]), ext[1].min(v[1]), ext[2].max(v[0]), ext[3].max(v[1])];
            }
        }
    }
    if ext[0] > ext[2] {
        ext = [0.0, 0.0, 1.0, 1.0];
    }
    let fit = (1.0 - 2.0 * opts.margin.clamp(0.0, 0.45)).max(0.01);
    let (ex, ey) = ((ext[2] - ext[0]).max(1e-300), (ext[3] - ext[1]).max(1e-300));
    let scale = (bw as f64 * fit / ex).min(bh as f64 * fit / ey);
    let (mx, my) = ((ext[0] + ext[2]) / 2.0, (ext[1] + ext[3]) / 2.0);
    let (ox, oy) = (bw as f64 / 2.0, bh as f64 / 2.0);
    let screen: Vec<[f32; 3]> = view
        .iter()
        .map(|v| {
            [
                (ox + (v[0] - mx) * scale) as f32,
                (oy - (v[1] - my) * scale) as f32,
                v[2] as f32,
            ]
        })
        .collect();

    let lut: Vec<Rgb> = color_scale.map(|cs| cs.lut(LUT_SIZE)).unwrap_or_default();
    let tvals: Vec<f32> = match (field, &color_scale) {
        (Field::Nodes(v), Some(cs)) => v.iter().map(|&x| cs.normalize(x) as f32).collect(),
        _ => Vec::new(),
    };
    let ln = dot(LIGHT, LIGHT).sqrt();
    let light = LIGHT.map(|c| c / ln);
    let ambient = opts.ambient.clamp(0.0, 1.0);
    let mut ras = Raster {
        w: bw,
        h: bh,
        depth: vec![f32::NEG_INFINITY; bw * bh],
        color: vec![opts.background; bw * bh],
    };
    for (k, t) in triangles.iter().enumerate() {
        let i = t.map(|i| i as usize);
        let (a, b, c) = (view[i[0]], view[i[1]], view[i[2]]);
        let (e1, e2) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let nl = dot(n, n).sqrt();
        if !(nl > 0.0 && nl.is_finite()) {
            continue;
        }
        // Two-sided: use the normal facing the camera (+z in camera coordinates).
        let facing = if n[2] < 0.0 { -1.0 } else { 1.0 };
        let lambert = (facing * dot(n, light) / nl).max(0.0);
        let sh = (ambient + (1.0 - ambient) * lambert) as f32;
        let paint = match (field, &color_scale) {
            (Field::Uniform(col), _) => Paint::Flat(shade_rgb(*col, sh)),
            (Field::Nodes(_), Some(_)) => Paint::Interp([tvals[i[0]], tvals[i[1]], tvals[i[2]]], sh),
            (Field::Triangles(v), Some(cs)) => Paint::Flat(shade_rgb(cs.color(v[k]), sh)),
            (Field::TriangleLabels(l), _) => Paint::Flat(shade_rgb(categorical(l[k]), sh)),
            (Field::NodeLabels(l), _) => Paint::Nearest(i.map(|j| shade_rgb(categorical(l[j]), sh))),
            _ => Paint::Flat(shade_rgb(NAN_COLOR, sh)),
        };
        ras.triangle([screen[i[0]], screen[i[1]], screen[i[2]]], &paint, &lut);
    }

    // Downsample into the image region.
    let mut out = Canvas::new(width, height, opts.background);
    let norm = (ss * ss) as u32;
    for y in 0..rh {
        for x in 0..rw {
            let mut acc = [0u32; 3];
            for sy in 0..ss {
                let row = (y * ss + sy) * bw + x * ss;
                for c in &ras.color[row..row + ss] {
                    for k in 0..3 {
                        acc[k] += c[k] as u32;
                    }
                }
            }
            out.put(x as i64, y as i64 + top, acc.map(|v| ((v + norm / 2) / norm) as u8));
        }
    }
    if let (Some(cs), true) = (&color_scale, cb_w > 0) {
        let by = top + (rh as i64 - bar_h) / 2;
        draw_colorbar(&mut out, w - cb_w + pad, by, bar_h, cs, &opts.label, s);
    }
    if !opts.title.is_empty() {
        out.text_aligned(
            w as f64 / 2.0,
            pad as f64,
            &opts.title,
            s + 1,
            BLACK,
            (Align::Center, Align::Start),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn non_background(c: &Canvas, bg: Rgb) -> usize {
        c.pixels.chunks_exact(3).filter(|p| *p != bg).count()
    }

    #[test]
    fn basis_is_orthonormal_and_right_handed() {
        for (az, el) in [(-60.0, 30.0), (10.0, -45.0), (123.0, 89.0)] {
            let [r, u, d] = View {
                azimuth_deg: az,
                elevation_deg: el,
            }
            .basis();
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            for (a, b, want) in [
                (r, r, 1.0),
                (u, u, 1.0),
                (d, d, 1.0),
                (r, u, 0.0),
                (r, d, 0.0),
                (u, d, 0.0),
            ] {
                assert!((dot(a, b) - want).abs() < 1e-12);
            }
            let cross = [
                r[1] * u[2] - r[2] * u[1],
                r[2] * u[0] - r[0] * u[2],
                r[0] * u[1] - r[1] * u[0],
            ];
            assert!((0..3).all(|k| (cross[k] - d[k]).abs() < 1e-12));
        }
        let [r, u, d] = View::top().basis();
        assert!((r[0] - 1.0).abs() < 1e-12 && (u[1] - 1.0).abs() < 1e-12 && (d[2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_square_from_top_covers_expected_fraction() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let t = [[0, 1, 2], [0, 2, 3]];
        for (margin, want) in [(0.1, 0.64), (0.25, 0.25)] {
            let opts = RenderOptions {
                view: View::top(),
                margin,
                ..Default::default()
            };
            let c = render_mesh(&p, &t, &Field::Uniform([200, 60, 60]), &opts, 200, 200);
            assert_eq!((c.width, c.height), (200, 200));
            let frac = non_background(&c, WHITE) as f64 / 40_000.0;
            assert!(
                (frac - want).abs() < 0.01,
                "margin {margin}: covered {frac}, want {want}"
            );
            // Shaded but not black: ambient + Lambert for a face lit at 40°.
            let mid = c.get(100, 100).unwrap();
            assert!(mid[0] > 120 && mid[0] < 200, "{mid:?}");
        }
    }

    #[test]
    fn nearer_triangle_occludes_farther_one() {
        // Small triangle at z = 1 over a big one at z = 0; both cover the image centre.
        let p = [
            [-0.2, -0.2, 1.0],
            [0.2, -0.2, 1.0],
            [0.0, 0.3, 1.0],
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let values = [0.0, 1.0]; // Greys: near = black, far = light grey
        let bg = [255, 0, 255];
        for order in [[[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]] {
            let vals = if order[0][0] == 0 {
                values
            } else {
                [values[1], values[0]]
            };
            let mut opts = RenderOptions {
                view: View::top(),
                colormap: Colormap::Greys,
                ..Default::default()
            };
            opts.range = Some((0.0, 1.0));
            opts.background = bg;
            opts.colorbar = false;
            let top = render_mesh(&p, &order, &Field::Triangles(&vals), &opts, 200, 200);
            assert_eq!(top.get(100, 100), Some([0, 0, 0]), "near (black) triangle must win");
            let far = top.get(100, 170).unwrap();
            assert!(
                far[0] > 150 && far == [far[0]; 3],
                "far triangle visible around: {far:?}"
            );
            // From below, the big triangle is nearer and hides the small one.
            opts.view = View {
                azimuth_deg: -90.0,
                elevation_deg: -90.0,
            };
            let below = render_mesh(&p, &order, &Field::Triangles(&vals), &opts, 200, 200);
            let c = below.get(100, 100).unwrap();
            assert!(
                c[0] > 150 && c == [c[0]; 3],
                "from below the big triangle must win: {c:?}"
            );
        }
    }

    #[test]
    fn degenerate_meshes_render_without_panicking() {
        let opts = RenderOptions {
            title: "t".into(),
            label: "v".into(),
            ..Default::default()
        };
        let c = render_mesh(&[], &[], &Field::Nodes(&[]), &opts, 120, 80);
        assert_eq!((c.width, c.height), (120, 80));
        let p = [[1.0, 1.0, 1.0]; 3];
        let c = render_mesh(&p, &[[0, 1, 2]], &Field::Triangles(&[f64::NAN]), &opts, 5, 3);
        assert_eq!((c.width, c.height), (5, 3));
        let p = [[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
        let c = render_mesh(
            &p,
            &[[0, 1, 2], [0, 3, 2]],
            &Field::NodeLabels(&[0, 1, 2, 3]),
            &opts,
            64,
            64,
        );
        assert!(c.pixels.chunks_exact(3).any(|q| q != WHITE));
    }

    #[test]
    #[should_panic(expected = "beyond the 3 positions")]
    fn bad_index_panics_clearly() {
        let p = [[0.0; 3]; 3];
        render_mesh(
            &p,
            &[[0, 1, 3]],
            &Field::Uniform(WHITE),
            &RenderOptions::default(),
            10,
            10,
        );
    }

    #[test]
    fn node_field_is_interpolated_and_nan_is_grey() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let t = [[0, 1, 2], [0, 2, 3]];
        let opts = RenderOptions {
            view: View::top(),
            colorbar: false,
            ambient: 1.0,
            ..Default::default()
        };
        let c = render_mesh(&p, &t, &Field::Nodes(&[0.0, 1.0, 1.0, 0.0]), &opts, 100, 100);
        let (l, r) = (c.get(10, 50).unwrap(), c.get(89, 50).unwrap());
        assert!(
            l[2] > l[1] && r[1] > r[2],
            "left {l:?} should be purple, right {r:?} yellow"
        );
        let c = render_mesh(&p, &t, &Field::Nodes(&[f64::NAN; 4]), &opts, 100, 100);
        assert_eq!(c.get(50, 50), Some(NAN_COLOR));
    }
}
