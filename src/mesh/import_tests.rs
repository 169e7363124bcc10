//! Tests of the importer: every format, every refusal (with the element
//! named in the message), welding, and write → read round trips.

use super::*;
use crate::mesh::shells;

fn opts() -> ImportOptions {
    ImportOptions::default()
}

fn obj(s: &str) -> Result<Imported, ImportError> {
    parse_obj(s.as_bytes(), &opts())
}

/// The error and its message; panics if the import succeeded.
fn fails(r: Result<Imported, ImportError>) -> (ImportError, String) {
    match r {
        Ok(i) => panic!("expected an error, got {}", i.report),
        Err(e) => {
            let m = e.to_string();
            println!("{m}");
            (e, m)
        }
    }
}

fn has(m: &str, parts: &[&str]) {
    for p in parts {
        assert!(m.contains(p), "message {m:?} lacks {p:?}");
    }
}

/// A tetrahedron with outward normals.
fn tetra() -> Mesh {
    Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

const TETRA_V: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

// ----- OBJ ------------------------------------------------------------------

#[test]
fn obj_reads_every_corner_form_and_ignores_attributes() {
    let src = "# a tetrahedron\nmtllib x.mtl\no tet\nv 0 0 0\nv 1 0 0 1.0\nv 0 1 0 0.5 0.5 0.5\nv 0 0 \\\n 1\n\
               vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\ng side\ns off\nusemtl red\n\
               f 1 3 2   # plain\nf 1/1 2/2 4/3\nf 1/1/1 4/2/1 3/3/1\nf -3//1 -2//1 -1//1\n";
    let i = obj(src).unwrap();
    assert_eq!(i.mesh, tetra());
    let r = &i.report;
    assert_eq!((r.vertices, r.triangles, r.edges), (4, 4, 6));
    assert!(r.closed && r.boundary_edges == 0 && r.boundary_loops == 0 && r.components == 1);
    assert_eq!(r.euler_characteristic, 2);
    assert!((r.signed_volume.unwrap() - 1.0 / 6.0).abs() < 1e-15);
    assert!((r.mean_edge_length - (3.0 + 3.0 * 2f64.sqrt()) / 6.0).abs() < 1e-15);
    assert_eq!(i.source_vertex, vec![0, 1, 2, 3]);
    println!("{r}");
}

#[test]
fn obj_forward_references_and_open_sheet_report() {
    // Faces before vertices; a unit square of two triangles.
    let i = obj("f 1 2 3\nf 1 3 4\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n").unwrap();
    let r = i.report;
    assert!(!r.closed);
    assert_eq!(
        (r.boundary_edges, r.boundary_loops, r.edges, r.euler_characteristic),
        (4, 1, 5, 1)
    );
    assert!((r.area - 1.0).abs() < 1e-15 && r.signed_volume.is_none());
}

#[test]
fn obj_polygons_are_refused_or_fanned() {
    let src = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nf 1 2 3 5 4\n";
    let (e, m) = fails(obj(src));
    assert!(matches!(e, ImportError::Polygon { corners: 5, .. }));
    has(&m, &["face 0", "line 6", "5 corners"]);
    let fan = ImportOptions {
        polygons: PolygonPolicy::Fan,
        ..opts()
    };
    let i = parse_obj(src.as_bytes(), &fan).unwrap();
    assert_eq!(i.mesh.triangles, vec![[0, 1, 2], [0, 2, 4], [0, 4, 3]]);
    assert_eq!(i.report.polygons_triangulated, 1);
    assert!((i.report.area - 1.25).abs() < 1e-15);
}

#[test]
fn obj_syntax_and_range_errors_name_the_line() {
    let cases: &[(&str, &[&str])] = &[
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            &["line 4", "index 9", "3 vertices"],
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
            &["line 4", "index -4", "3 vertices"],
        ),
        ("v 0 0 0\nf -1 1 2\nv 1 0 0\nv 0 1 0\n", &["line 2"]), // -2 relative, only 1 so far: fine; -1 ok
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", &["line 4", "index 0"]),
        ("v 0 0 0\nv 1 x 0\n", &["line 2", "'x'"]),
        ("v 0 0\n", &["line 1", "3 coordinates"]),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", &["line 3", "at least 3"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n", &["line 4", "'1/2/3/4'"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", &["line 4", "'1/'"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf a 2 3\n", &["line 4", "'a'"]),
        ("v 0 0 0\nv 1 0 0\nl 1 2\n", &["line 3", "'l'"]),
        ("v 0 0 0\nfoo 1\n", &["line 2", "unknown statement 'foo'"]),
        ("v 0 0 0 2\n", &["line 1", "w = 2"]),
        ("v 0 0 0\n", &["no triangles"]),
    ];
    for (i, (src, parts)) in cases.iter().enumerate() {
        if i == 2 {
            // -1 refers to vertex 1 (the only one), 1 and 2 are later: a repeated vertex.
            let (e, m) = fails(obj(src));
            assert!(matches!(e, ImportError::RepeatedVertex { .. }));
            has(&m, parts);
            continue;
        }
        let (_, m) = fails(obj(src));
        has(&m, parts);
    }
}

