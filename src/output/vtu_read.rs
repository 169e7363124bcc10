//! Reader for VTK XML UnstructuredGrid files of triangles (`.vtu`) and
//! ParaView collections (`.pvd`), enough for crumple's own snapshots and
//! for files that other tools write in the same layout.
//!
//! Supported: `format="binary"` (inline base64, header `UInt32` or
//! `UInt64`), `format="ascii"`, and `format="appended"` with
//! `<AppendedData encoding="base64">` or `encoding="raw"`; data types
//! `Float32/64`, `Int8/16/32/64`, `UInt8/16/32/64`; little- or big-endian.
//! Not supported (refused with a message): compressed arrays
//! (`compressor=`), several pieces, cells other than triangles.

use std::path::Path;

/// A triangle mesh with per-node arrays.
#[derive(Clone, Debug, Default)]
pub struct Vtu {
    /// Node positions.
    pub points: Vec<[f64; 3]>,
    /// Triangles (node indices).
    pub triangles: Vec<[u32; 3]>,
    /// Point-data arrays: name, number of components, values (row-major).
    pub point_data: Vec<(String, usize, Vec<f64>)>,
    /// Dataset-level arrays (`FieldData`): name, components, values.
    pub field_data: Vec<(String, usize, Vec<f64>)>,
}

impl Vtu {
    /// A one-component point array by name.
    pub fn scalar(&self, name: &str) -> Option<&[f64]> {
        self.point_data
            .iter()
            .find(|(n, c, _)| n == name && *c == 1)
            .map(|(_, _, v)| v.as_slice())
    }

    /// A point array of `comps` components by name (row-major).
    pub fn components(&self, name: &str, comps: usize) -> Option<&[f64]> {
        self.point_data
            .iter()
            .find(|(n, c, _)| n == name && *c == comps)
            .map(|(_, _, v)| v.as_slice())
    }

    /// A dataset-level (`FieldData`) array by name: components and values.
    pub fn field(&self, name: &str) -> Option<(usize, &[f64])> {
        self.field_data
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, c, v)| (*c, v.as_slice()))
    }

    /// A three-component point array by name.
    pub fn vector(&self, name: &str) -> Option<Vec<[f64; 3]>> {
        self.point_data
            .iter()
            .find(|(n, c, _)| n == name && *c == 3)
            .map(|(_, _, v)| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }
}

/// Reads a `.vtu` file; errors name the file and the problem.
pub fn read_vtu(path: &Path) -> Result<Vtu, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_vtu(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads a `.pvd` collection: `(timestep, file)` pairs in file order.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, String)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut out = Vec::new();
    for tag in tags(text.as_bytes()) {
        if tag.name == "DataSet" {
            let t = tag
                .attr("timestep")
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| format!("{}: DataSet without a numeric timestep", path.display()))?;
            let f = tag
                .attr("file")
                .ok_or_else(|| format!("{}: DataSet without a file", path.display()))?;
            out.push((t, f.to_string()));
        }
    }
    Ok(out)
}

/// One XML tag: name (without `/`), attributes, whether it closes, whether
/// it is self-closing, and the byte range of the text that follows it.
#[derive(Debug)]
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    closing: bool,
    self_closing: bool,
    text: (usize, usize),
}

impl Tag {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.as_str())
    }
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// Tags of an XML document (no CDATA; comments and `<?…?>` skipped).
fn tags(b: &[u8]) -> Vec<Tag> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(off) = b[i..].iter().position(|&c| c == b'<') {
        let start = i + off;
        if b[start..].starts_with(b"<!--") {
            i = find(b, start, b"-->").map(|p| p + 3).unwrap_or(b.len());
            continue;
        }
        let Some(end) = b[start..].iter().position(|&c| c == b'>').map(|p| start + p) else {
            break;
        };
        i = end + 1;
        let inner = &b[start + 1..end];
        if inner.first() == Some(&b'?') || inner.first() == Some(&b'!') {
            continue;
        }
        let s = String::from_utf8_lossy(inner);
        let closing = s.starts_with('/');
        let self_closing = s.ends_with('/');
        let body = s.trim_start_matches('/').trim_end_matches('/');
        let name_end = body.find(|c: char| c.is_whitespace()).unwrap_or(body.len());
        let name = body[..name_end].to_string();
        let mut attrs = Vec::new();
        let mut rest = &body[name_end..];
        while let Some(eq) = rest.find('=') {
            let key = rest[..eq].trim().to_string();
            let after = rest[eq + 1..].trim_start();
            let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
                break;
            };
            let Some(close) = after[1..].find(q) else { break };
            attrs.push((key, unescape(&after[1..1 + close])));
            rest = &after[close + 2..];
        }
        let text_end = b[i..].iter().position(|&c| c == b'<').map(|p| i + p).unwrap_or(b.len());
        out.push(Tag {
            name,
            attrs,
            closing,
            self_closing,
            text: (i, text_end),
        });
    }
    out
}

