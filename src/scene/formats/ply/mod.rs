//! PLY meshes (ASCII, binary little- and big-endian), read by ply-rs-bw into the same form as
//! OBJ files, so that every use of a mesh (a bare render, `[[mesh]]`, instances) takes either:
//! vertex `x y z` in any numeric type, optional `nx ny nz` and texture coordinates (`u v`,
//! `s t` or `texture_u texture_v`); faces as `vertex_indices` or `vertex_index` lists of any
//! count and index types, fanned from their first corner as OBJ polygons are; other elements
//! and properties, comments and `obj_info` skipped.

use super::obj::reader::{Group, ObjMesh, Tri, NONE};
use binary::{Faces, Vertex};
use ply_rs_bw::parser::{Parser, Reader};

mod binary;
use ply_rs_bw::ply::{Encoding, Property, PropertyAccess, PropertyAccessResult};

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }

    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        let (Some(slot), Some(v)) = (Vertex::slot(name), scalar(&p)) else {
            return PropertyAccessResult::Ignored;
        };
        self.set(slot, v as f32);
        PropertyAccessResult::Set
    }
}

/// One face as read: its corners' vertex indices (negative ones kept, to be refused).
#[derive(Clone, Debug, Default)]
struct Face {
    corners: Vec<i64>,
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }

    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        self.corners = match p {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::Ignored,
        };
        PropertyAccessResult::Set
    }
}

/// An element the mesh does not use: read past.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

/// What a PLY file holds, as a mesh; faces of fewer than three corners are counted in `dropped`.
pub struct PlyMesh {
    pub mesh: ObjMesh,
    pub dropped: usize,
}

/// Reads a PLY file's bytes. Errors name the element and, in ASCII files, the line; in binary
/// files, the element and the index of the one that could not be read.
pub fn read(bytes: &[u8]) -> Result<PlyMesh, String> {
    let mut reader = Reader::new(std::io::BufReader::new(bytes));
    let header = Parser::<Vertex>::new().read_header(&mut reader).map_err(|e| format!("header: {e}"))?;
    let ascii = header.encoding == Encoding::Ascii;
    let fast = body_start(bytes).and_then(|body| binary::read(bytes, body, &header));
    let (vertices, faces, seen_vertex) = match fast {
        Some((v, f)) => (v, f, true),
        // A binary body that stops short is said in one sentence, with the byte offset.
        None => read_elements(&mut reader, &header).map_err(|e| {
            body_start(bytes).and_then(|body| binary::shortfall(bytes, body, &header)).unwrap_or(e)
        })?,
    };
    if !seen_vertex {
        return Err("no \"vertex\" element".into());
    }
    let needs = |bit: u16| vertices.iter().all(|v| v.has & bit == bit);
    if !needs(0b111) {
        return Err("element \"vertex\": every vertex needs x, y and z".into());
    }
    let normals = !vertices.is_empty() && needs(0b111000);
    let texcoords = !vertices.is_empty() && needs(0b11000000);
    let mut mesh = ObjMesh {
        positions: vertices.iter().map(|v| v.p).collect(),
        normals: if normals { vertices.iter().map(|v| v.n).collect() } else { Vec::new() },
        texcoords: if texcoords { vertices.iter().map(|v| v.t).collect() } else { Vec::new() },
        groups: Vec::new(),
        faces: Vec::new(),
    };
    // Where an ASCII file's face lines start: after the header and the elements before them.
    let face_line = ascii.then(|| {
        let header_lines = bytes
            .windows(10)
            .position(|w| w == b"end_header")
            .map_or(0, |i| bytes[..i].iter().filter(|&&b| b == b'\n').count() + 1);
        let before: usize = header.elements.values().take_while(|e| e.name != "face").map(|e| e.count).sum();
        header_lines + before
    });
    let n = mesh.positions.len() as i64;
    let none = |has: bool, i: u32| if has { i } else { NONE };
    let mut tris = Vec::with_capacity(faces.starts.len());
    let mut dropped = 0;
    for k in 0..faces.starts.len() {
        let f = faces.face(k);
        if let Some(&bad) = f.iter().find(|&&i| i < 0 || i >= n) {
            let at = face_line.map_or(format!("face {k}"), |l| format!("face {k} (line {})", l + k + 1));
            return Err(format!("element \"face\": {at}: vertex index {bad} is out of range ({n} vertices)"));
        }
        if f.len() < 3 {
            dropped += 1;
            continue;
        }
        for j in 1..f.len() - 1 {
            let p = [f[0] as u32, f[j] as u32, f[j + 1] as u32];
            tris.push(Tri { p, t: p.map(|i| none(texcoords, i)), n: p.map(|i| none(normals, i)) });
        }
    }
    mesh.groups.push(Group { usemtl: None, material: None, tris });
    Ok(PlyMesh { mesh, dropped })
}

/// Where the body starts: after the line `end_header`.
fn body_start(bytes: &[u8]) -> Option<usize> {
    let at = bytes.windows(10).position(|w| w == b"end_header")?;
    Some(at + bytes[at..].iter().position(|&b| b == b'\n')? + 1)
}

/// The vertices and faces read element by element by the crate (any encoding and layout), and
/// whether there was a vertex element.
fn read_elements(
    reader: &mut Reader<std::io::BufReader<&[u8]>>,
    header: &ply_rs_bw::ply::Header,
) -> Result<(Vec<Vertex>, Faces, bool), String> {
    let ascii = header.encoding == Encoding::Ascii;
    let (mut vertices, mut faces) = (Vec::new(), Faces::default());
    let mut seen_vertex = false;
    for element in header.elements.values() {
        let what = |e: ply_rs_bw::parser::ParseError| {
            let how = if ascii { "" } else { " (the binary body ends early or lies about its sizes)" };
            // The crate's message runs over several lines, some tab-indented: one line.
            let e: Vec<String> =
                e.to_string().lines().map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).collect();
            format!("element \"{}\" ({} given): {}{how}", element.name, element.count, e.join("; "))
        };
        match element.name.as_str() {
            "vertex" => {
                vertices = Parser::<Vertex>::new()
                    .read_payload_for_element(reader, element, header)
                    .map_err(what)?;
                seen_vertex = true;
            }
            "face" => {
                for f in
                    Parser::<Face>::new().read_payload_for_element(reader, element, header).map_err(what)?
                {
                    faces.starts.push(faces.corners.len());
                    faces.corners.extend(f.corners);
                }
            }
            _ => {
                Parser::<Skip>::new().read_payload_for_element(reader, element, header).map_err(what)?;
            }
        }
    }
    Ok((vertices, faces, seen_vertex))
}
