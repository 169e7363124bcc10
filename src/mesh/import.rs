//! Import of triangle meshes from OBJ, STL (ASCII and binary), legacy VTK
//! (ASCII POLYDATA / UNSTRUCTURED_GRID) and VTK XML `.vtu` files, with
//! validation for simulation as a thin sheet or shell; writers for OBJ and
//! STL.
//!
//! # What is accepted, fixed and refused
//!
//! Numbering in messages: element indices (vertex, triangle, face, facet,
//! cell, point) are 0-based in file order; line numbers are 1-based; byte
//! offsets are from the start of the file. Vertex numbers in topology
//! messages are those of the mesh before unreferenced vertices are dropped
//! (for OBJ: the 0-based position among the `v` statements; for STL: the
//! welded vertex, located by the first facet corner welded into it).
//!
//! Fixed (and counted in the [`MeshReport`]):
//! * STL coincident corners are welded (STL has no shared vertices):
//!   corners within `weld_tolerance × bounding-box diagonal` of an earlier
//!   kept vertex become that vertex (0 welds only bit-identical corners).
//!   Other formats are never welded.
//! * Unreferenced vertices are dropped by default
//!   ([`UnreferencedPolicy::Drop`]; [`UnreferencedPolicy::Refuse`] refuses
//!   them); [`Imported::source_vertex`] maps kept vertices to file vertices.
//! * Polygons with more than 3 corners (OBJ faces, STL facets, VTK
//!   polygons, VTK polygon/quad cells) are refused by default
//!   ([`PolygonPolicy::Refuse`]); [`PolygonPolicy::Fan`] splits them into a
//!   fan from their first corner (correct for convex polygons; a fan of a
//!   non-convex polygon is caught by the checks below only if it produces
//!   degenerate or overlapping-topology triangles).
//! * More than one connected component is allowed and counted.
//!
//! Refused, with an [`ImportError`] naming the element and its place in
//! the file: syntax errors; unsupported content (legacy BINARY VTK,
//! compressed `.vtu`, other cell types, OBJ lines/curves); indices out of
//! range; non-finite coordinates; no triangles; triangles with a repeated
//! vertex; triangles with area below `min_area_ratio × (mean edge length)²`;
//! duplicate triangles (same vertex set, either orientation); edges shared
//! by more than two triangles; edges traversed in the same direction by both
//! their triangles (inconsistent orientation); vertices whose triangles do
//! not form a single disk or half-disk fan. The checks run in this order and
//! the first failure is reported (within a check, the first element in mesh
//! order, or in sorted edge order for edges).
//!
//! OBJ: `v x y z [w]` (w must be 1) or `v x y z r g b`; `f` corners
//! `v`, `v/vt`, `v/vt/vn`, `v//vn`, with 1-based or negative (relative)
//! indices, positive indices may refer to later vertices; `#` comments and
//! `\` line continuations; `vt vn vp o g s usemtl mtllib` ignored; other
//! statements refused.
//!
//! VTK legacy: ASCII only; `POINTS`, `POLYGONS` / `CELLS` + `CELL_TYPES`
//! in the classic (`n size` with counts inline) or the 5.x
//! (`OFFSETS`/`CONNECTIVITY`) layout; dataset `FIELD` data and `METADATA`
//! blocks are skipped; point and cell attribute data are ignored; empty
//! `VERTICES`/`LINES`/`TRIANGLE_STRIPS` are accepted, non-empty refused.
//!
//! VTU: `UnstructuredGrid`, one or more pieces (concatenated), DataArrays
//! `format="ascii"`, `"binary"` (base64 with a UInt32 or UInt64 size
//! header; header and data encoded together or separately) or
//! `"appended"` (raw or base64); any integer type for connectivity/offsets
//! /types, Float32/Float64 points; little- or big-endian; no compression.
//! Cell types 5 (triangle), and 7 (polygon) / 9 (quad) through the polygon
//! policy. This reads crumple's own snapshots bit-exactly.

use super::{Mesh, cross, norm, sub};
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

// ----- options, locations, errors, report ---------------------------------------

/// The file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    Obj,
    Stl,
    /// Legacy VTK (`.vtk`).
    Vtk,
    /// VTK XML unstructured grid (`.vtu`).
    Vtu,
}

impl Format {
    /// From the file extension (case-insensitive): obj, stl, vtk, vtu.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "stl" => Some(Format::Stl),
            "vtk" => Some(Format::Vtk),
            "vtu" => Some(Format::Vtu),
            _ => None,
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Stl => "STL",
            Format::Vtk => "legacy VTK",
            Format::Vtu => "VTU",
        })
    }
}

/// What to do with polygons of more than three corners.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolygonPolicy {
    /// Refuse the file, naming the polygon (default).
    Refuse,
    /// Split into a fan of triangles from the first corner.
    Fan,
}

/// What to do with vertices no triangle uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnreferencedPolicy {
    /// Drop them and renumber (default).
    Drop,
    /// Refuse the file, naming the vertex.
    Refuse,
}

/// Import options; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportOptions {
    pub polygons: PolygonPolicy,
    pub unreferenced: UnreferencedPolicy,
    /// STL welding distance relative to the bounding-box diagonal; 0 welds
    /// only identical corners. Default 1e-6.
    pub weld_tolerance: f64,
    /// A triangle is degenerate if its area is below this times the mean
    /// edge length squared. Default 1e-8.
    pub min_area_ratio: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            polygons: PolygonPolicy::Refuse,
            unreferenced: UnreferencedPolicy::Drop,
            weld_tolerance: 1e-6,
            min_area_ratio: 1e-8,
        }
    }
}

/// A position in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    /// 1-based line (text formats; for VTU the line of the DataArray).
    Line(usize),
    /// Byte offset (binary STL).
    Byte(usize),
}

/// Where an element came from in its file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// Kind of file element ("face", "facet", "cell", "point"), or empty.
    pub item: &'static str,
    /// Its 0-based index in the file (if `item` is not empty).
    pub index: usize,
    pub place: Option<Place>,
}

