//! VTK XML UnstructuredGrid snapshots (.vtu) and ParaView collections
//! (.pvd). Arrays are inline base64 binary (little-endian, UInt64 header),
//! which ParaView, VTK and meshio read, and which keeps every bit.

use super::base64;
use glam::DVec3;
use std::fmt::Write;

/// One per-node field of a snapshot.
pub enum Field<'a> {
    Scalar(&'a str, &'a [f64]),
    Vector(&'a str, &'a [DVec3]),
    /// Any number of components per node, row-major (e.g. quaternions, 4).
    Components(&'a str, usize, &'a [f64]),
}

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

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// Serialise a triangulated sheet with per-node fields as a .vtu document.
pub fn vtu(points: &[DVec3], triangles: &[[u32; 3]], fields: &[Field]) -> String {
    vtu_with_field_data(points, triangles, fields, &[])
}

/// [`vtu`] with dataset-level arrays (VTK `FieldData`, not tied to nodes or
/// cells): `(name, components, values)`, e.g. the beam model's per-beam
/// plastic rest state.
pub fn vtu_with_field_data(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    fields: &[Field],
    field_data: &[(&str, usize, &[f64])],
) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n");
    if !field_data.is_empty() {
        s.push_str("<FieldData>\n");
        for (name, comps, v) in field_data {
            let tuples = v.len() / comps.max(&1);
            let mut payload = Vec::with_capacity(8 * v.len() + 8);
            let bytes = f64_bytes(v.iter().copied());
            payload.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            payload.extend_from_slice(&bytes);
            let _ = writeln!(
                s,
                "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" NumberOfTuples=\"{tuples}\" format=\"binary\">{}</DataArray>",
                base64(&payload)
            );
        }
        s.push_str("</FieldData>\n");
    }
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        triangles.len()
    );
    s.push_str("<PointData>\n");
    for f in fields {
        match f {
            Field::Scalar(name, v) => data_array(&mut s, name, "Float64", 1, &f64_bytes(v.iter().copied())),
            Field::Vector(name, v) => data_array(
                &mut s,
                name,
                "Float64",
                3,
                &f64_bytes(v.iter().flat_map(|p| p.to_array())),
            ),
            Field::Components(name, comps, v) => {
                data_array(&mut s, name, "Float64", *comps, &f64_bytes(v.iter().copied()))
            }
        }
    }
    s.push_str("</PointData>\n<Points>\n");
    data_array(
        &mut s,
        "Points",
        "Float64",
        3,
        &f64_bytes(points.iter().flat_map(|p| p.to_array())),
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
    let types = vec![5u8; triangles.len()]; // VTK_TRIANGLE
    data_array(&mut s, "types", "UInt8", 1, &types);
    s.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// A .pvd collection listing (time, relative file) pairs.
pub fn pvd(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>");
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}