#[test]
fn obj_non_finite_coordinates_are_refused() {
    for (v, name) in [("nan", "x = NaN"), ("inf", "x = inf"), ("-infinity", "x = -inf")] {
        let src = format!("v 0 0 0\nv {v} 0 0\nv 0 1 0\nf 1 2 3\n");
        let (e, m) = fails(obj(&src));
        assert!(matches!(
            e,
            ImportError::NonFinite {
                vertex: 1,
                coordinate: 0,
                ..
            }
        ));
        has(&m, &["vertex 1", "line 2", name]);
    }
    // Also an unreferenced one: checked before dropping.
    let (_, m) = fails(obj(&format!(
        "{TETRA_V}v 0 1e400 0\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )));
    has(&m, &["vertex 4", "line 5", "y = inf"]);
}

#[test]
fn degenerate_triangles_are_refused() {
    let (e, m) = fails(obj(&format!("{TETRA_V}f 1 3 2\nf 1 2 2\n")));
    assert!(matches!(
        e,
        ImportError::RepeatedVertex {
            triangle: 1,
            vertices: [0, 1, 1],
            ..
        }
    ));
    has(&m, &["triangle 1", "face 1", "line 6", "[0, 1, 1]"]);
    // Collinear: zero area.
    let (e, m) = fails(obj("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\n"));
    assert!(matches!(e, ImportError::ZeroArea { triangle: 1, area, .. } if area == 0.0));
    has(&m, &["triangle 1", "line 6", "[0, 1, 2]", "area 0e0"]);
    // Near zero relative to the mean edge length²: a sliver of height 1e-9.
    let (e, m) = fails(obj("v 0 0 0\nv 1 0 0\nv 0.5 1e-9 0\nv 0 -1 0\nf 1 4 2\nf 1 2 3\n"));
    assert!(matches!(e, ImportError::ZeroArea { triangle: 1, .. }));
    has(&m, &["triangle 1", "line 6"]);
    // The same sliver passes with a lower threshold; a fatter one passes.
    let lax = ImportOptions {
        min_area_ratio: 1e-12,
        ..opts()
    };
    assert!(parse_obj(b"v 0 0 0\nv 1 0 0\nv 0.5 1e-9 0\nv 0 -1 0\nf 1 4 2\nf 1 2 3\n", &lax).is_ok());
    assert!(obj("v 0 0 0\nv 1 0 0\nv 0.5 1e-7 0\nv 0 -1 0\nf 1 4 2\nf 1 2 3\n").is_ok());
}

#[test]
fn duplicate_triangles_are_refused_in_either_orientation() {
    for second in ["f 2 3 1", "f 3 2 1"] {
        let (e, m) = fails(obj(&format!("{TETRA_V}f 1 2 4\nf 1 2 3\n{second}\n")));
        assert!(matches!(
            e,
            ImportError::DuplicateTriangle {
                first: (1, _),
                second: (2, _),
                ..
            }
        ));
        has(
            &m,
            &["triangles 1 (face 1, line 6) and 2 (face 2, line 7)", "[0, 1, 2]"],
        );
    }
}

#[test]
fn non_manifold_edges_are_refused() {
    // Three triangles on the edge (0, 1).
    let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
    let (e, m) = fails(obj(src));
    assert!(matches!(&e, ImportError::NonManifoldEdge { edge: [0, 1], triangles } if triangles.len() == 3));
    has(
        &m,
        &[
            "edge (0, 1)",
            "3 triangles",
            "0 (face 0, line 6)",
            "1 (face 1, line 7)",
            "2 (face 2, line 8)",
        ],
    );
}

#[test]
fn inconsistent_orientation_is_refused() {
    let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n";
    let (e, m) = fails(obj(src));
    assert!(matches!(e, ImportError::InconsistentOrientation { edge: [1, 2], .. }));
    has(
        &m,
        &["edge 1 → 2", "triangles 0 (face 0, line 5) and 1 (face 1, line 6)"],
    );
    // A Möbius strip cannot be oriented at all.
    let n = 8;
    let mut s = String::new();
    for i in 0..n {
        let t = std::f64::consts::PI * 2.0 * i as f64 / n as f64;
        for w in [-0.3, 0.3] {
            let (r, z) = (1.0 + w * (t / 2.0).cos(), w * (t / 2.0).sin());
            s += &format!("v {} {} {}\n", r * t.cos(), r * t.sin(), z);
        }
    }
    for i in 0..n {
        let (a, b) = (2 * i + 1, 2 * i + 2);
        let (c, d) = if i + 1 < n { (2 * i + 3, 2 * i + 4) } else { (2, 1) }; // the twist
        s += &format!("f {a} {c} {b}\nf {b} {c} {d}\n");
    }
    let (e, _) = fails(obj(&s));
    assert!(matches!(e, ImportError::InconsistentOrientation { .. }));
}

#[test]
fn non_manifold_vertices_are_refused() {
    // A bow tie: two triangles meeting only at vertex 0.
    let src = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 1 2 3\nf 1 4 5\n";
    let (e, m) = fails(obj(src));
    assert!(matches!(e, ImportError::NonManifoldVertex { vertex: 0, fans: 2, .. }));
    has(&m, &["vertex 0 (line 1)", "2 separate fans"]);
    // Two closed tetrahedra sharing one vertex: each fan is a full disk.
    let mut s = String::from(TETRA_V);
    s += "v -1 0 0\nv 0 -1 0\nv 0 0 -1\n";
    s += "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    s += "f 1 5 6\nf 1 6 7\nf 1 7 5\nf 5 7 6\n";
    let (e, m) = fails(obj(&s));
    assert!(matches!(e, ImportError::NonManifoldVertex { vertex: 0, fans: 2, .. }));
    has(&m, &["vertex 0", "line 1"]);
    // A disk fan and a half-disk fan around an interior vertex are fine.
    let hex: String = (0..6)
        .map(|k| {
            let t = std::f64::consts::PI / 3.0 * k as f64;
            format!("v {} {} 0\n", t.cos(), t.sin())
        })
        .collect();
    let disk = format!("v 0 0 0\n{hex}f 1 2 3\nf 1 3 4\nf 1 4 5\nf 1 5 6\nf 1 6 7\nf 1 7 2\n");
    assert!(obj(&disk).unwrap().report.boundary_loops == 1);
    let half = format!("v 0 0 0\n{hex}f 1 2 3\nf 1 3 4\nf 1 4 5\n");
    assert!(obj(&half).is_ok());
}

#[test]
fn unreferenced_vertices_are_dropped_or_refused() {
    let src = format!("v 9 9 9\n{TETRA_V}v 8 8 8\nf 2 4 3\nf 2 3 5\nf 2 5 4\nf 3 4 5\n");
    let i = obj(&src).unwrap();
    assert_eq!(i.mesh, tetra());
    assert_eq!(i.report.dropped_vertices, 2);
    assert_eq!(i.source_vertex, vec![1, 2, 3, 4]);
    let strict = ImportOptions {
        unreferenced: UnreferencedPolicy::Refuse,
        ..opts()
    };
    let (e, m) = fails(parse_obj(src.as_bytes(), &strict));
    assert!(matches!(e, ImportError::UnreferencedVertex { vertex: 0, .. }));
    has(&m, &["vertex 0 (line 1)", "not used"]);
}

#[test]
fn components_are_counted() {
    let mut s = String::from(TETRA_V);
    s += "v 5 0 0\nv 6 0 0\nv 5 1 0\n";
    s += "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 5 6 7\n";
    let r = obj(&s).unwrap().report;
    assert_eq!((r.components, r.boundary_loops, r.boundary_edges), (2, 1, 3));
    assert!(!r.closed);
    assert_eq!(r.euler_characteristic, 3);
}

#[test]
fn obj_round_trip_is_exact() {
    let can = shells::closed_can(1.0, 0.7, 0.1).unwrap().mesh;
    let mut m = can.clone();
    // Coordinates using all 53 bits survive the text round trip.
    for (i, p) in m.positions.iter_mut().enumerate() {
        p[0] += 1e-3 * (i as f64 * 0.618).sin();
        p[1] *= 1.0 + 1e-3 / 3.0;
    }
    let text = write_obj(&m);
    let i = parse_obj(text.as_bytes(), &opts()).unwrap();
    assert_eq!(i.mesh, m);
    assert!(i.report.closed && i.report.euler_characteristic == 2);
    let i = parse_obj(write_obj(&can).as_bytes(), &opts()).unwrap();
    assert_eq!(i.mesh, can);
}

// ----- STL ------------------------------------------------------------------

/// Map each vertex of `b` to the vertex of `a` at the same position and
/// compare triangles: identical topology up to renumbering.
fn same_topology(a: &Mesh, b: &Mesh) {
    assert_eq!(a.positions.len(), b.positions.len());
    let index: HashMap<[u64; 3], u32> = a
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (p.map(|x| x.to_bits()), i as u32))
        .collect();
    let map: Vec<u32> = b.positions.iter().map(|p| index[&p.map(|x| x.to_bits())]).collect();
    let mapped: Vec<[u32; 3]> = b.triangles.iter().map(|t| t.map(|v| map[v as usize])).collect();
    assert_eq!(mapped, a.triangles);
}

#[test]
fn stl_ascii_round_trip_welds_to_the_same_topology() {
    let m = shells::closed_box([1.0, 0.6, 0.3], 0.1).unwrap().mesh;
    let text = write_stl_ascii(&m, "box");
    let i = parse_stl(text.as_bytes(), &opts()).unwrap();
    same_topology(&m, &i.mesh);
    assert_eq!(i.report.welded_corners, 3 * m.triangles.len() - m.positions.len());
    assert!(i.report.closed && i.report.components == 1 && i.report.euler_characteristic == 2);
    // Exact welding gives the same result on identical corners.
    let exact = ImportOptions {
        weld_tolerance: 0.0,
        ..opts()
    };
    same_topology(&m, &parse_stl(text.as_bytes(), &exact).unwrap().mesh);
}

#[test]
fn stl_binary_round_trip_including_a_header_that_starts_with_solid() {
    let mut m = shells::closed_can(1.0, 1.0, 0.15).unwrap().mesh;
    // Binary STL stores f32: compare against the rounded mesh.
    for p in &mut m.positions {
        *p = p.map(|x| x as f32 as f64);
    }
    for header in ["solid trap: this is binary", "binary"] {
        let bytes = write_stl_binary(&m, header);
        assert_eq!(bytes.len(), 84 + 50 * m.triangles.len());
        let i = parse_stl(&bytes, &opts()).unwrap();
        same_topology(&m, &i.mesh);
        assert!(i.report.closed && i.report.euler_characteristic == 2);
    }
}

#[test]
fn stl_weld_uses_the_tolerance() {
    // One facet's corner is off by 1e-9: welded by default, not exactly.
    let m = tetra();
    let text = write_stl_ascii(&m, "t");
    let moved = text.replacen("vertex 0 0 1\n", "vertex 0 0 1.000000001\n", 1);
    assert_ne!(moved, text);
    let i = parse_stl(moved.as_bytes(), &opts()).unwrap();
    assert_eq!(i.mesh.positions.len(), 4);
    assert!(i.report.closed);
    assert_eq!(i.report.welded_corners, 8);
    let exact = ImportOptions {
        weld_tolerance: 0.0,
        ..opts()
    };
    let i = parse_stl(moved.as_bytes(), &exact).unwrap();
    assert_eq!(i.mesh.positions.len(), 5);
    assert!(!i.report.closed && i.report.boundary_edges == 4);
    // −0.0 and 0.0 weld exactly.
    let signed = text.replacen("vertex 0 0 0\n", "vertex -0 0 -0\n", 1);
    assert_eq!(parse_stl(signed.as_bytes(), &exact).unwrap().mesh.positions.len(), 4);
    // A tolerance larger than the triangles collapses them.
    let huge = ImportOptions {
        weld_tolerance: 0.9,
        ..opts()
    };
    let (e, m) = fails(parse_stl(text.as_bytes(), &huge));
    assert!(matches!(e, ImportError::RepeatedVertex { .. }));
    has(&m, &["triangle 0 (facet 0, line 2)", "after welding"]);
}

#[test]
fn stl_errors_name_the_facet_and_line() {
    let good = write_stl_ascii(&tetra(), "t");
    let cases: Vec<(String, &[&str])> = vec![
        (
            good.replacen("endsolid t\n", "", 1),
            &["end of file", "'facet' or 'endsolid'"],
        ),
        (
            good.replacen("      vertex 1 0 0\n", "", 1),
            &["line 2", "facet 0 has 2 vertices"],
        ),
        (good.replacen("vertex 1 0 0", "vertex 1 0", 1), &["line 7", "'endloop'"]),
        (
            good.replacen("vertex 1 0 0", "vertex 1 zero 0", 1),
            &["line 6", "'zero'"],
        ),
        (
            good.replacen("outer loop", "outer lop", 1),
            &["line 3", "expected 'loop'"],
        ),
        (
            good.replacen("  endfacet", "  endfacit", 1),
            &["line 8", "expected 'endfacet'"],
        ),
        ("solid x\nendsolid x\n".to_string(), &["no triangles"]),
        ("hello".to_string(), &["does not begin with 'solid'", "too short"]),
    ];
    for (src, parts) in &cases {
        let (_, m) = fails(parse_stl(src.as_bytes(), &opts()));
        has(&m, parts);
    }
    let (e, m) = fails(parse_stl(
        good.replacen("vertex 1 0 0", "vertex 1 nan 0", 1).as_bytes(),
        &opts(),
    ));
    assert!(matches!(e, ImportError::NonFinite { coordinate: 1, .. }));
    has(&m, &["facet 0, line 6", "y = NaN"]);
    // A quadrilateral facet: refused, or fanned.
    let quad = "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\n\
                endloop\nendfacet\nendsolid q\n";
    let (_, m) = fails(parse_stl(quad.as_bytes(), &opts()));
    has(&m, &["facet 0", "line 2", "4 corners"]);
    let fan = ImportOptions {
        polygons: PolygonPolicy::Fan,
        ..opts()
    };
    assert_eq!(parse_stl(quad.as_bytes(), &fan).unwrap().mesh.triangles.len(), 2);
    // Duplicate facets are named by facet and line.
    let dup = good.replacen(
        "endsolid t",
        &good[good.find("  facet").unwrap()..good.find("  facet normal 0 -1").unwrap()],
        1,
    ) + "endsolid t\n";
    let (e, m) = fails(parse_stl(dup.as_bytes(), &opts()));
    assert!(matches!(e, ImportError::DuplicateTriangle { .. }));
    has(&m, &["triangles 0 (facet 0, line 2) and 4 (facet 4, line 30)"]);
}

#[test]
fn stl_binary_errors() {
    let bytes = write_stl_binary(&tetra(), "x");
    // Truncated: neither binary nor ASCII.
    let (_, m) = fails(parse_stl(&bytes[..bytes.len() - 3], &opts()));
    has(
        &m,
        &["not ASCII STL", "declares 4 facets", "needs 284 bytes", "has 281"],
    );
    // Truncated with a header that starts with "solid": the ASCII attempt
    // fails and the message says why binary did not fit.
    let solid = write_stl_binary(&tetra(), "solid x");
    let (_, m) = fails(parse_stl(&solid[..solid.len() - 1], &opts()));
    has(&m, &["not valid text", "declares 4 facets"]);
    // NaN in a binary facet: named by facet and byte offset.
    let mut nan = bytes.clone();
    let off = 84 + 50 * 2 + 12 + 12 + 4; // facet 2, vertex 1, y
    nan[off..off + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let (e, m) = fails(parse_stl(&nan, &opts()));
    assert!(matches!(
        e,
        ImportError::NonFinite {
            vertex: 7,
            coordinate: 1,
            ..
        }
    ));
    has(&m, &["facet 2, byte 208", "y = NaN"]);
    // Zero facets.
    let mut empty = bytes[..84].to_vec();
    empty[80..84].copy_from_slice(&0u32.to_le_bytes());
    has(&fails(parse_stl(&empty, &opts())).1, &["no triangles"]);
}

// ----- legacy VTK ---------------------------------------------------------------

const VTK_POINTS: &str = "POINTS 4 double\n0 0 0 1 0 0\n0 1 0\n0 0 1\n";

fn vtk(s: &str) -> Result<Imported, ImportError> {
    parse_vtk(s.as_bytes(), &opts())
}

#[test]
fn vtk_polydata_classic_and_5_1_layouts() {
    let classic = format!(
        "# vtk DataFile Version 3.0\ntetra\nASCII\nDATASET POLYDATA\n{VTK_POINTS}\
         POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\nPOINT_DATA 4\nSCALARS s double 1\n\
         LOOKUP_TABLE default\n1 2 3 4\n"
    );
    assert_eq!(vtk(&classic).unwrap().mesh, tetra());
    let v51 = format!(
        "# vtk DataFile Version 5.1\ntetra\nASCII\nDATASET POLYDATA\nFIELD FieldData 1\nTIME 1 1 double\n0.5\n\
         {VTK_POINTS}METADATA\nINFORMATION 0\n\n\
         POLYGONS 5 12\nOFFSETS vtktypeint64\n0 3 6 9 12\nCONNECTIVITY vtktypeint64\n0 2 1 0 1 3\n0 3 2 1 2 3\n\
         VERTICES 1 0\nOFFSETS vtktypeint64\n0\nCONNECTIVITY vtktypeint64\n\nCELL_DATA 4\n"
    );
    assert_eq!(vtk(&v51).unwrap().mesh, tetra());
}

#[test]
fn vtk_unstructured_grid_with_cell_types() {
    let ug = format!(
        "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n{VTK_POINTS}\
         CELLS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\nCELL_TYPES 4\n5\n5\n5\n5\n"
    );
    let i = vtk(&ug).unwrap();
    assert_eq!(i.mesh, tetra());
    assert!(i.report.closed);
    // A tetrahedron cell: refused, naming cell and line.
    let (e, m) = fails(vtk(&ug.replace("CELL_TYPES 4\n5\n5\n5\n5", "CELL_TYPES 4\n5\n5\n10\n5")));
    assert!(matches!(e, ImportError::Unsupported { .. }));
    has(&m, &["cell 2", "cell type 10"]);
    // A quad cell: polygon policy.
    let quad = "# vtk DataFile Version 4.2\nq\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 1 1 0 0 1 0\n\
                CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n9\n";
    has(&fails(vtk(quad)).1, &["cell 0", "line 8", "4 corners"]);
    let fan = ImportOptions {
        polygons: PolygonPolicy::Fan,
        ..opts()
    };
    assert_eq!(
        parse_vtk(quad.as_bytes(), &fan).unwrap().mesh.triangles,
        vec![[0, 1, 2], [0, 2, 3]]
    );
}

#[test]
fn vtk_errors_name_the_line() {
    let head = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
    let tets = "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let cases: Vec<(String, &[&str])> = vec![
        (
            format!("{head}{VTK_POINTS}POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 7\n3 1 2 3\n"),
            &["cell 2", "line 12", "index 7", "4 vertices"],
        ),
        (
            format!("{head}{VTK_POINTS}POLYGONS 4 15\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"),
            &["line 9", "size 15", "take 16"],
        ),
        (
            format!("{head}POINTS 4 double\n0 0 0 1 0 0\n0 1 0\n0 0 nan\n{tets}"),
            &["vertex 3", "point 3, line 8", "z = NaN"],
        ),
        (
            format!("{head}POINTS 4 double\n0 0 0 1 0 0\n0 1 0\n0 0 x\n{tets}"),
            &["line 8", "'x'"],
        ),
        (
            format!("{head}POINTS 4 double\n0 0 0 1 0 0\n0 1 0\n"),
            &["end of file", "coordinates of POINTS"],
        ),
        (
            format!("{head}{VTK_POINTS}LINES 1 3\n2 0 1\n{tets}"),
            &["line 9", "LINES"],
        ),
        (format!("{head}{VTK_POINTS}BOGUS 1\n"), &["line 9", "'BOGUS'"]),
        (format!("{head}{VTK_POINTS}"), &["no triangles"]),
        (head.replace("ASCII", "BINARY"), &["line 3", "BINARY"]),
        (
            head.replace("POLYDATA", "STRUCTURED_POINTS"),
            &["line 4", "STRUCTURED_POINTS"],
        ),
        ("hello\n".to_string(), &["line 1", "# vtk DataFile Version"]),
        (
            format!("{head}{VTK_POINTS}POLYGONS 2 7\n3 0 1 2\n2 0 1\n"),
            &["cell 1", "2 points"],
        ),
        (
            format!(
                "{head}{VTK_POINTS}POLYGONS 3 6\nOFFSETS vtktypeint64\n0 3 2\nCONNECTIVITY vtktypeint64\n0 1 2 0 1 3\n"
            ),
            &["line 11", "offset 2"],
        ),
    ];
    for (src, parts) in &cases {
        let (_, m) = fails(vtk(src));
        has(&m, parts);
    }
}

// ----- VTU --------------------------------------------------------------------

/// Standard base64 (RFC 4648), as crumple's `output::base64`.
fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = ((b[0] as u32) << 16) | ((b[1] as u32) << 8) | b[2] as u32;
        out.push(T[(n >> 18) as usize & 63] as char);
        out.push(T[(n >> 12) as usize & 63] as char);
        out.push(if c.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if c.len() > 2 { T[n as usize & 63] as char } else { '=' });
    }
    out
}