impl Location {
    pub fn line(&self) -> Option<usize> {
        match self.place {
            Some(Place::Line(l)) => Some(l),
            _ => None,
        }
    }
    pub fn byte(&self) -> Option<usize> {
        match self.place {
            Some(Place::Byte(b)) => Some(b),
            _ => None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        if !self.item.is_empty() {
            parts.push(format!("{} {}", self.item, self.index));
        }
        match self.place {
            Some(Place::Line(l)) => parts.push(format!("line {l}")),
            Some(Place::Byte(b)) => parts.push(format!("byte {b}")),
            None => {}
        }
        if parts.is_empty() {
            Ok(())
        } else {
            write!(f, " ({})", parts.join(", "))
        }
    }
}

/// Why a mesh was refused. The `Display` text names the offending element.
#[derive(Debug)]
pub enum ImportError {
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    UnknownFormat {
        path: PathBuf,
    },
    /// Malformed input.
    Syntax {
        format: Format,
        at: Location,
        message: String,
    },
    /// Well-formed input this importer does not handle.
    Unsupported {
        format: Format,
        at: Location,
        message: String,
    },
    /// A polygon of more than three corners under [`PolygonPolicy::Refuse`].
    Polygon {
        format: Format,
        at: Location,
        corners: usize,
    },
    /// A vertex index outside the vertex list. `index` is as written in the
    /// file (OBJ: 1-based or negative).
    IndexOutOfRange {
        format: Option<Format>,
        at: Location,
        index: i64,
        vertices: usize,
    },
    NonFinite {
        vertex: usize,
        at: Location,
        coordinate: usize,
        value: f64,
    },
    NoTriangles {
        format: Option<Format>,
    },
    RepeatedVertex {
        triangle: usize,
        at: Location,
        vertices: [u32; 3],
        /// The STL welding distance, if the repeat came from welding.
        weld_distance: Option<f64>,
    },
    ZeroArea {
        triangle: usize,
        at: Location,
        vertices: [u32; 3],
        area: f64,
        threshold: f64,
    },
    DuplicateTriangle {
        first: (usize, Location),
        second: (usize, Location),
        vertices: [u32; 3],
    },
    NonManifoldEdge {
        edge: [u32; 2],
        triangles: Vec<(usize, Location)>,
    },
    InconsistentOrientation {
        /// The edge as traversed (the same way) by both triangles.
        edge: [u32; 2],
        triangles: [(usize, Location); 2],
    },
    NonManifoldVertex {
        vertex: usize,
        at: Location,
        fans: usize,
    },
    UnreferencedVertex {
        vertex: usize,
        at: Location,
    },
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn tri_list(ts: &[(usize, Location)]) -> String {
    ts.iter().map(|(t, l)| format!("{t}{l}")).collect::<Vec<_>>().join(", ")
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ImportError::*;
        match self {
            Io { path, error } => write!(f, "cannot read {}: {error}", path.display()),
            UnknownFormat { path } => write!(
                f,
                "{}: unknown mesh format (expected extension .obj, .stl, .vtk or .vtu)",
                path.display()
            ),
            Syntax { format, at, message } => write!(f, "{format} syntax error{at}: {message}"),
            Unsupported { format, at, message } => write!(f, "{format}: unsupported{at}: {message}"),
            Polygon { format, at, corners } => write!(
                f,
                "{format}: polygon{at} has {corners} corners; only triangles are accepted \
                 (PolygonPolicy::Fan would split it into a fan)"
            ),
            IndexOutOfRange {
                format,
                at,
                index,
                vertices,
            } => {
                if let Some(fm) = format {
                    write!(f, "{fm}: ")?;
                }
                write!(
                    f,
                    "vertex index {index}{at} is out of range: there are {vertices} vertices"
                )?;
                if *format == Some(Format::Obj) {
                    write!(
                        f,
                        " (OBJ indices are 1-based, or negative counting back from the last vertex so far)"
                    )?;
                }
                Ok(())
            }
            NonFinite {
                vertex,
                at,
                coordinate,
                value,
            } => {
                write!(
                    f,
                    "vertex {vertex}{at} has a non-finite coordinate {} = {value}",
                    AXES[*coordinate]
                )
            }
            NoTriangles { format } => match format {
                Some(fm) => write!(f, "{fm}: the file contains no triangles"),
                None => write!(f, "the mesh has no triangles"),
            },
            RepeatedVertex {
                triangle,
                at,
                vertices,
                weld_distance,
            } => {
                write!(
                    f,
                    "triangle {triangle}{at} is degenerate: it repeats a vertex, {vertices:?}"
                )?;
                match weld_distance {
                    Some(d) if *d > 0.0 => write!(f, " (after welding STL corners closer than {d:e})")?,
                    Some(_) => write!(f, " (identical STL corners are one vertex)")?,
                    None => {}
                }
                Ok(())
            }
            ZeroArea {
                triangle,
                at,
                vertices,
                area,
                threshold,
            } => write!(
                f,
                "triangle {triangle}{at} with vertices {vertices:?} is degenerate: area {area:e} is below \
                 {threshold:e} (min_area_ratio × mean edge length²)"
            ),
            DuplicateTriangle {
                first,
                second,
                vertices,
            } => write!(
                f,
                "triangles {}{} and {}{} are duplicates: both have the vertices {vertices:?}",
                first.0, first.1, second.0, second.1
            ),
            NonManifoldEdge { edge, triangles } => write!(
                f,
                "edge ({}, {}) is non-manifold: it is shared by {} triangles: {}",
                edge[0],
                edge[1],
                triangles.len(),
                tri_list(triangles)
            ),
            InconsistentOrientation { edge, triangles } => write!(
                f,
                "inconsistent orientation: edge {} → {} is traversed in the same direction by triangles {}{} and {}{}",
                edge[0], edge[1], triangles[0].0, triangles[0].1, triangles[1].0, triangles[1].1
            ),
            NonManifoldVertex { vertex, at, fans } => write!(
                f,
                "vertex {vertex}{at} is non-manifold: its triangles form {fans} separate fans instead of one disk \
                 or half-disk"
            ),
            UnreferencedVertex { vertex, at } => write!(f, "vertex {vertex}{at} is not used by any triangle"),
        }
    }
}

impl std::error::Error for ImportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ImportError::Io { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// Summary of an accepted mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshReport {
    pub format: Option<Format>,
    pub vertices: usize,
    pub triangles: usize,
    pub edges: usize,
    /// Edges with one triangle.
    pub boundary_edges: usize,
    /// Closed loops formed by the boundary edges.
    pub boundary_loops: usize,
    pub components: usize,
    /// No boundary edges.
    pub closed: bool,
    /// V − E + F (2 per closed sphere-like component).
    pub euler_characteristic: i64,
    pub mean_edge_length: f64,
    pub min_edge_length: f64,
    pub max_edge_length: f64,
    pub area: f64,
    /// The enclosed volume for a closed mesh (positive: outward normals).
    pub signed_volume: Option<f64>,
    /// Vertices dropped because no triangle used them.
    pub dropped_vertices: usize,
    /// STL corners merged into an earlier vertex.
    pub welded_corners: usize,
    /// Polygons split into fans.
    pub polygons_triangulated: usize,
}

impl fmt::Display for MeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} vertices, {} triangles, {} edges ({} boundary in {} loops), {} component(s), {}, χ = {}, \
             edge length mean {:.6e} (min {:.6e}, max {:.6e})",
            self.vertices,
            self.triangles,
            self.edges,
            self.boundary_edges,
            self.boundary_loops,
            self.components,
            if self.closed { "closed" } else { "open" },
            self.euler_characteristic,
            self.mean_edge_length,
            self.min_edge_length,
            self.max_edge_length
        )?;
        if let Some(v) = self.signed_volume {
            write!(f, ", volume {v:.6e}")?;
        }
        if self.dropped_vertices > 0 {
            write!(f, ", {} unreferenced vertices dropped", self.dropped_vertices)?;
        }
        if self.welded_corners > 0 {
            write!(f, ", {} STL corners welded", self.welded_corners)?;
        }
        if self.polygons_triangulated > 0 {
            write!(f, ", {} polygons fan-triangulated", self.polygons_triangulated)?;
        }
        Ok(())
    }
}

/// An accepted mesh.
#[derive(Clone, Debug)]
pub struct Imported {
    pub mesh: Mesh,
    pub report: MeshReport,
    /// For each vertex of `mesh`, its index in the file (OBJ: among the `v`
    /// statements; STL: the first corner 3·facet + k welded into it; VTK:
    /// the point index).
    pub source_vertex: Vec<usize>,
}

// ----- the raw mesh as parsed ------------------------------------------------------

/// Per-element origins: (index in file, line or byte or 0).
#[derive(Clone, Copy, PartialEq)]
enum PosKind {
    Line,
    Byte,
    None,
}

struct Origins {
    item: &'static str,
    kind: PosKind,
    v: Vec<(usize, usize)>,
}

impl Origins {
    fn new(item: &'static str, kind: PosKind) -> Self {
        Origins {
            item,
            kind,
            v: Vec::new(),
        }
    }
    fn loc(&self, i: usize) -> Location {
        match self.v.get(i) {
            None => Location {
                item: self.item,
                index: i,
                ..Default::default()
            },
            Some(&(index, pos)) => Location {
                item: self.item,
                index,
                place: match self.kind {
                    PosKind::Line => Some(Place::Line(pos)),
                    PosKind::Byte => Some(Place::Byte(pos)),
                    PosKind::None => None,
                },
            },
        }
    }
}

struct Raw {
    format: Option<Format>,
    positions: Vec<[f64; 3]>,
    vorig: Origins,
    triangles: Vec<[u32; 3]>,
    torig: Origins,
    source_vertex: Vec<usize>,
    polygons_triangulated: usize,
    welded_corners: usize,
    weld_distance: Option<f64>,
}

impl Raw {
    fn new(format: Format, vorig: Origins, torig: Origins) -> Self {
        Raw {
            format: Some(format),
            positions: Vec::new(),
            vorig,
            triangles: Vec::new(),
            torig,
            source_vertex: Vec::new(),
            polygons_triangulated: 0,
            welded_corners: 0,
            weld_distance: None,
        }
    }

    /// Add a polygon (already range-checked indices) under the policy.
    fn polygon(
        &mut self,
        corners: &[u32],
        origin: (usize, usize),
        opts: &ImportOptions,
        format: Format,
    ) -> Result<(), ImportError> {
        debug_assert!(corners.len() >= 3);
        if corners.len() > 3 {
            if opts.polygons == PolygonPolicy::Refuse {
                let mut o = Origins::new(self.torig.item, self.torig.kind);
                o.v.push(origin);
                return Err(ImportError::Polygon {
                    format,
                    at: o.loc(0),
                    corners: corners.len(),
                });
            }
            self.polygons_triangulated += 1;
        }
        for k in 1..corners.len() - 1 {
            self.triangles.push([corners[0], corners[k], corners[k + 1]]);
            self.torig.v.push(origin);
        }
        Ok(())
    }
}

// ----- validation -----------------------------------------------------------------

/// Union–find with path halving.
struct Dsu(Vec<u32>);