fn find(hay: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    hay[from..]
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| from + p)
}

fn base64_decode(s: &[u8]) -> Result<Vec<u8>, String> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in s {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c == b'=' {
            // Padding ends a block (VTK may concatenate padded blocks).
            acc = 0;
            bits = 0;
            continue;
        }
        let v = val(c).ok_or_else(|| format!("invalid base64 character {:?}", c as char))?;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

#[derive(Clone, Copy)]
struct Layout {
    big_endian: bool,
    header64: bool,
}

fn type_size(ty: &str) -> Result<usize, String> {
    Ok(match ty {
        "Float64" | "Int64" | "UInt64" => 8,
        "Float32" | "Int32" | "UInt32" => 4,
        "Int16" | "UInt16" => 2,
        "Int8" | "UInt8" => 1,
        other => return Err(format!("unsupported data type {other}")),
    })
}

fn decode_values(bytes: &[u8], ty: &str, big: bool) -> Result<Vec<f64>, String> {
    let size = type_size(ty)?;
    if !bytes.len().is_multiple_of(size) {
        return Err(format!("{} bytes is not a whole number of {ty} values", bytes.len()));
    }
    Ok(bytes
        .chunks_exact(size)
        .map(|c| {
            let mut b = [0u8; 8];
            if big {
                for (k, &x) in c.iter().rev().enumerate() {
                    b[k] = x;
                }
            } else {
                b[..size].copy_from_slice(c);
            }
            match ty {
                "Float64" => f64::from_le_bytes(b),
                "Float32" => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                "Int64" => i64::from_le_bytes(b) as f64,
                "UInt64" => u64::from_le_bytes(b) as f64,
                "Int32" => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                "UInt32" => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                "Int16" => i16::from_le_bytes([b[0], b[1]]) as f64,
                "UInt16" => u16::from_le_bytes([b[0], b[1]]) as f64,
                "Int8" => b[0] as i8 as f64,
                _ => b[0] as f64,
            }
        })
        .collect())
}

fn header_len(l: Layout) -> usize {
    if l.header64 { 8 } else { 4 }
}

fn read_header(b: &[u8], l: Layout) -> Result<usize, String> {
    let n = header_len(l);
    if b.len() < n {
        return Err("truncated array header".into());
    }
    let mut h = [0u8; 8];
    if l.big_endian {
        for k in 0..n {
            h[k] = b[n - 1 - k];
        }
    } else {
        h[..n].copy_from_slice(&b[..n]);
    }
    Ok(u64::from_le_bytes(h) as usize)
}

/// Payload of a header-prefixed block: checks the byte count.
fn unpack_block(b: &[u8], l: Layout) -> Result<&[u8], String> {
    let n = read_header(b, l)?;
    let body = &b[header_len(l)..];
    if body.len() < n {
        return Err(format!("array header says {n} bytes, found {}", body.len()));
    }
    Ok(&body[..n])
}

/// The appended data section: its encoding and its bytes after the `_`.
struct Appended<'a> {
    raw: bool,
    data: &'a [u8],
}