/// A .vtu exactly as crumple's `output::vtk::vtu` writes it (UInt64 header,
/// Float64 points and fields, Int64 connectivity and offsets, UInt8 types,
/// one base64 block per array).
fn crumple_vtu(points: &[[f64; 3]], triangles: &[[u32; 3]], scalar: &[f64], vector: &[[f64; 3]]) -> String {
    use std::fmt::Write;
    fn data_array(out: &mut String, name: &str, ty: &str, comps: usize, bytes: &[u8]) {
        let mut payload = Vec::with_capacity(bytes.len() + 8);
        payload.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        payload.extend_from_slice(bytes);
        let _ = writeln!(
            out,
            "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"binary\">{}</DataArray>",
            base64(&payload)
        );
    }
    let f64_bytes = |v: &mut dyn Iterator<Item = f64>| -> Vec<u8> { v.flat_map(|x| x.to_le_bytes()).collect() };
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        triangles.len()
    );
    s.push_str("<PointData>\n");
    data_array(&mut s, "energy", "Float64", 1, &f64_bytes(&mut scalar.iter().copied()));
    data_array(
        &mut s,
        "velocity",
        "Float64",
        3,
        &f64_bytes(&mut vector.iter().flatten().copied()),
    );
    s.push_str("</PointData>\n<Points>\n");
    data_array(
        &mut s,
        "Points",
        "Float64",
        3,
        &f64_bytes(&mut points.iter().flatten().copied()),
    );
    s.push_str("</Points>\n<Cells>\n");
    let conn: Vec<u8> = triangles
        .iter()
        .flatten()
        .flat_map(|&i| (i as i64).to_le_bytes())
        .collect();
    data_array(&mut s, "connectivity", "Int64", 1, &conn);
    let offs: Vec<u8> = (1..=triangles.len())
        .flat_map(|i| (3 * i as i64).to_le_bytes())
        .collect();
    data_array(&mut s, "offsets", "Int64", 1, &offs);
    let types = vec![5u8; triangles.len()];
    data_array(&mut s, "types", "UInt8", 1, &types);
    s.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