impl Dsu {
    fn new(n: usize) -> Self {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
}

fn check_raw(raw: Raw, opts: &ImportOptions) -> Result<Imported, ImportError> {
    let Raw {
        format,
        positions,
        vorig,
        triangles,
        torig,
        source_vertex,
        polygons_triangulated,
        welded_corners,
        weld_distance,
    } = raw;
    let nv = positions.len();
    let nt = triangles.len();
    if nt == 0 {
        return Err(ImportError::NoTriangles { format });
    }
    for (v, p) in positions.iter().enumerate() {
        if let Some(c) = (0..3).find(|&c| !p[c].is_finite()) {
            return Err(ImportError::NonFinite {
                vertex: v,
                at: vorig.loc(v),
                coordinate: c,
                value: p[c],
            });
        }
    }
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= nv) {
            let mut at = torig.loc(t);
            if at.item.is_empty() {
                at.item = "triangle";
            }
            return Err(ImportError::IndexOutOfRange {
                format,
                at,
                index: v as i64,
                vertices: nv,
            });
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(ImportError::RepeatedVertex {
                triangle: t,
                at: torig.loc(t),
                vertices: *tri,
                weld_distance,
            });
        }
    }
    // Duplicates: same vertex set.
    let mut keys: Vec<([u32; 3], u32)> = triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut k = *tri;
            k.sort_unstable();
            (k, t as u32)
        })
        .collect();
    keys.sort_unstable();
    if let Some(w) = keys.windows(2).filter(|w| w[0].0 == w[1].0).min_by_key(|w| w[1].1) {
        let (a, b) = (w[0].1 as usize, w[1].1 as usize);
        return Err(ImportError::DuplicateTriangle {
            first: (a, torig.loc(a)),
            second: (b, torig.loc(b)),
            vertices: w[0].0,
        });
    }
    drop(keys);
    // Edges: (lo, hi, triangle, forward) sorted.
    let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * nt);
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            half.push((a.min(b), a.max(b), t as u32, a < b));
        }
    }
    half.sort_unstable();
    let mut groups: Vec<(usize, usize)> = Vec::new(); // ranges in `half`
    let mut s = 0;
    while s < half.len() {
        let mut e = s + 1;
        while e < half.len() && half[e].0 == half[s].0 && half[e].1 == half[s].1 {
            e += 1;
        }
        groups.push((s, e));
        s = e;
    }
    let len = |a: u32, b: u32| norm(sub(positions[a as usize], positions[b as usize]));
    let (mut sum, mut min_e, mut max_e) = (0.0, f64::INFINITY, 0.0f64);
    for &(s, _) in &groups {
        let l = len(half[s].0, half[s].1);
        sum += l;
        min_e = min_e.min(l);
        max_e = max_e.max(l);
    }
    let mean = sum / groups.len() as f64;
    let threshold = opts.min_area_ratio * mean * mean;
    let mut area = 0.0;
    for (t, tri) in triangles.iter().enumerate() {
        let p = tri.map(|v| positions[v as usize]);
        let a = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        if a.is_nan() || a < threshold || a == 0.0 {
            return Err(ImportError::ZeroArea {
                triangle: t,
                at: torig.loc(t),
                vertices: *tri,
                area: a,
                threshold,
            });
        }
        area += a;
    }
    let tl = |t: u32| (t as usize, torig.loc(t as usize));
    for &(s, e) in &groups {
        if e - s > 2 {
            return Err(ImportError::NonManifoldEdge {
                edge: [half[s].0, half[s].1],
                triangles: half[s..e].iter().map(|h| tl(h.2)).collect(),
            });
        }
    }
    for &(s, e) in &groups {
        if e - s == 2 && half[s].3 == half[s + 1].3 {
            let (lo, hi) = (half[s].0, half[s].1);
            return Err(ImportError::InconsistentOrientation {
                edge: if half[s].3 { [lo, hi] } else { [hi, lo] },
                triangles: [tl(half[s].2), tl(half[s + 1].2)],
            });
        }
    }
    // Vertex fans: join the corners of a vertex across its interior edges.
    let corner = |t: u32, v: u32| -> u32 {
        let tri = triangles[t as usize];
        3 * t + (0..3).find(|&k| tri[k] == v).unwrap() as u32
    };
    let mut fans = Dsu::new(3 * nt);
    let mut boundary_edges = 0;
    let mut bdsu = Dsu::new(nv);
    let mut on_boundary = vec![false; nv];
    for &(s, e) in &groups {
        let (a, b) = (half[s].0, half[s].1);
        if e - s == 2 {
            let (t1, t2) = (half[s].2, half[s + 1].2);
            fans.union(corner(t1, a), corner(t2, a));
            fans.union(corner(t1, b), corner(t2, b));
        } else {
            boundary_edges += 1;
            bdsu.union(a, b);
            on_boundary[a as usize] = true;
            on_boundary[b as usize] = true;
        }
    }
    let mut first_root = vec![u32::MAX; nv];
    let mut bad: Option<u32> = None;
    for c in 0..3 * nt as u32 {
        let v = triangles[(c / 3) as usize][(c % 3) as usize];
        let r = fans.find(c);
        let fr = &mut first_root[v as usize];
        if *fr == u32::MAX {
            *fr = r;
        } else if *fr != r && bad.is_none_or(|b| v < b) {
            bad = Some(v);
        }
    }
    if let Some(v) = bad {
        let mut roots: Vec<u32> = (0..3 * nt as u32)
            .filter(|&c| triangles[(c / 3) as usize][(c % 3) as usize] == v)
            .map(|c| fans.find(c))
            .collect();
        roots.sort_unstable();
        roots.dedup();
        return Err(ImportError::NonManifoldVertex {
            vertex: v as usize,
            at: vorig.loc(v as usize),
            fans: roots.len(),
        });
    }
    // Unreferenced vertices.
    let referenced: Vec<bool> = first_root.iter().map(|&r| r != u32::MAX).collect();
    let mut new_index = vec![u32::MAX; nv];
    let mut kept_positions = Vec::with_capacity(nv);
    let mut kept_source = Vec::with_capacity(nv);
    for v in 0..nv {
        if referenced[v] {
            new_index[v] = kept_positions.len() as u32;
            kept_positions.push(positions[v]);
            kept_source.push(source_vertex.get(v).copied().unwrap_or(v));
        } else if opts.unreferenced == UnreferencedPolicy::Refuse {
            return Err(ImportError::UnreferencedVertex {
                vertex: v,
                at: vorig.loc(v),
            });
        }
    }
    let dropped = nv - kept_positions.len();
    let mut comp = Dsu::new(nv);
    for tri in &triangles {
        comp.union(tri[0], tri[1]);
        comp.union(tri[0], tri[2]);
    }
    let components = (0..nv as u32)
        .filter(|&v| referenced[v as usize] && comp.find(v) == v)
        .count();
    let boundary_loops = (0..nv as u32)
        .filter(|&v| on_boundary[v as usize] && bdsu.find(v) == v)
        .count();
    let triangles: Vec<[u32; 3]> = triangles.iter().map(|t| t.map(|v| new_index[v as usize])).collect();
    let mesh = Mesh {
        positions: kept_positions,
        triangles,
    };
    let closed = boundary_edges == 0;
    let report = MeshReport {
        format,
        vertices: mesh.positions.len(),
        triangles: nt,
        edges: groups.len(),
        boundary_edges,
        boundary_loops,
        components,
        closed,
        euler_characteristic: mesh.positions.len() as i64 - groups.len() as i64 + nt as i64,
        mean_edge_length: mean,
        min_edge_length: min_e,
        max_edge_length: max_e,
        area,
        signed_volume: closed.then(|| mesh.signed_volume()),
        dropped_vertices: dropped,
        welded_corners,
        polygons_triangulated,
    };
    Ok(Imported {
        mesh,
        report,
        source_vertex: kept_source,
    })
}

/// Validate an in-memory mesh with the default options, except that
/// unreferenced vertices are refused (the mesh is not changed). Locations
/// in errors name triangles by index.
pub fn validate(mesh: &Mesh) -> Result<MeshReport, ImportError> {
    let opts = ImportOptions {
        unreferenced: UnreferencedPolicy::Refuse,
        ..Default::default()
    };
    validate_with(mesh.clone(), &opts).map(|i| i.report)
}

/// Validate an in-memory mesh; may drop unreferenced vertices.
pub fn validate_with(mesh: Mesh, opts: &ImportOptions) -> Result<Imported, ImportError> {
    let raw = Raw {
        format: None,
        positions: mesh.positions,
        vorig: Origins::new("", PosKind::None),
        triangles: mesh.triangles,
        torig: Origins::new("", PosKind::None),
        source_vertex: Vec::new(),
        polygons_triangulated: 0,
        welded_corners: 0,
        weld_distance: None,
    };
    check_raw(raw, opts)
}

// ----- entry points ---------------------------------------------------------------