/// Decodes one `DataArray` to numbers.
fn array_values(b: &[u8], tag: &Tag, l: Layout, appended: Option<&Appended>) -> Result<Vec<f64>, String> {
    let name = tag.attr("Name").unwrap_or("(unnamed)");
    let ty = tag
        .attr("type")
        .ok_or_else(|| format!("DataArray {name} has no type"))?;
    let ctx = |e: String| format!("DataArray {name}: {e}");
    match tag.attr("format").unwrap_or("ascii") {
        "ascii" => {
            let text = String::from_utf8_lossy(&b[tag.text.0..tag.text.1]);
            text.split_whitespace()
                .map(|w| w.parse::<f64>().map_err(|_| ctx(format!("bad number {w:?}"))))
                .collect()
        }
        "binary" => {
            let raw = base64_decode(&b[tag.text.0..tag.text.1]).map_err(ctx)?;
            decode_values(unpack_block(&raw, l).map_err(ctx)?, ty, l.big_endian).map_err(ctx)
        }
        "appended" => {
            let app = appended.ok_or_else(|| ctx("format=\"appended\" but the file has no AppendedData".into()))?;
            let off: usize = tag
                .attr("offset")
                .and_then(|o| o.trim().parse().ok())
                .ok_or_else(|| ctx("appended array without a numeric offset".into()))?;
            if off > app.data.len() {
                return Err(ctx(format!("offset {off} beyond the appended data")));
            }
            let rest = &app.data[off..];
            if app.raw {
                decode_values(unpack_block(rest, l).map_err(ctx)?, ty, l.big_endian).map_err(ctx)
            } else {
                // The header and the data are encoded as one base64 block
                // (uncompressed VTK): decode the header first for the length.
                let hchars = header_len(l).div_ceil(3) * 4;
                let head = base64_decode(
                    rest.get(..hchars)
                        .ok_or_else(|| ctx("truncated appended data".into()))?,
                )
                .map_err(ctx)?;
                let n = read_header(&head, l).map_err(ctx)?;
                let chars = (header_len(l) + n).div_ceil(3) * 4;
                let block = rest.get(..chars).ok_or_else(|| ctx("truncated appended data".into()))?;
                let raw = base64_decode(block).map_err(ctx)?;
                decode_values(unpack_block(&raw, l).map_err(ctx)?, ty, l.big_endian).map_err(ctx)
            }
        }
        other => Err(ctx(format!("unsupported format {other:?}"))),
    }
}