#[test]
fn vtu_round_trip_of_crumples_format_is_bit_exact() {
    let mut m = shells::closed_box([1.0, 0.8, 0.5], 0.07).unwrap().mesh;
    // Perturb so the coordinates use all 53 bits.
    for (i, p) in m.positions.iter_mut().enumerate() {
        p[0] += 1e-3 * (i as f64 * 0.61803).sin();
    }
    let scalar: Vec<f64> = (0..m.positions.len()).map(|i| i as f64).collect();
    let vector = vec![[1.0, 2.0, 3.0]; m.positions.len()];
    let text = crumple_vtu(&m.positions, &m.triangles, &scalar, &vector);
    let i = parse_vtu(text.as_bytes(), &opts()).unwrap();
    assert_eq!(i.mesh.triangles, m.triangles);
    assert!(
        i.mesh
            .positions
            .iter()
            .zip(&m.positions)
            .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits))
    );
    assert!(i.report.closed && i.report.euler_characteristic == 2);
    // Also through the file-reading entry point.
    let dir = std::env::temp_dir().join(format!("mesh-import-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("snap.VTU");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(read_path(&path, &opts()).unwrap().mesh, i.mesh);
    std::fs::remove_dir_all(&dir).unwrap();
    let (e, m) = fails(read_path(Path::new("/nonexistent/x.vtu"), &opts()));
    assert!(matches!(e, ImportError::Io { .. }));
    has(&m, &["/nonexistent/x.vtu"]);
    has(
        &fails(read_path(Path::new("x.ply"), &opts())).1,
        &["x.ply", "unknown mesh format"],
    );
}

fn tetra_vtu(points: &str, conn: &str, offsets: &str, types: &str, extra_attrs: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<!-- comment <with> markup -->\n\
         <VTKFile type=\"UnstructuredGrid\" version=\"0.1\" {extra_attrs}>\n<UnstructuredGrid>\n\
         <Piece NumberOfPoints=\"4\" NumberOfCells=\"4\">\n<Points>\n{points}\n</Points>\n<Cells>\n\
         {conn}\n{offsets}\n{types}\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n"
    )
}