/// Read and validate a mesh file; the format comes from the extension.
pub fn read_path(path: &Path, opts: &ImportOptions) -> Result<Imported, ImportError> {
    let format = Format::from_path(path).ok_or_else(|| ImportError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let bytes = std::fs::read(path).map_err(|error| ImportError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse(&bytes, format, opts)
}

/// Parse and validate a mesh in the given format.
pub fn parse(bytes: &[u8], format: Format, opts: &ImportOptions) -> Result<Imported, ImportError> {
    match format {
        Format::Obj => parse_obj(bytes, opts),
        Format::Stl => parse_stl(bytes, opts),
        Format::Vtk => parse_vtk(bytes, opts),
        Format::Vtu => parse_vtu(bytes, opts),
    }
}

// ----- text tokens ---------------------------------------------------------------

/// Whitespace-separated tokens with their 1-based line numbers.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    cur: std::str::SplitWhitespace<'a>,
    line: usize,
    peeked: Option<(&'a str, usize)>,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, first_line: usize) -> Self {
        let mut lines = text.lines().enumerate();
        for _ in 1..first_line {
            lines.next();
        }
        Tokens {
            lines,
            cur: "".split_whitespace(),
            line: first_line.saturating_sub(1),
            peeked: None,
        }
    }
    fn next(&mut self) -> Option<(&'a str, usize)> {
        if let Some(p) = self.peeked.take() {
            return Some(p);
        }
        loop {
            if let Some(t) = self.cur.next() {
                return Some((t, self.line));
            }
            let (i, l) = self.lines.next()?;
            self.line = i + 1;
            self.cur = l.split_whitespace();
        }
    }
    fn peek(&mut self) -> Option<(&'a str, usize)> {
        if self.peeked.is_none() {
            self.peeked = self.next();
        }
        self.peeked
    }
    /// Drop the rest of the current line.
    fn skip_line(&mut self) {
        if let Some((_, l)) = self.peeked
            && l == self.line
        {
            self.peeked = None;
        }
        self.cur = "".split_whitespace();
    }
    /// Drop lines up to and including the next blank one (after METADATA).
    fn skip_to_blank_line(&mut self) {
        self.skip_line();
        self.peeked = None;
        for (i, l) in self.lines.by_ref() {
            self.line = i + 1;
            if l.trim().is_empty() {
                break;
            }
        }
    }
}

fn text_of(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    String::from_utf8_lossy(bytes)
}

fn at_line(line: usize) -> Location {
    Location {
        place: Some(Place::Line(line)),
        ..Default::default()
    }
}

// ----- OBJ ------------------------------------------------------------------------

/// Parse and validate an OBJ file.
pub fn parse_obj(bytes: &[u8], opts: &ImportOptions) -> Result<Imported, ImportError> {
    let text = text_of(bytes);
    let fmt = Format::Obj;
    let syntax = |line: usize, message: String| ImportError::Syntax {
        format: fmt,
        at: at_line(line),
        message,
    };
    let mut raw = Raw::new(
        fmt,
        Origins::new("", PosKind::Line),
        Origins::new("face", PosKind::Line),
    );
    // Faces: corners as 0-based indices (not yet range-checked), origin.
    let mut faces: Vec<(Vec<i64>, usize, usize, Vec<i64>)> = Vec::new();
    let mut logical = String::new();
    let mut logical_line = 0;
    for (i, physical) in text.lines().enumerate() {
        let stripped = match physical.find('#') {
            Some(p) => &physical[..p],
            None => physical,
        };
        if logical.is_empty() {
            logical_line = i + 1;
        }
        let trimmed = stripped.trim_end();
        if let Some(cont) = trimmed.strip_suffix('\\') {
            logical.push_str(cont);
            logical.push(' ');
            continue;
        }
        logical.push_str(stripped);
        let line = logical_line;
        let mut toks = logical.split_whitespace();
        let Some(kw) = toks.next() else {
            logical.clear();
            continue;
        };
        let args: Vec<&str> = toks.collect();
        match kw {
            "v" => {
                if !matches!(args.len(), 3 | 4 | 6) {
                    return Err(syntax(
                        line,
                        format!(
                            "a vertex needs 3 coordinates (x y z, optionally w, or x y z r g b), found {} values",
                            args.len()
                        ),
                    ));
                }
                let mut vals = [0.0; 4];
                for (k, a) in args.iter().enumerate().take(4) {
                    vals[k] = a
                        .parse::<f64>()
                        .map_err(|_| syntax(line, format!("invalid number '{a}' in a vertex")))?;
                }
                if args.len() == 4 && vals[3] != 1.0 {
                    return Err(ImportError::Unsupported {
                        format: fmt,
                        at: at_line(line),
                        message: format!("vertex weight w = {} (only w = 1 is supported)", args[3]),
                    });
                }
                if args.len() == 6 {
                    for a in &args[3..] {
                        a.parse::<f64>()
                            .map_err(|_| syntax(line, format!("invalid colour value '{a}' in a vertex")))?;
                    }
                }
                raw.vorig.v.push((raw.positions.len(), line));
                raw.source_vertex.push(raw.positions.len());
                raw.positions.push([vals[0], vals[1], vals[2]]);
            }
            "f" | "fo" => {
                if args.len() < 3 {
                    return Err(syntax(
                        line,
                        format!("a face needs at least 3 vertices, found {}", args.len()),
                    ));
                }
                let mut corners = Vec::with_capacity(args.len());
                let mut written = Vec::with_capacity(args.len());
                for a in &args {
                    let parts: Vec<&str> = a.split('/').collect();
                    let bad = || {
                        syntax(
                            line,
                            format!("invalid face corner '{a}' (expected v, v/vt, v/vt/vn or v//vn)"),
                        )
                    };
                    if parts.len() > 3 || parts[0].is_empty() {
                        return Err(bad());
                    }
                    if parts.len() == 2 && parts[1].is_empty() {
                        return Err(bad());
                    }
                    for p in &parts[1..] {
                        if !p.is_empty() && p.parse::<i64>().is_err() {
                            return Err(bad());
                        }
                    }
                    let idx: i64 = parts[0].parse().map_err(|_| bad())?;
                    if idx == 0 {
                        return Err(syntax(
                            line,
                            format!("face corner '{a}' has vertex index 0 (OBJ indices start at 1)"),
                        ));
                    }
                    written.push(idx);
                    corners.push(if idx > 0 {
                        idx - 1
                    } else {
                        raw.positions.len() as i64 + idx
                    });
                }
                faces.push((corners, faces.len(), line, written));
            }
            "vt" | "vn" | "vp" | "o" | "g" | "s" | "usemtl" | "mtllib" => {}
            "l" | "p" | "curv" | "curv2" | "surf" | "cstype" | "deg" | "bmat" | "step" | "parm" | "trim" | "hole"
            | "scrv" | "sp" | "end" | "con" => {
                return Err(ImportError::Unsupported {
                    format: fmt,
                    at: at_line(line),
                    message: format!("'{kw}' statements (points, lines, curves and surfaces) are not supported"),
                });
            }
            other => {
                return Err(ImportError::Unsupported {
                    format: fmt,
                    at: at_line(line),
                    message: format!("unknown statement '{other}'"),
                });
            }
        }
        logical.clear();
    }
    let nv = raw.positions.len();
    for (corners, index, line, written) in faces {
        let mut c32 = Vec::with_capacity(corners.len());
        for (k, &c) in corners.iter().enumerate() {
            if c < 0 || c as usize >= nv {
                return Err(ImportError::IndexOutOfRange {
                    format: Some(fmt),
                    at: Location {
                        item: "face",
                        index,
                        place: Some(Place::Line(line)),
                    },
                    index: written[k],
                    vertices: if written[k] < 0 { (c - written[k]) as usize } else { nv },
                });
            }
            c32.push(c as u32);
        }
        raw.polygon(&c32, (index, line), opts, fmt)?;
    }
    check_raw(raw, opts)
}

// ----- STL ------------------------------------------------------------------------

fn stl_binary_size(bytes: &[u8]) -> Option<(u64, u64)> {
    (bytes.len() >= 84).then(|| {
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as u64;
        (n, 84 + 50 * n)
    })
}

/// Parse, weld and validate an STL file, ASCII or binary. A file is binary
/// when its size is exactly 84 + 50 × (facet count in the header) — which
/// an ASCII file cannot satisfy below ~7 GB — so binary files whose header
/// begins with "solid" are recognised; otherwise it must begin with "solid".
pub fn parse_stl(bytes: &[u8], opts: &ImportOptions) -> Result<Imported, ImportError> {
    let fmt = Format::Stl;
    let size = stl_binary_size(bytes);
    let mut raw = if let Some((n, expect)) = size
        && expect == bytes.len() as u64
    {
        stl_binary(bytes, n as usize)?
    } else {
        let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let start = body.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(body.len());
        let is_solid = body[start..].len() >= 5 && body[start..start + 5].eq_ignore_ascii_case(b"solid");
        let binary_note = match size {
            Some((n, expect)) => format!(
                "as binary STL, the header declares {n} facets, which needs {expect} bytes, but the file has {}",
                bytes.len()
            ),
            None => format!(
                "the file has {} bytes, too short for binary STL (84 at least)",
                bytes.len()
            ),
        };
        if !is_solid {
            return Err(ImportError::Syntax {
                format: fmt,
                at: Location::default(),
                message: format!("not ASCII STL (does not begin with 'solid') and not binary STL: {binary_note}"),
            });
        }
        match stl_ascii(bytes, opts) {
            Ok(r) => r,
            Err(ImportError::Syntax { format, at, message }) if std::str::from_utf8(bytes).is_err() => {
                return Err(ImportError::Syntax {
                    format,
                    at,
                    message: format!("{message} (the file is not valid text; {binary_note})"),
                });
            }
            Err(e) => return Err(e),
        }
    };
    // Non-finite corners before welding.
    for (c, p) in raw.positions.iter().enumerate() {
        if let Some(k) = (0..3).find(|&k| !p[k].is_finite()) {
            return Err(ImportError::NonFinite {
                vertex: c,
                at: raw.vorig.loc(c),
                coordinate: k,
                value: p[k],
            });
        }
    }
    let (map, kept, dist) = weld(&raw.positions, opts.weld_tolerance);
    let corners = raw.positions.len();
    raw.welded_corners = corners - kept.len();
    raw.weld_distance = Some(dist);
    raw.positions = kept.iter().map(|&c| raw.positions[c]).collect();
    raw.vorig.v = kept.iter().map(|&c| raw.vorig.v[c]).collect();
    raw.source_vertex = kept;
    for t in &mut raw.triangles {
        *t = t.map(|c| map[c as usize]);
    }
    check_raw(raw, opts)
}

fn stl_binary(bytes: &[u8], n: usize) -> Result<Raw, ImportError> {
    let mut raw = Raw::new(
        Format::Stl,
        Origins::new("facet", PosKind::Byte),
        Origins::new("facet", PosKind::Byte),
    );
    if n == 0 {
        return Err(ImportError::NoTriangles {
            format: Some(Format::Stl),
        });
    }
    raw.positions.reserve(3 * n);
    for f in 0..n {
        let base = 84 + 50 * f;
        for k in 0..3 {
            let off = base + 12 + 12 * k;
            let p: [f64; 3] = std::array::from_fn(|d| {
                f32::from_le_bytes(bytes[off + 4 * d..off + 4 * d + 4].try_into().unwrap()) as f64
            });
            raw.vorig.v.push((f, off));
            raw.positions.push(p);
        }
        let c = 3 * f as u32;
        raw.triangles.push([c, c + 1, c + 2]);
        raw.torig.v.push((f, base));
    }
    Ok(raw)
}

fn stl_ascii(bytes: &[u8], opts: &ImportOptions) -> Result<Raw, ImportError> {
    let fmt = Format::Stl;
    let text = text_of(bytes);
    let mut tk = Tokens::new(&text, 1);
    let mut raw = Raw::new(
        fmt,
        Origins::new("facet", PosKind::Line),
        Origins::new("facet", PosKind::Line),
    );
    let syntax = |line: usize, message: String| ImportError::Syntax {
        format: fmt,
        at: at_line(line),
        message,
    };
    let eof = |what: &str, line: usize| syntax(line, format!("unexpected end of file, expected {what}"));
    let mut facet = 0usize;
    let mut solids = 0;
    loop {
        // Outside a solid.
        let Some((t, line)) = tk.next() else {
            if solids == 0 {
                return Err(eof("'solid'", tk.line));
            }
            break;
        };
        if !t.eq_ignore_ascii_case("solid") {
            return Err(syntax(line, format!("expected 'solid', found '{t}'")));
        }
        solids += 1;
        tk.skip_line();
        loop {
            let Some((t, line)) = tk.next() else {
                return Err(eof("'facet' or 'endsolid'", tk.line));
            };
            if t.eq_ignore_ascii_case("endsolid") {
                tk.skip_line();
                break;
            }
            if !t.eq_ignore_ascii_case("facet") {
                return Err(syntax(line, format!("expected 'facet' or 'endsolid', found '{t}'")));
            }
            let facet_line = line;
            let expect = |tk: &mut Tokens, word: &str| -> Result<(), ImportError> {
                match tk.next() {
                    Some((t, _)) if t.eq_ignore_ascii_case(word) => Ok(()),
                    Some((t, l)) => Err(syntax(l, format!("expected '{word}', found '{t}'"))),
                    None => Err(eof(&format!("'{word}'"), facet_line)),
                }
            };
            expect(&mut tk, "normal")?;
            for _ in 0..3 {
                match tk.next() {
                    Some((t, l)) => {
                        t.parse::<f64>()
                            .map_err(|_| syntax(l, format!("invalid number '{t}' in a facet normal")))?;
                    }
                    None => return Err(eof("a facet normal", facet_line)),
                }
            }
            expect(&mut tk, "outer")?;
            expect(&mut tk, "loop")?;
            let first = raw.positions.len() as u32;
            loop {
                match tk.next() {
                    Some((t, l)) if t.eq_ignore_ascii_case("vertex") => {
                        let mut p = [0.0; 3];
                        for c in &mut p {
                            let (v, vl) = tk.next().ok_or_else(|| eof("vertex coordinates", l))?;
                            *c = v
                                .parse::<f64>()
                                .map_err(|_| syntax(vl, format!("invalid number '{v}' in a vertex")))?;
                        }
                        raw.positions.push(p);
                        raw.vorig.v.push((facet, l));
                    }
                    Some((t, _)) if t.eq_ignore_ascii_case("endloop") => break,
                    Some((t, l)) => return Err(syntax(l, format!("expected 'vertex' or 'endloop', found '{t}'"))),
                    None => return Err(eof("'vertex' or 'endloop'", facet_line)),
                }
            }
            let count = raw.positions.len() as u32 - first;
            if count < 3 {
                return Err(syntax(
                    facet_line,
                    format!("facet {facet} has {count} vertices, needs 3"),
                ));
            }
            let corners: Vec<u32> = (first..first + count).collect();
            raw.polygon(&corners, (facet, facet_line), opts, fmt)?;
            expect(&mut tk, "endfacet")?;
            facet += 1;
        }
    }
    if raw.triangles.is_empty() {
        return Err(ImportError::NoTriangles { format: Some(fmt) });
    }
    Ok(raw)
}

/// Weld points: returns the map point → kept vertex, the kept points (by
/// their first index) and the absolute welding distance. A point joins the
/// lowest-numbered kept vertex within the distance, else is kept.
fn weld(points: &[[f64; 3]], rel_tol: f64) -> (Vec<u32>, Vec<usize>, f64) {
    // Exact duplicates first (by sorting), as most STL corners are.
    // +0.0 and −0.0 are the same point.
    let key = |i: usize| points[i].map(|x| (x + 0.0).to_bits());
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(i as usize), i));
    let mut first_of = vec![0u32; points.len()]; // point → first identical point
    for g in order.chunk_by(|&a, &b| key(a as usize) == key(b as usize)) {
        for &i in g {
            first_of[i as usize] = g[0];
        }
    }
    drop(order);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let tol = if points.is_empty() {
        0.0
    } else {
        rel_tol.max(0.0) * norm(sub(hi, lo))
    };
    let exact = !tol.is_finite() || tol <= 0.0;
    // Grid of cells of size `tol`; each cell's kept vertices as a linked
    // list (`heads` by hashed cell, `next` by vertex). Distinct cells that
    // hash alike share a list, which only adds candidates.
    let cell_hash = |p: &[f64; 3]| -> [i64; 3] { std::array::from_fn(|d| ((p[d] - lo[d]) / tol).floor() as i64) };
    let mix = |c: [i64; 3]| {
        (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
    };
    let mut heads: HashMap<u64, u32> = HashMap::new();
    let mut next: Vec<u32> = Vec::new();
    let mut map = vec![u32::MAX; points.len()];
    let mut kept: Vec<usize> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let f = first_of[i] as usize;
        if f != i {
            map[i] = map[f];
            continue;
        }
        let mut best: Option<u32> = None;
        let c = if exact { [0; 3] } else { cell_hash(p) };
        if !exact {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let mut k = heads
                            .get(&mix([c[0] + dx, c[1] + dy, c[2] + dz]))
                            .copied()
                            .unwrap_or(u32::MAX);
                        while k != u32::MAX {
                            let d = sub(*p, points[kept[k as usize]]);
                            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= tol * tol && best.is_none_or(|b| k < b) {
                                best = Some(k);
                            }
                            k = next[k as usize];
                        }
                    }
                }
            }
        }
        map[i] = best.unwrap_or_else(|| {
            kept.push(i);
            let id = (kept.len() - 1) as u32;
            if !exact {
                let h = heads.entry(mix(c)).or_insert(u32::MAX);
                next.push(*h);
                *h = id;
            }
            id
        });
    }
    (map, kept, if exact { 0.0 } else { tol })
}