/// Parses a `.vtu` document (see the module docs for what is supported).
pub fn parse_vtu(bytes: &[u8]) -> Result<Vtu, String> {
    // Split off the appended section first: raw data may contain '<'.
    let (xml, appended) = match find(bytes, 0, b"<AppendedData") {
        Some(p) => {
            let open_end = bytes[p..]
                .iter()
                .position(|&c| c == b'>')
                .map(|q| p + q)
                .ok_or("unterminated AppendedData tag")?;
            let head = tags(&bytes[p..=open_end]);
            let raw = head.first().and_then(|t| t.attr("encoding")).unwrap_or("raw") == "raw";
            let us = bytes[open_end + 1..]
                .iter()
                .position(|&c| c == b'_')
                .map(|q| open_end + 1 + q)
                .ok_or("AppendedData without the '_' marker")?;
            let end = bytes
                .windows(16)
                .rposition(|w| w == b"</AppendedData>\n" || w.starts_with(b"</AppendedData>"))
                .unwrap_or(bytes.len());
            let data = &bytes[us + 1..end.max(us + 1)];
            (&bytes[..p], Some(Appended { raw, data }))
        }
        None => (bytes, None),
    };
    let all = tags(xml);
    let root = all
        .iter()
        .find(|t| t.name == "VTKFile")
        .ok_or("not a VTK XML file (no VTKFile element)")?;
    if root.attr("type") != Some("UnstructuredGrid") {
        return Err(format!(
            "VTKFile type {:?}, expected \"UnstructuredGrid\"",
            root.attr("type").unwrap_or("")
        ));
    }
    if let Some(c) = root.attr("compressor") {
        return Err(format!(
            "compressed arrays ({c}) are not supported; write the file uncompressed"
        ));
    }
    let layout = Layout {
        big_endian: root.attr("byte_order") == Some("BigEndian"),
        header64: root.attr("header_type") == Some("UInt64"),
    };
    let pieces: Vec<&Tag> = all.iter().filter(|t| t.name == "Piece" && !t.closing).collect();
    if pieces.len() != 1 {
        return Err(format!("{} pieces; exactly one is supported", pieces.len()));
    }
    let count = |k: &str| -> Result<usize, String> {
        pieces[0]
            .attr(k)
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| format!("Piece without a numeric {k}"))
    };
    let (npts, ncells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let mut section = String::new();
    let mut vtu = Vtu::default();
    let (mut conn, mut offs, mut types) = (None, None, None);
    for t in &all {
        match (t.name.as_str(), t.closing) {
            ("PointData" | "CellData" | "Points" | "Cells" | "FieldData", false) if !t.self_closing => {
                section = t.name.clone()
            }
            ("PointData" | "CellData" | "Points" | "Cells" | "FieldData", true) => section.clear(),
            ("DataArray", false) => {
                let v = array_values(bytes, t, layout, appended.as_ref())?;
                let name = t.attr("Name").unwrap_or("").to_string();
                let comps: usize = t
                    .attr("NumberOfComponents")
                    .and_then(|c| c.trim().parse().ok())
                    .unwrap_or(1);
                match section.as_str() {
                    "Points" => {
                        if comps != 3 || v.len() != 3 * npts {
                            return Err(format!("Points has {} values, expected {}", v.len(), 3 * npts));
                        }
                        vtu.points = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                    }
                    "PointData" => {
                        if v.len() != comps * npts {
                            return Err(format!(
                                "point array {name} has {} values, expected {} × {npts}",
                                v.len(),
                                comps
                            ));
                        }
                        vtu.point_data.push((name, comps, v));
                    }
                    "FieldData" => vtu.field_data.push((name, comps, v)),
                    "Cells" => match name.as_str() {
                        "connectivity" => conn = Some(v),
                        "offsets" => offs = Some(v),
                        "types" => types = Some(v),
                        _ => {}
                    },
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let (conn, offs, types) = match (conn, offs, types) {
        (Some(c), Some(o), Some(t)) => (c, o, t),
        _ => return Err("Cells lack connectivity, offsets or types".into()),
    };
    if offs.len() != ncells || types.len() != ncells {
        return Err(format!(
            "{} offsets and {} types for {ncells} cells",
            offs.len(),
            types.len()
        ));
    }
    if let Some(bad) = types.iter().find(|&&t| t != 5.0) {
        return Err(format!("cell type {bad}: only triangles (VTK type 5) are supported"));
    }
    let mut prev = 0usize;
    for (k, &o) in offs.iter().enumerate() {
        let o = o as usize;
        if o != prev + 3 || o > conn.len() {
            return Err(format!("cell {k}: offsets are not those of triangles"));
        }
        let t = [conn[prev], conn[prev + 1], conn[prev + 2]];
        if t.iter().any(|&i| i < 0.0 || i >= npts as f64) {
            return Err(format!("cell {k} refers to a node beyond the {npts} points"));
        }
        vtu.triangles.push(t.map(|i| i as u32));
        prev = o;
    }
    if vtu.points.len() != npts {
        return Err("no Points array".into());
    }
    Ok(vtu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::{base64, vtk};
    use glam::DVec3;

    fn mesh() -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<f64>) {
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.1),
            DVec3::new(0.0, 1.0, -0.2),
            DVec3::new(1.0, 1.0, f64::MIN_POSITIVE),
        ];
        (p, vec![[0, 1, 2], [1, 3, 2]], vec![1.5, f64::NAN, -0.25, 1e300])
    }

    #[test]
    fn reads_back_the_writer_bit_for_bit() {
        let (p, t, s) = mesh();
        let v: Vec<DVec3> = p.iter().map(|q| *q * 2.0).collect();
        let doc = vtk::vtu(&p, &t, &[vtk::Field::Scalar("s", &s), vtk::Field::Vector("v", &v)]);
        let r = parse_vtu(doc.as_bytes()).unwrap();
        assert_eq!(r.triangles, t);
        for (a, b) in r.points.iter().zip(&p) {
            assert_eq!(*a, b.to_array());
        }
        let rs = r.scalar("s").unwrap();
        for (a, b) in rs.iter().zip(&s) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(r.vector("v").unwrap()[1], [2.0, 0.0, 0.2]);
        assert!(r.scalar("v").is_none() && r.vector("s").is_none());
    }

    /// The same mesh written as ascii, as appended base64 and as appended
    /// raw with UInt32 headers and Float32/Int32 arrays.
    #[test]
    fn reads_ascii_and_appended_layouts() {
        let pts = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 1.0, 0.0];
        let conn = [0i32, 1, 2];
        let ascii = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\
             <PointData><DataArray type=\"Float64\" Name=\"h\" format=\"ascii\">1 2 3.5</DataArray></PointData>\
             <Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">{}</DataArray></Points>\
             <Cells><DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray>\
             <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">3</DataArray>\
             <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">5</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>\n",
            pts.map(|x| x.to_string()).join(" ")
        );
        let r = parse_vtu(ascii.as_bytes()).unwrap();
        assert_eq!(r.points[1], [1.0, 0.0, 0.5]);
        assert_eq!(r.scalar("h").unwrap(), &[1.0, 2.0, 3.5]);
        assert_eq!(r.triangles, vec![[0, 1, 2]]);

        // Blocks: UInt32 header + little-endian payload.
        let block = |payload: Vec<u8>| {
            let mut b = (payload.len() as u32).to_le_bytes().to_vec();
            b.extend(payload);
            b
        };
        let arrays = [
            block([1.0f64, 2.0, 3.5].iter().flat_map(|x| x.to_le_bytes()).collect()),
            block(pts.iter().flat_map(|x| x.to_le_bytes()).collect()),
            block(conn.iter().flat_map(|x| x.to_le_bytes()).collect()),
            block(3i32.to_le_bytes().to_vec()),
            block(vec![5u8]),
        ];
        for raw in [false, true] {
            let mut data: Vec<u8> = Vec::new();
            let mut offsets = Vec::new();
            for a in &arrays {
                offsets.push(data.len());
                if raw {
                    data.extend(a);
                } else {
                    data.extend(base64(a).as_bytes());
                }
            }
            let mut doc = format!(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n<UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\
                 <PointData><DataArray type=\"Float64\" Name=\"h\" format=\"appended\" offset=\"{}\"/></PointData>\
                 <Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/></Points>\
                 <Cells><DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\
                 <DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\
                 <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/></Cells></Piece></UnstructuredGrid>\
                 <AppendedData encoding=\"{}\">\n_",
                offsets[0],
                offsets[1],
                offsets[2],
                offsets[3],
                offsets[4],
                if raw { "raw" } else { "base64" }
            )
            .into_bytes();
            doc.extend(&data);
            doc.extend(b"\n</AppendedData>\n</VTKFile>\n");
            let r = parse_vtu(&doc).unwrap_or_else(|e| panic!("raw={raw}: {e}"));
            assert_eq!(r.points[1], [1.0, 0.0, 0.5], "raw={raw}");
            assert_eq!(r.scalar("h").unwrap(), &[1.0, 2.0, 3.5], "raw={raw}");
            assert_eq!(r.triangles, vec![[0, 1, 2]], "raw={raw}");
        }
    }

    #[test]
    fn refuses_what_it_cannot_read() {
        let (p, t, s) = mesh();
        let doc = vtk::vtu(&p, &t, &[vtk::Field::Scalar("s", &s)]);
        for (from, to, want) in [
            ("UnstructuredGrid\" version", "PolyData\" version", "expected"),
            ("NumberOfPoints=\"4\"", "NumberOfPoints=\"5\"", "expected 1 × 5"),
            (
                "byte_order",
                "compressor=\"vtkZLibDataCompressor\" byte_order",
                "compressed",
            ),
            (
                "type=\"UInt8\" Name=\"types\"",
                "type=\"Float77\" Name=\"types\"",
                "unsupported data type",
            ),
        ] {
            assert!(doc.contains(from), "{from}");
            let bad = doc.replacen(from, to, 1);
            let e = parse_vtu(bad.as_bytes()).unwrap_err();
            assert!(e.contains(want), "{from}: {e}");
        }
        assert!(parse_vtu(b"hello").unwrap_err().contains("not a VTK"));
        // A truncated payload.
        let cut = doc.find("</DataArray>").unwrap();
        let bad = format!("{}{}", &doc[..cut - 8], &doc[cut..]);
        assert!(parse_vtu(bad.as_bytes()).is_err());
    }

    #[test]
    fn reads_pvd() {
        let d = std::env::temp_dir().join(format!("crumple-pvd-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("s.pvd");
        std::fs::write(
            &p,
            vtk::pvd(&[(0.0, "a.vtu".into()), (1.5e-3, "snapshots/b.vtu".into())]),
        )
        .unwrap();
        let e = read_pvd(&p).unwrap();
        assert_eq!(
            e,
            vec![(0.0, "a.vtu".to_string()), (1.5e-3, "snapshots/b.vtu".to_string())]
        );
        let _ = std::fs::remove_dir_all(d);
    }
}