const ASCII_POINTS: &str =
    "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n0 0 0 1 0 0\n0 1 0 0 0 1\n</DataArray>";
const ASCII_CONN: &str =
    "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 2 1 0 1 3 0 3 2 1 2 3</DataArray>";
const ASCII_OFFS: &str = "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">3 6 9 12</DataArray>";
const ASCII_TYPES: &str = "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">5 5 5 5</DataArray>";

#[test]
fn vtu_ascii() {
    let text = tetra_vtu(ASCII_POINTS, ASCII_CONN, ASCII_OFFS, ASCII_TYPES, "");
    assert_eq!(parse_vtu(text.as_bytes(), &opts()).unwrap().mesh, tetra());
}

/// A binary DataArray with a UInt32 header, header and data base64-encoded
/// separately (as VTK does), or together.
fn b32_array(name: &str, ty: &str, comps: usize, data: &[u8], separate: bool) -> String {
    let header = (data.len() as u32).to_le_bytes();
    let enc = if separate {
        base64(&header) + &base64(data)
    } else {
        base64(&[&header[..], data].concat())
    };
    format!(
        "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"binary\">\n  {enc}\n</DataArray>"
    )
}

#[test]
fn vtu_binary_uint32_header_int32_float32() {
    let t = tetra();
    let pts: Vec<u8> = t
        .positions
        .iter()
        .flatten()
        .flat_map(|&x| (x as f32).to_le_bytes())
        .collect();
    let conn: Vec<u8> = t
        .triangles
        .iter()
        .flatten()
        .flat_map(|&i| (i as i32).to_le_bytes())
        .collect();
    let offs: Vec<u8> = [3i32, 6, 9, 12].iter().flat_map(|x| x.to_le_bytes()).collect();
    for separate in [false, true] {
        let text = tetra_vtu(
            &b32_array("Points", "Float32", 3, &pts, separate),
            &b32_array("connectivity", "Int32", 1, &conn, separate),
            &b32_array("offsets", "Int32", 1, &offs, separate),
            &b32_array("types", "UInt8", 1, &[5, 5, 5, 5], separate),
            "byte_order=\"LittleEndian\" header_type=\"UInt32\"",
        );
        assert_eq!(parse_vtu(text.as_bytes(), &opts()).unwrap().mesh, t);
    }
}