// ----- legacy VTK -----------------------------------------------------------------

/// Cells as flat connectivity with offsets, and the line of each cell.
#[derive(Default)]
struct Cells {
    conn: Vec<i64>,
    ends: Vec<usize>,
    lines: Vec<usize>,
}

impl Cells {
    fn len(&self) -> usize {
        self.ends.len()
    }
    fn cell(&self, i: usize) -> &[i64] {
        let s = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.conn[s..self.ends[i]]
    }
}

/// Parse and validate a legacy ASCII VTK file.
pub fn parse_vtk(bytes: &[u8], opts: &ImportOptions) -> Result<Imported, ImportError> {
    let fmt = Format::Vtk;
    let text = text_of(bytes);
    let syntax = |line: usize, message: String| ImportError::Syntax {
        format: fmt,
        at: at_line(line),
        message,
    };
    let unsupported = |line: usize, message: String| ImportError::Unsupported {
        format: fmt,
        at: at_line(line),
        message,
    };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if !header
        .trim_start()
        .to_ascii_lowercase()
        .starts_with("# vtk datafile version")
    {
        return Err(syntax(
            1,
            format!("expected '# vtk DataFile Version x.y', found '{}'", header.trim()),
        ));
    }
    let _title = lines.next();
    let encoding = lines
        .next()
        .ok_or_else(|| syntax(3, "missing ASCII/BINARY line".into()))?;
    match encoding.trim().to_ascii_uppercase().as_str() {
        "ASCII" => {}
        "BINARY" => return Err(unsupported(3, "legacy BINARY VTK files (write ASCII or .vtu)".into())),
        other => return Err(syntax(3, format!("expected ASCII or BINARY, found '{other}'"))),
    }
    let mut tk = Tokens::new(&text, 4);
    let eof = |what: &str, line: usize| syntax(line, format!("unexpected end of file, expected {what}"));
    let (kw, line) = tk.next().ok_or_else(|| eof("DATASET", 4))?;
    if !kw.eq_ignore_ascii_case("DATASET") {
        return Err(syntax(line, format!("expected DATASET, found '{kw}'")));
    }
    let (dataset, line) = tk.next().ok_or_else(|| eof("a dataset type", line))?;
    let dataset = dataset.to_ascii_uppercase();
    if dataset != "POLYDATA" && dataset != "UNSTRUCTURED_GRID" {
        return Err(unsupported(
            line,
            format!("dataset {dataset} (only POLYDATA and UNSTRUCTURED_GRID)"),
        ));
    }
    let poly = dataset == "POLYDATA";

    fn int<'a>(
        tk: &mut Tokens<'a>,
        what: &str,
        after: usize,
        syntax: &dyn Fn(usize, String) -> ImportError,
    ) -> Result<(i64, usize), ImportError> {
        let (t, l) = tk
            .next()
            .ok_or_else(|| syntax(after, format!("unexpected end of file, expected {what}")))?;
        let v = t
            .parse::<i64>()
            .map_err(|_| syntax(l, format!("expected {what} (an integer), found '{t}'")))?;
        Ok((v, l))
    }
    fn count<'a>(
        tk: &mut Tokens<'a>,
        what: &str,
        after: usize,
        syntax: &dyn Fn(usize, String) -> ImportError,
    ) -> Result<usize, ImportError> {
        let (v, l) = int(tk, what, after, syntax)?;
        usize::try_from(v).map_err(|_| syntax(l, format!("{what} {v} is negative")))
    }
    // A cell section (POLYGONS, CELLS, ...) in either layout.
    let read_cells = |tk: &mut Tokens, kw: &str, line: usize| -> Result<Cells, ImportError> {
        let a = count(tk, &format!("the cell count of {kw}"), line, &syntax)?;
        let b = count(tk, &format!("the size of {kw}"), line, &syntax)?;
        let mut cells = Cells::default();
        if tk.peek().is_some_and(|(t, _)| t.eq_ignore_ascii_case("OFFSETS")) {
            // VTK 5.x: a = number of offsets (cells + 1), b = connectivity size.
            let (_, l) = tk.next().unwrap();
            tk.next().ok_or_else(|| eof("the OFFSETS data type", l))?;
            let mut offs = Vec::with_capacity(a);
            for _ in 0..a {
                let (v, vl) = int(tk, "an offset", l, &syntax)?;
                offs.push((v, vl));
            }
            let (t, l2) = tk.next().ok_or_else(|| eof("CONNECTIVITY", l))?;
            if !t.eq_ignore_ascii_case("CONNECTIVITY") {
                return Err(syntax(l2, format!("expected CONNECTIVITY, found '{t}'")));
            }
            tk.next().ok_or_else(|| eof("the CONNECTIVITY data type", l2))?;
            for _ in 0..b {
                cells.conn.push(int(tk, "a point index", l2, &syntax)?.0);
            }
            if a > 0 && offs[0].0 != 0 {
                return Err(syntax(
                    offs[0].1,
                    format!("the first offset of {kw} must be 0, found {}", offs[0].0),
                ));
            }
            for w in offs.windows(2) {
                let (s, e) = (w[0].0, w[1].0);
                if e < s || e as usize > b {
                    return Err(syntax(
                        w[1].1,
                        format!("offset {e} of {kw} is out of order or beyond the connectivity size {b}"),
                    ));
                }
                cells.ends.push(e as usize);
                cells.lines.push(w[1].1);
            }
            if a > 0 && offs[a - 1].0 as usize != b {
                return Err(syntax(
                    offs[a - 1].1,
                    format!(
                        "the last offset of {kw} is {}, but the connectivity has {b} entries",
                        offs[a - 1].0
                    ),
                ));
            }
        } else {
            let mut used = 0usize;
            for c in 0..a {
                let (k, l) = int(tk, "a cell size", line, &syntax)?;
                if k < 0 {
                    return Err(syntax(l, format!("cell {c} of {kw} has negative size {k}")));
                }
                for _ in 0..k {
                    cells.conn.push(int(tk, "a point index", l, &syntax)?.0);
                }
                used += 1 + k as usize;
                cells.ends.push(cells.conn.len());
                cells.lines.push(l);
            }
            if used != b {
                return Err(syntax(
                    line,
                    format!("{kw} declares size {b}, but its {a} cells take {used} numbers"),
                ));
            }
        }
        Ok(cells)
    };

    let mut raw = Raw::new(
        fmt,
        Origins::new("point", PosKind::Line),
        Origins::new("cell", PosKind::Line),
    );
    let mut points_seen = false;
    let mut cells: Option<(Cells, usize, &'static str)> = None;
    let mut types: Option<(Vec<(i64, usize)>, usize)> = None;
    while let Some((kw, line)) = tk.next() {
        match kw.to_ascii_uppercase().as_str() {
            "POINTS" => {
                let n = count(&mut tk, "the number of points", line, &syntax)?;
                tk.next().ok_or_else(|| eof("the POINTS data type", line))?;
                raw.positions.reserve(n);
                for i in 0..n {
                    let mut p = [0.0; 3];
                    let mut first_line = line;
                    for (c, slot) in p.iter_mut().enumerate() {
                        let (t, l) = tk.next().ok_or_else(|| {
                            eof(
                                &format!("3 × {n} coordinates of POINTS (line {line}), found {}", 3 * i + c),
                                line,
                            )
                        })?;
                        if c == 0 {
                            first_line = l;
                        }
                        *slot = t
                            .parse::<f64>()
                            .map_err(|_| syntax(l, format!("invalid coordinate '{t}' of point {i}")))?;
                    }
                    raw.positions.push(p);
                    raw.vorig.v.push((i, first_line));
                }
                points_seen = true;
            }
            "POLYGONS" if poly => {
                cells = Some((read_cells(&mut tk, "POLYGONS", line)?, line, "POLYGONS"));
            }
            "CELLS" if !poly => {
                cells = Some((read_cells(&mut tk, "CELLS", line)?, line, "CELLS"));
            }
            "VERTICES" | "LINES" | "TRIANGLE_STRIPS" if poly => {
                let c = read_cells(&mut tk, kw, line)?;
                if c.len() > 0 {
                    return Err(unsupported(line, format!("{kw} cells (only POLYGONS are read)")));
                }
            }
            "CELL_TYPES" if !poly => {
                let n = count(&mut tk, "the number of cell types", line, &syntax)?;
                let mut v = Vec::with_capacity(n);
                for _ in 0..n {
                    v.push(int(&mut tk, "a cell type", line, &syntax)?);
                }
                types = Some((v, line));
            }
            "METADATA" => tk.skip_to_blank_line(),
            "FIELD" => {
                tk.next().ok_or_else(|| eof("the FIELD name", line))?;
                let arrays = count(&mut tk, "the number of FIELD arrays", line, &syntax)?;
                for _ in 0..arrays {
                    let (_, al) = tk.next().ok_or_else(|| eof("a FIELD array name", line))?;
                    let ncomp = count(&mut tk, "a FIELD array component count", al, &syntax)?;
                    let ntup = count(&mut tk, "a FIELD array tuple count", al, &syntax)?;
                    tk.next().ok_or_else(|| eof("a FIELD array data type", al))?;
                    for _ in 0..ncomp * ntup {
                        tk.next().ok_or_else(|| eof("FIELD array values", al))?;
                    }
                    if tk.peek().is_some_and(|(t, _)| t.eq_ignore_ascii_case("METADATA")) {
                        tk.next();
                        tk.skip_to_blank_line();
                    }
                }
            }
            "POINT_DATA" | "CELL_DATA" => break,
            other => {
                return Err(syntax(
                    line,
                    format!("unexpected keyword '{other}' in a {dataset} dataset"),
                ));
            }
        }
    }
    if !points_seen {
        return Err(syntax(tk.line, "no POINTS section".into()));
    }
    let Some((cells, cells_line, kw)) = cells else {
        return Err(ImportError::NoTriangles { format: Some(fmt) });
    };
    let nv = raw.positions.len();
    if !poly {
        let Some((t, tl)) = &types else {
            return Err(syntax(cells_line, "CELLS without CELL_TYPES".into()));
        };
        if t.len() != cells.len() {
            return Err(syntax(
                *tl,
                format!("CELL_TYPES has {} entries, CELLS has {} cells", t.len(), cells.len()),
            ));
        }
    }
    for c in 0..cells.len() {
        let line = cells.lines[c];
        let at = Location {
            item: "cell",
            index: c,
            place: Some(Place::Line(line)),
        };
        let idx = cells.cell(c);
        let mut corners = Vec::with_capacity(idx.len());
        for &i in idx {
            if i < 0 || i as usize >= nv {
                return Err(ImportError::IndexOutOfRange {
                    format: Some(fmt),
                    at,
                    index: i,
                    vertices: nv,
                });
            }
            corners.push(i as u32);
        }
        if let Some((types, _)) = &types {
            let (ty, tl) = types[c];
            match ty {
                5 if idx.len() == 3 => {}
                5 => return Err(syntax(line, format!("triangle cell {c} has {} points", idx.len()))),
                7 | 9 => {}
                _ => {
                    return Err(ImportError::Unsupported {
                        format: fmt,
                        at: Location {
                            place: Some(Place::Line(tl)),
                            ..at
                        },
                        message: format!(
                            "VTK cell type {ty} (only 5 = triangle, and 7 = polygon / 9 = quad with fan \
                             triangulation)"
                        ),
                    });
                }
            }
        }
        if idx.len() < 3 {
            return Err(syntax(line, format!("{kw} cell {c} has {} points, needs 3", idx.len())));
        }
        raw.polygon(&corners, (c, line), opts, fmt)?;
    }
    raw.source_vertex = (0..nv).collect();
    check_raw(raw, opts)
}

// ----- VTU ------------------------------------------------------------------------

struct Tag<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
    line: usize,
    /// Byte just after the start tag.
    end: usize,
    self_closing: bool,
}

impl<'a> Tag<'a> {
    fn attr(&self, k: &str) -> Option<&'a str> {
        self.attrs.iter().find(|(n, _)| *n == k).map(|(_, v)| *v)
    }
}

/// A DataArray to decode.
struct ArrayRef<'a> {
    ty: &'a str,
    name: String,
    comps: usize,
    format: &'a str,
    offset: Option<usize>,
    line: usize,
    content: (usize, usize),
}

struct VtuPiece<'a> {
    points: usize,
    cells: usize,
    line: usize,
    arrays: Vec<(&'a str, ArrayRef<'a>)>, // (parent element, array)
}

enum Values {
    F(Vec<f64>),
    I(Vec<i64>),
}

/// Parse and validate a VTK XML unstructured grid (.vtu).
pub fn parse_vtu(bytes: &[u8], opts: &ImportOptions) -> Result<Imported, ImportError> {
    let fmt = Format::Vtu;
    let syntax = |line: usize, message: String| ImportError::Syntax {
        format: fmt,
        at: at_line(line),
        message,
    };
    let unsupported = |line: usize, message: String| ImportError::Unsupported {
        format: fmt,
        at: at_line(line),
        message,
    };
    // ---- scan the XML (up to AppendedData) ----
    let mut pos = 0usize;
    let mut line = 1usize;
    let mut stack: Vec<&str> = Vec::new();
    let mut file_attrs: Option<Tag> = None;
    let mut pieces: Vec<VtuPiece> = Vec::new();
    let mut open_array: Option<ArrayRef> = None;
    let mut appended: Option<(usize, &str, usize)> = None; // (data start, encoding, line)
    let count_lines = |a: usize, b: usize| bytes[a..b].iter().filter(|&&c| c == b'\n').count();
    while let Some(lt) = bytes[pos..].iter().position(|&c| c == b'<').map(|p| p + pos) {
        line += count_lines(pos, lt);
        let here = line;
        let rest = &bytes[lt..];
        let skip_to = |pat: &[u8]| -> Result<usize, ImportError> {
            bytes[lt..]
                .windows(pat.len())
                .position(|w| w == pat)
                .map(|p| lt + p + pat.len())
                .ok_or_else(|| {
                    syntax(
                        here,
                        format!("unterminated markup, expected '{}'", String::from_utf8_lossy(pat)),
                    )
                })
        };
        let next = if rest.starts_with(b"<?") {
            skip_to(b"?>")?
        } else if rest.starts_with(b"<!--") {
            skip_to(b"-->")?
        } else if rest.starts_with(b"<![CDATA[") {
            skip_to(b"]]>")?
        } else if rest.starts_with(b"<!") {
            skip_to(b">")?
        } else if rest.starts_with(b"</") {
            let gt = skip_to(b">")?;
            let name = std::str::from_utf8(&bytes[lt + 2..gt - 1])
                .map_err(|_| syntax(here, "the XML is not valid UTF-8".into()))?
                .trim();
            if stack.last() != Some(&name) {
                return Err(syntax(
                    here,
                    format!("closing tag </{name}> does not match <{}>", stack.last().unwrap_or(&"")),
                ));
            }
            stack.pop();
            if name == "DataArray"
                && let Some(mut a) = open_array.take()
            {
                a.content.1 = lt;
                let parent = stack.last().copied().unwrap_or("");
                if let Some(p) = pieces.last_mut() {
                    p.arrays.push((parent, a));
                }
            }
            gt
        } else {
            let tag = parse_tag(bytes, lt, here).map_err(|m| syntax(here, m))?;
            match tag.name {
                "VTKFile" => {
                    if tag.attr("type") != Some("UnstructuredGrid") {
                        return Err(unsupported(
                            here,
                            format!(
                                "VTKFile type '{}' (only UnstructuredGrid)",
                                tag.attr("type").unwrap_or("")
                            ),
                        ));
                    }
                    if let Some(c) = tag.attr("compressor")
                        && !c.is_empty()
                    {
                        return Err(unsupported(here, format!("compressed data (compressor=\"{c}\")")));
                    }
                }
                "Piece" => {
                    let get = |k: &str| -> Result<usize, ImportError> {
                        let v = tag.attr(k).ok_or_else(|| syntax(here, format!("Piece without {k}")))?;
                        v.trim()
                            .parse()
                            .map_err(|_| syntax(here, format!("{k}=\"{v}\" is not a count")))
                    };
                    pieces.push(VtuPiece {
                        points: get("NumberOfPoints")?,
                        cells: get("NumberOfCells")?,
                        line: here,
                        arrays: Vec::new(),
                    });
                }
                "DataArray" => {
                    let comps = match tag.attr("NumberOfComponents") {
                        None => 1,
                        Some(c) => c
                            .trim()
                            .parse()
                            .map_err(|_| syntax(here, format!("NumberOfComponents=\"{c}\" is not a count")))?,
                    };
                    let offset = match tag.attr("offset") {
                        None => None,
                        Some(o) => Some(
                            o.trim()
                                .parse()
                                .map_err(|_| syntax(here, format!("offset=\"{o}\" is not a byte offset")))?,
                        ),
                    };
                    let a = ArrayRef {
                        ty: tag.attr("type").unwrap_or(""),
                        name: tag.attr("Name").unwrap_or("").to_string(),
                        comps,
                        format: tag.attr("format").unwrap_or("ascii"),
                        offset,
                        line: here,
                        content: (tag.end, tag.end),
                    };
                    if tag.self_closing {
                        let parent = stack.last().copied().unwrap_or("");
                        if let Some(p) = pieces.last_mut() {
                            p.arrays.push((parent, a));
                        }
                    } else {
                        open_array = Some(a);
                    }
                }
                "AppendedData" => {
                    let enc = tag.attr("encoding").unwrap_or("raw");
                    let us = bytes[tag.end..]
                        .iter()
                        .position(|&c| c == b'_')
                        .ok_or_else(|| syntax(here, "AppendedData without the '_' marker".into()))?;
                    appended = Some((tag.end + us + 1, enc, here));
                    break;
                }
                _ => {}
            }
            if !tag.self_closing {
                stack.push(tag.name);
            }
            let end = tag.end;
            if tag.name == "VTKFile" {
                file_attrs = Some(tag);
            }
            end
        };
        line += count_lines(lt, next);
        pos = next;
    }
    let Some(file) = file_attrs else {
        return Err(syntax(1, "no <VTKFile> element".into()));
    };
    let big_endian = match file.attr("byte_order").unwrap_or("LittleEndian") {
        "LittleEndian" => false,
        "BigEndian" => true,
        o => {
            return Err(syntax(
                file.line,
                format!("byte_order=\"{o}\" (expected LittleEndian or BigEndian)"),
            ));
        }
    };
    let header64 = match file.attr("header_type").unwrap_or("UInt32") {
        "UInt32" => false,
        "UInt64" => true,
        o => {
            return Err(syntax(
                file.line,
                format!("header_type=\"{o}\" (expected UInt32 or UInt64)"),
            ));
        }
    };
    if pieces.is_empty() {
        return Err(ImportError::NoTriangles { format: Some(fmt) });
    }
    let dec = Decoder {
        bytes,
        big_endian,
        header64,
        appended,
    };
    let mut raw = Raw::new(
        fmt,
        Origins::new("point", PosKind::Line),
        Origins::new("cell", PosKind::Line),
    );
    let mut cell_base = 0usize;
    for piece in &pieces {
        let get = |parent: &str, name: Option<&str>| {
            piece
                .arrays
                .iter()
                .find(|(p, a)| *p == parent && name.is_none_or(|n| a.name == n))
                .map(|(_, a)| a)
        };
        let pts = get("Points", None).ok_or_else(|| syntax(piece.line, "Piece without Points/DataArray".into()))?;
        if pts.comps != 3 {
            return Err(syntax(
                pts.line,
                format!("Points have NumberOfComponents=\"{}\", expected 3", pts.comps),
            ));
        }
        let Values::F(coords) = dec.decode(pts, true)? else {
            unreachable!()
        };
        if coords.len() != 3 * piece.points {
            return Err(syntax(
                pts.line,
                format!(
                    "Points has {} values, expected 3 × NumberOfPoints = {}",
                    coords.len(),
                    3 * piece.points
                ),
            ));
        }
        let base = raw.positions.len();
        for (i, c) in coords.chunks_exact(3).enumerate() {
            raw.positions.push([c[0], c[1], c[2]]);
            raw.vorig.v.push((base + i, pts.line));
        }
        let arr = |name: &str| -> Result<(Vec<i64>, usize), ImportError> {
            let a = get("Cells", Some(name))
                .ok_or_else(|| syntax(piece.line, format!("Piece without Cells/DataArray Name=\"{name}\"")))?;
            match dec.decode(a, false)? {
                Values::I(v) => Ok((v, a.line)),
                Values::F(_) => unreachable!(),
            }
        };
        let (conn, conn_line) = arr("connectivity")?;
        let (offs, offs_line) = arr("offsets")?;
        let (types, types_line) = arr("types")?;
        for (name, len, l) in [("offsets", offs.len(), offs_line), ("types", types.len(), types_line)] {
            if len != piece.cells {
                return Err(syntax(
                    l,
                    format!("{name} has {len} values, expected NumberOfCells = {}", piece.cells),
                ));
            }
        }
        let mut start = 0usize;
        for c in 0..piece.cells {
            let gc = cell_base + c;
            let at = Location {
                item: "cell",
                index: gc,
                place: Some(Place::Line(conn_line)),
            };
            let end = offs[c];
            if end < start as i64 || end as usize > conn.len() {
                return Err(syntax(
                    offs_line,
                    format!(
                        "offset {end} of cell {gc} is out of order or beyond the connectivity length {}",
                        conn.len()
                    ),
                ));
            }
            let idx = &conn[start..end as usize];
            let ty = types[c];
            match ty {
                5 if idx.len() == 3 => {}
                5 => {
                    return Err(syntax(
                        offs_line,
                        format!("triangle cell {gc} has {} points", idx.len()),
                    ));
                }
                7 | 9 if idx.len() >= 3 => {}
                7 | 9 => return Err(syntax(offs_line, format!("polygon cell {gc} has {} points", idx.len()))),
                _ => {
                    return Err(ImportError::Unsupported {
                        format: fmt,
                        at: Location {
                            place: Some(Place::Line(types_line)),
                            ..at
                        },
                        message: format!(
                            "VTK cell type {ty} (only 5 = triangle, and 7 = polygon / 9 = quad with fan \
                             triangulation)"
                        ),
                    });
                }
            }
            let mut corners = Vec::with_capacity(idx.len());
            for &i in idx {
                if i < 0 || i as usize >= piece.points {
                    return Err(ImportError::IndexOutOfRange {
                        format: Some(fmt),
                        at,
                        index: i,
                        vertices: piece.points,
                    });
                }
                corners.push((base + i as usize) as u32);
            }
            raw.polygon(&corners, (gc, conn_line), opts, fmt)?;
            start = end as usize;
        }
        if start != conn.len() {
            return Err(syntax(
                offs_line,
                format!("the last offset is {start}, but connectivity has {} values", conn.len()),
            ));
        }
        cell_base += piece.cells;
    }
    raw.source_vertex = (0..raw.positions.len()).collect();
    check_raw(raw, opts)
}