#[test]
fn vtu_appended_raw_and_base64() {
    let t = tetra();
    let pts: Vec<u8> = t.positions.iter().flatten().flat_map(|&x| x.to_le_bytes()).collect();
    let conn: Vec<u8> = t
        .triangles
        .iter()
        .flatten()
        .flat_map(|&i| (i as i64).to_le_bytes())
        .collect();
    let offs: Vec<u8> = [3i64, 6, 9, 12].iter().flat_map(|x| x.to_le_bytes()).collect();
    let arrays: [(&str, &str, usize, &[u8]); 4] = [
        ("Points", "Float64", 3, &pts),
        ("connectivity", "Int64", 1, &conn),
        ("offsets", "Int64", 1, &offs),
        ("types", "UInt8", 1, &[5, 5, 5, 5]),
    ];
    for base64_enc in [false, true] {
        let mut blob: Vec<u8> = Vec::new();
        let mut tags = Vec::new();
        for (name, ty, comps, data) in arrays {
            tags.push(format!(
                "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"appended\" offset=\"{}\"/>",
                blob.len()
            ));
            let mut chunk = (data.len() as u64).to_le_bytes().to_vec();
            chunk.extend_from_slice(data);
            if base64_enc {
                blob.extend_from_slice(base64(&chunk).as_bytes());
            } else {
                blob.extend_from_slice(&chunk);
            }
        }
        let mut file = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
             header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"4\" NumberOfCells=\"4\">\n\
             <Points>\n{}\n</Points>\n<Cells>\n{}\n{}\n{}\n</Cells>\n</Piece>\n</UnstructuredGrid>\n\
             <AppendedData encoding=\"{}\">\n   _",
            tags[0],
            tags[1],
            tags[2],
            tags[3],
            if base64_enc { "base64" } else { "raw" }
        )
        .into_bytes();
        file.extend_from_slice(&blob);
        file.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
        assert_eq!(parse_vtu(&file, &opts()).unwrap().mesh, t);
    }
}