/// Parse a start tag at `lt` ('<' position).
fn parse_tag(bytes: &[u8], lt: usize, line: usize) -> Result<Tag<'_>, String> {
    let s =
        |a: usize, b: usize| std::str::from_utf8(&bytes[a..b]).map_err(|_| "the XML is not valid UTF-8".to_string());
    let mut i = lt + 1;
    let ns = i;
    while i < bytes.len() && !bytes[i].is_ascii_whitespace() && bytes[i] != b'>' && bytes[i] != b'/' {
        i += 1;
    }
    let name = s(ns, i)?;
    if name.is_empty() {
        return Err("empty tag name".into());
    }
    let mut attrs = Vec::new();
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        match bytes.get(i) {
            None => return Err(format!("unterminated <{name}> tag")),
            Some(b'>') => {
                return Ok(Tag {
                    name,
                    attrs,
                    line,
                    end: i + 1,
                    self_closing: false,
                });
            }
            Some(b'/') => {
                if bytes.get(i + 1) != Some(&b'>') {
                    return Err(format!("malformed <{name}> tag"));
                }
                return Ok(Tag {
                    name,
                    attrs,
                    line,
                    end: i + 2,
                    self_closing: true,
                });
            }
            _ => {
                let an = i;
                while i < bytes.len() && bytes[i] != b'=' && !bytes[i].is_ascii_whitespace() && bytes[i] != b'>' {
                    i += 1;
                }
                let aname = s(an, i)?;
                while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                    i += 1;
                }
                if bytes.get(i) != Some(&b'=') {
                    return Err(format!("attribute '{aname}' of <{name}> without a value"));
                }
                i += 1;
                while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                    i += 1;
                }
                let q = *bytes.get(i).ok_or_else(|| format!("unterminated <{name}> tag"))?;
                if q != b'"' && q != b'\'' {
                    return Err(format!("attribute '{aname}' of <{name}> is not quoted"));
                }
                let vs = i + 1;
                let ve = bytes[vs..]
                    .iter()
                    .position(|&c| c == q)
                    .map(|p| p + vs)
                    .ok_or_else(|| format!("unterminated value of attribute '{aname}'"))?;
                attrs.push((aname, s(vs, ve)?));
                i = ve + 1;
            }
        }
    }
}

struct Decoder<'a> {
    bytes: &'a [u8],
    big_endian: bool,
    header64: bool,
    appended: Option<(usize, &'a str, usize)>,
}

fn b64_value(c: u8) -> Option<u32> {
    match c {
        b'A'..=b'Z' => Some((c - b'A') as u32),
        b'a'..=b'z' => Some((c - b'a' + 26) as u32),
        b'0'..=b'9' => Some((c - b'0' + 52) as u32),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    }
}

/// Decode base64 quad by quad (so that separately encoded, padded blocks
/// concatenate correctly), skipping whitespace, until `want` bytes are
/// produced (or the input ends, if `want` is None). Stops at '<'.
fn base64_decode(input: &[u8], want: Option<usize>) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(want.unwrap_or(input.len() / 4 * 3));
    let mut quad = [0u8; 4];
    let mut n = 0;
    for (i, &c) in input.iter().enumerate() {
        if want.is_some_and(|w| out.len() >= w) || c == b'<' {
            break;
        }
        if c.is_ascii_whitespace() {
            continue;
        }
        if c != b'=' && b64_value(c).is_none() {
            return Err(format!("invalid base64 character '{}' at offset {i}", c as char));
        }
        quad[n] = c;
        n += 1;
        if n == 4 {
            let pad = quad.iter().rev().take_while(|&&c| c == b'=').count();
            if pad > 2 || quad[..4 - pad].contains(&b'=') {
                return Err(format!("invalid base64 padding before offset {i}"));
            }
            let mut v = 0u32;
            for &q in &quad[..4 - pad] {
                v = (v << 6) | b64_value(q).unwrap();
            }
            v <<= 6 * pad as u32;
            let b = [(v >> 16) as u8, (v >> 8) as u8, v as u8];
            out.extend_from_slice(&b[..3 - pad]);
            n = 0;
        }
    }
    if n != 0 {
        return Err("base64 data ends in the middle of a 4-character group".into());
    }
    Ok(out)
}

impl Decoder<'_> {
    fn header_len(&self) -> usize {
        if self.header64 { 8 } else { 4 }
    }

    fn read_header(&self, b: &[u8]) -> usize {
        let h = self.header_len();
        let mut v = [0u8; 8];
        if self.big_endian {
            v[8 - h..].copy_from_slice(&b[..h]);
            u64::from_be_bytes(v) as usize
        } else {
            v[..h].copy_from_slice(&b[..h]);
            u64::from_le_bytes(v) as usize
        }
    }

    /// The array's values, as floats (points) or integers (cells).
    fn decode(&self, a: &ArrayRef, float: bool) -> Result<Values, ImportError> {
        let err = |m: String| ImportError::Syntax {
            format: Format::Vtu,
            at: at_line(a.line),
            message: format!("DataArray \"{}\": {m}", a.name),
        };
        let size = match a.ty {
            "Int8" | "UInt8" => 1,
            "Int16" | "UInt16" => 2,
            "Int32" | "UInt32" | "Float32" => 4,
            "Int64" | "UInt64" | "Float64" => 8,
            t => return Err(err(format!("unknown type \"{t}\""))),
        };
        let is_float = a.ty.starts_with("Float");
        if float != is_float {
            return Err(err(format!(
                "type {} where {} is expected",
                a.ty,
                if float {
                    "a floating-point type"
                } else {
                    "an integer type"
                }
            )));
        }
        if a.format == "ascii" {
            let text = std::str::from_utf8(&self.bytes[a.content.0..a.content.1])
                .map_err(|_| err("ASCII data is not valid text".into()))?;
            return if float {
                text.split_whitespace()
                    .enumerate()
                    .map(|(i, t)| {
                        t.parse::<f64>()
                            .map_err(|_| err(format!("value {i} '{t}' is not a number")))
                    })
                    .collect::<Result<_, _>>()
                    .map(Values::F)
            } else {
                text.split_whitespace()
                    .enumerate()
                    .map(|(i, t)| {
                        let v = t
                            .parse::<i64>()
                            .map_err(|_| err(format!("value {i} '{t}' is not an integer")))?;
                        int_in_range(a.ty, v).map_err(|m| err(format!("value {i}: {m}")))
                    })
                    .collect::<Result<_, _>>()
                    .map(Values::I)
            };
        }
        let data: Vec<u8> = match a.format {
            "binary" => {
                let bytes = base64_decode(&self.bytes[a.content.0..a.content.1], None).map_err(err)?;
                self.split_header(&bytes).map_err(err)?.to_vec()
            }
            "appended" => {
                let (start, enc, _) = self
                    .appended
                    .ok_or_else(|| err("format=\"appended\" but the file has no AppendedData".into()))?;
                let off = a
                    .offset
                    .ok_or_else(|| err("format=\"appended\" without offset".into()))?;
                let at = start
                    .checked_add(off)
                    .filter(|&p| p <= self.bytes.len())
                    .ok_or_else(|| err(format!("offset {off} is beyond the end of the file")))?;
                match enc {
                    "raw" => self.split_header(&self.bytes[at..]).map_err(err)?.to_vec(),
                    "base64" => {
                        let h = base64_decode(&self.bytes[at..], Some(self.header_len())).map_err(err)?;
                        if h.len() < self.header_len() {
                            return Err(err("truncated size header".into()));
                        }
                        let n = self.read_header(&h);
                        let all = base64_decode(&self.bytes[at..], Some(self.header_len() + n)).map_err(err)?;
                        self.split_header(&all).map_err(err)?.to_vec()
                    }
                    e => return Err(err(format!("AppendedData encoding \"{e}\" (expected raw or base64)"))),
                }
            }
            f => return Err(err(format!("format=\"{f}\" (expected ascii, binary or appended)"))),
        };
        if !data.len().is_multiple_of(size) {
            return Err(err(format!("{} bytes is not a whole number of {}", data.len(), a.ty)));
        }
        let word = |c: &[u8]| -> [u8; 8] {
            let mut w = [0u8; 8];
            if self.big_endian {
                w[8 - size..].copy_from_slice(c);
            } else {
                w[..size].copy_from_slice(c);
            }
            w
        };
        let num = |w: [u8; 8]| {
            if self.big_endian {
                u64::from_be_bytes(w)
            } else {
                u64::from_le_bytes(w)
            }
        };
        let chunks = data.chunks_exact(size);
        if float {
            Ok(Values::F(
                chunks
                    .map(|c| {
                        let bits = num(word(c));
                        if size == 4 {
                            f32::from_bits(bits as u32) as f64
                        } else {
                            f64::from_bits(bits)
                        }
                    })
                    .collect(),
            ))
        } else {
            let signed = a.ty.starts_with("Int");
            chunks
                .enumerate()
                .map(|(i, c)| {
                    let u = num(word(c));
                    let v = if signed {
                        let shift = 64 - 8 * size as u32;
                        ((u << shift) as i64) >> shift
                    } else if u > i64::MAX as u64 {
                        return Err(err(format!("value {i} = {u} is too large")));
                    } else {
                        u as i64
                    };
                    Ok(v)
                })
                .collect::<Result<_, _>>()
                .map(Values::I)
        }
    }

    /// The data after the size header, checked against the header.
    fn split_header<'b>(&self, b: &'b [u8]) -> Result<&'b [u8], String> {
        let h = self.header_len();
        if b.len() < h {
            return Err("truncated size header".into());
        }
        let n = self.read_header(b);
        if b.len() - h < n {
            return Err(format!("the header announces {n} bytes, only {} follow", b.len() - h));
        }
        Ok(&b[h..h + n])
    }
}

fn int_in_range(ty: &str, v: i64) -> Result<i64, String> {
    let (lo, hi): (i64, i64) = match ty {
        "Int8" => (i8::MIN as i64, i8::MAX as i64),
        "UInt8" => (0, u8::MAX as i64),
        "Int16" => (i16::MIN as i64, i16::MAX as i64),
        "UInt16" => (0, u16::MAX as i64),
        "Int32" => (i32::MIN as i64, i32::MAX as i64),
        "UInt32" => (0, u32::MAX as i64),
        "UInt64" => (0, i64::MAX),
        _ => (i64::MIN, i64::MAX),
    };
    if v < lo || v > hi {
        Err(format!("{v} is out of range for {ty}"))
    } else {
        Ok(v)
    }
}

// ----- writers ----------------------------------------------------------------------

/// A float as the shortest text that reads back to the same bits.
fn fmt_num(x: f64) -> String {
    if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// OBJ text: `v` lines (exact round trip) and `f` lines (1-based).
pub fn write_obj(mesh: &Mesh) -> String {
    let mut s = format!(
        "# {} vertices, {} triangles\n",
        mesh.positions.len(),
        mesh.triangles.len()
    );
    for p in &mesh.positions {
        s.push_str(&format!("v {} {} {}\n", fmt_num(p[0]), fmt_num(p[1]), fmt_num(p[2])));
    }
    for t in &mesh.triangles {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s
}

fn unit_normal(p: [[f64; 3]; 3]) -> [f64; 3] {
    let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let l = norm(n);
    if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] }
}

/// ASCII STL with full `f64` precision (exact round trip).
pub fn write_stl_ascii(mesh: &Mesh, name: &str) -> String {
    let mut s = format!("solid {name}\n");
    for t in 0..mesh.triangles.len() {
        let p = mesh.triangle(t);
        let n = unit_normal(p);
        s.push_str(&format!(
            "  facet normal {} {} {}\n    outer loop\n",
            fmt_num(n[0]),
            fmt_num(n[1]),
            fmt_num(n[2])
        ));
        for v in p {
            s.push_str(&format!(
                "      vertex {} {} {}\n",
                fmt_num(v[0]),
                fmt_num(v[1]),
                fmt_num(v[2])
            ));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str(&format!("endsolid {name}\n"));
    s
}

/// Binary STL (coordinates rounded to `f32`). The 80-byte header is
/// `header` (truncated or padded with spaces).
pub fn write_stl_binary(mesh: &Mesh, header: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * mesh.triangles.len());
    let mut h = [b' '; 80];
    for (d, &b) in h.iter_mut().zip(header.as_bytes()) {
        *d = b;
    }
    out.extend_from_slice(&h);
    out.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for t in 0..mesh.triangles.len() {
        let p = mesh.triangle(t);
        for x in unit_normal(p).iter().chain(p.iter().flatten()) {
            out.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

#[cfg(test)]
#[path = "import_tests.rs"]
mod tests;