#[test]
fn vtu_two_pieces_are_concatenated() {
    let piece = |x: f64| {
        format!(
            "<Piece NumberOfPoints=\"3\" NumberOfCells=\"1\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" \
             format=\"ascii\">{x} 0 0 {} 0 0 {x} 1 0</DataArray></Points><Cells>\
             <DataArray type=\"Int64\" Name=\"connectivity\">0 1 2</DataArray>\
             <DataArray type=\"Int64\" Name=\"offsets\">3</DataArray>\
             <DataArray type=\"UInt8\" Name=\"types\">5</DataArray></Cells></Piece>",
            x + 1.0
        )
    };
    let text = format!(
        "<VTKFile type='UnstructuredGrid'><UnstructuredGrid>{}{}</UnstructuredGrid></VTKFile>",
        piece(0.0),
        piece(5.0)
    );
    let i = parse_vtu(text.as_bytes(), &opts()).unwrap();
    assert_eq!(i.mesh.triangles, vec![[0, 1, 2], [3, 4, 5]]);
    assert_eq!(i.report.components, 2);
}

#[test]
fn vtu_errors_name_the_cell_and_line() {
    let ok = |p: &str, c: &str, o: &str, t: &str| tetra_vtu(p, c, o, t, "");
    let cases: Vec<(String, &[&str])> = vec![
        (
            ok(
                ASCII_POINTS,
                &ASCII_CONN.replace("1 2 3<", "1 2 4<"),
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["cell 3", "line 13", "index 4", "4 vertices"],
        ),
        (
            ok(
                ASCII_POINTS,
                ASCII_CONN,
                ASCII_OFFS,
                &ASCII_TYPES.replace("5 5 5 5", "5 5 10 5"),
            ),
            &["cell 2", "line 15", "cell type 10"],
        ),
        (
            ok(
                ASCII_POINTS,
                ASCII_CONN,
                ASCII_OFFS,
                &ASCII_TYPES.replace("5 5 5 5", "5 5 300 5"),
            ),
            &["line 15", "\"types\"", "300 is out of range for UInt8"],
        ),
        (
            ok(
                ASCII_POINTS,
                ASCII_CONN,
                &ASCII_OFFS.replace("3 6 9", "3 6 2"),
                ASCII_TYPES,
            ),
            &["line 14", "offset 2 of cell 2"],
        ),
        (
            ok(
                ASCII_POINTS,
                ASCII_CONN,
                &ASCII_OFFS.replace("3 6 9 12", "3 6 9"),
                ASCII_TYPES,
            ),
            &["line 14", "offsets has 3 values"],
        ),
        (
            ok(
                &ASCII_POINTS.replace("0 0 1\n", "0 0\n"),
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["line 7", "11 values", "12"],
        ),
        (
            ok(
                &ASCII_POINTS.replace("0 0 1\n", "0 0 nan\n"),
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["vertex 3 (point 3, line 7)", "z = NaN"],
        ),
        (
            ok(
                &ASCII_POINTS.replace("\"3\"", "\"2\""),
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["line 7", "NumberOfComponents=\"2\""],
        ),
        (
            ok(
                ASCII_POINTS,
                &ASCII_CONN.replace("Int32", "Float64"),
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["line 13", "\"connectivity\"", "integer type"],
        ),
        (
            ok(ASCII_POINTS, ASCII_CONN, ASCII_OFFS, ""),
            &["line 5", "Name=\"types\""],
        ),
        (
            tetra_vtu(
                ASCII_POINTS,
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
                "compressor=\"vtkZLibDataCompressor\"",
            ),
            &["line 3", "compressed"],
        ),
        (
            ok(
                &b32_array("Points", "Float64", 3, &[0u8; 96], false)
                    .replace("format=\"binary\">\n  ", "format=\"binary\">\n  *"),
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["line 7", "\"Points\"", "invalid base64 character '*'"],
        ),
        (
            ok(
                &b32_array("Points", "Float64", 3, &[0u8; 88], false),
                ASCII_CONN,
                ASCII_OFFS,
                ASCII_TYPES,
            ),
            &["line 7", "11 values"],
        ),
        (
            ok(
                ASCII_POINTS,
                ASCII_CONN,
                ASCII_OFFS,
                &ASCII_TYPES.replace("</DataArray>", ""),
            ),
            &["closing tag </Cells>"],
        ),
        (
            "<VTKFile type=\"PolyData\"></VTKFile>".to_string(),
            &["line 1", "PolyData"],
        ),
    ];
    for (src, parts) in &cases {
        let (_, m) = fails(parse_vtu(src.as_bytes(), &opts()));
        has(&m, parts);
    }
    // The header announces more bytes than there are.
    let mut arr = b32_array("Points", "Float64", 3, &[0u8; 96], false);
    let good_header = base64(&[&96u32.to_le_bytes()[..], &[0u8; 96][..]].concat());
    let bad_header = base64(&[&200u32.to_le_bytes()[..], &[0u8; 96][..]].concat());
    arr = arr.replace(&good_header, &bad_header);
    let (_, m) = fails(parse_vtu(
        ok(&arr, ASCII_CONN, ASCII_OFFS, ASCII_TYPES).as_bytes(),
        &opts(),
    ));
    has(&m, &["line 7", "announces 200 bytes, only 96 follow"]);
}

#[test]
fn numbers_are_written_to_read_back_exactly() {
    for x in [
        1.0 / 3.0,
        -1e-300,
        6.02e23,
        0.1,
        -0.0,
        1e-5,
        9.999e15,
        1e16,
        f64::MIN_POSITIVE,
        f64::MAX,
    ] {
        assert_eq!(fmt_num(x).parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x}");
    }
    assert_eq!(fmt_num(0.25), "0.25");
}

#[test]
fn validate_in_memory_meshes() {
    assert!(validate(&tetra()).unwrap().closed);
    let mut m = tetra();
    m.triangles[3] = [1, 2, 7];
    let (e, msg) = fails(validate_with(m, &opts()));
    assert!(matches!(
        e,
        ImportError::IndexOutOfRange {
            index: 7,
            vertices: 4,
            ..
        }
    ));
    has(&msg, &["index 7 (triangle 3)", "4 vertices"]);
    let mut m = tetra();
    m.positions.push([5.0, 5.0, 5.0]);
    let (_, msg) = fails(validate(&m).map(|r| Imported {
        mesh: Mesh::default(),
        report: r,
        source_vertex: vec![],
    }));
    has(&msg, &["vertex 4 is not used"]);
    let mut m = tetra();
    m.triangles[1].swap(0, 1);
    let msg = validate(&m).unwrap_err().to_string();
    has(&msg, &["inconsistent orientation", "triangles 0 and 1"]);
    has(&validate(&Mesh::default()).unwrap_err().to_string(), &["no triangles"]);
}
