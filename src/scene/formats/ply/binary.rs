//! What a PLY body holds as read (its vertices, its faces), and binary bodies read straight from
//! the bytes into it, for the layout scans come in: scalar vertex
//! properties, faces of one index list (plus any scalars). The crate's element-by-element reader
//! builds a property map per vertex and a `Vec` per face, 70 MB/s on a 4M-triangle scan; this
//! reads each record at its offsets. Anything else (lists elsewhere, a body that ends early,
//! ASCII) is left to the crate's reader, whose errors name what is wrong.

use ply_rs_bw::ply::{ElementDef, Encoding, Header, PropertyType, ScalarType};

/// One vertex as read: position, and the normal and texture coordinates where given.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Vertex {
    pub p: [f32; 3],
    pub n: [f32; 3],
    pub t: [f32; 2],
    /// Which of the position's, normal's and texture coordinates' parts were given.
    pub has: u16,
}

impl Vertex {
    /// The part a property gives: 0-2 the position, 3-5 the normal, 6-7 the texture coordinates.
    pub(super) fn slot(name: &str) -> Option<usize> {
        Some(match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            "nx" => 3,
            "ny" => 4,
            "nz" => 5,
            "u" | "s" | "texture_u" => 6,
            "v" | "t" | "texture_v" => 7,
            _ => return None,
        })
    }

    pub(super) fn set(&mut self, slot: usize, v: f32) {
        match slot {
            0..=2 => self.p[slot] = v,
            3..=5 => self.n[slot - 3] = v,
            _ => self.t[slot - 6] = v,
        }
        self.has |= 1 << slot;
    }
}

/// The faces as read: face `k`'s corners are `corners[starts[k]..starts[k + 1]]` (the last's to
/// the end), negative indices kept, to be refused.
#[derive(Clone, Debug, Default)]
pub(super) struct Faces {
    pub starts: Vec<usize>,
    pub corners: Vec<i64>,
}

impl Faces {
    pub(super) fn face(&self, k: usize) -> &[i64] {
        let end = self.starts.get(k + 1).copied().unwrap_or(self.corners.len());
        &self.corners[self.starts[k]..end]
    }
}

fn size(t: &ScalarType) -> usize {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The scalar of type `t` at the start of `b`, in the file's byte order.
#[inline(always)]
fn value(t: &ScalarType, b: &[u8], big: bool) -> f64 {
    macro_rules! num {
        ($ty:ty, $n:literal) => {{
            let a: [u8; $n] = b[..$n].try_into().unwrap_or([0; $n]);
            (if big { <$ty>::from_be_bytes(a) } else { <$ty>::from_le_bytes(a) }) as f64
        }};
    }
    match t {
        ScalarType::Char => b[0] as i8 as f64,
        ScalarType::UChar => b[0] as f64,
        ScalarType::Short => num!(i16, 2),
        ScalarType::UShort => num!(u16, 2),
        ScalarType::Int => num!(i32, 4),
        ScalarType::UInt => num!(u32, 4),
        ScalarType::Float => num!(f32, 4),
        ScalarType::Double => num!(f64, 8),
    }
}

/// Bytes of one record of an element of scalars alone (`None` where it has a list).
fn stride(e: &ElementDef) -> Option<usize> {
    e.properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(t) => Some(size(t)),
            PropertyType::List(..) => None,
        })
        .sum()
}

/// The vertices and faces of a binary body starting at `body`, or `None` where this layout is
/// not the simple one or the body does not hold what the header says.
pub fn read(bytes: &[u8], body: usize, header: &Header) -> Option<(Vec<Vertex>, Faces)> {
    let big = match header.encoding {
        Encoding::BinaryLittleEndian => false,
        Encoding::BinaryBigEndian => true,
        Encoding::Ascii => return None,
    };
    let mut at = body;
    let (mut vertices, mut faces) = (None, Faces::default());
    for e in header.elements.values() {
        match e.name.as_str() {
            "vertex" => {
                let n = stride(e)?;
                let end = at.checked_add(n.checked_mul(e.count)?)?;
                let records = bytes.get(at..end)?;
                vertices = Some(read_vertices(e, records, n, big));
                at = end;
            }
            "face" => at = read_faces(e, bytes, at, big, &mut faces)?,
            _ => at = at.checked_add(stride(e)?.checked_mul(e.count)?)?,
        }
    }
    (at <= bytes.len()).then_some(())?;
    Some((vertices?, faces))
}

fn read_vertices(e: &ElementDef, records: &[u8], stride: usize, big: bool) -> Vec<Vertex> {
    // (offset in the record, type, slot as in `Vertex::set_property`).
    let mut fields = Vec::new();
    let mut off = 0;
    for p in e.properties.values() {
        let PropertyType::Scalar(t) = &p.data_type else { continue };
        if let Some(slot) = Vertex::slot(&p.name) {
            fields.push((off, t.clone(), slot));
        }
        off += size(t);
    }
    if stride == 0 {
        return vec![Vertex::default(); e.count];
    }
    records
        .chunks_exact(stride)
        .map(|r| {
            let mut v = Vertex::default();
            for (off, t, slot) in &fields {
                v.set(*slot, value(t, &r[*off..], big) as f32);
            }
            v
        })
        .collect()
}

/// Reads the face element from `at`; returns where it ends.
fn read_faces(e: &ElementDef, bytes: &[u8], mut at: usize, big: bool, faces: &mut Faces) -> Option<usize> {
    // Before and after the index list: scalars only, skipped; the list itself.
    let (mut before, mut after, mut list) = (0usize, 0usize, None);
    for p in e.properties.values() {
        match (&p.data_type, list.is_some()) {
            (PropertyType::Scalar(t), false) => before += size(t),
            (PropertyType::Scalar(t), true) => after += size(t),
            (PropertyType::List(c, i), false) if p.name == "vertex_indices" || p.name == "vertex_index" => {
                list = Some((c.clone(), i.clone()))
            }
            _ => return None,
        }
    }
    let (count_type, index_type) = list?;
    let (cs, is) = (size(&count_type), size(&index_type));
    faces.starts.reserve(e.count + 1);
    faces.corners.reserve(3 * e.count);
    for _ in 0..e.count {
        at = at.checked_add(before)?;
        let n = value(&count_type, bytes.get(at..at + cs)?, big);
        if !(0.0..=u32::MAX as f64).contains(&n) {
            return None;
        }
        at += cs;
        let list = bytes.get(at..at.checked_add(n as usize * is)?)?;
        faces.starts.push(faces.corners.len());
        faces.corners.extend(list.chunks_exact(is).map(|b| value(&index_type, b, big) as i64));
        at += list.len() + after;
    }
    Some(at)
}

/// Where a binary body starting at `body` stops short of what the header says, in one sentence
/// with the byte offset: the element, the record and the byte it would need. `None` where the
/// body holds every record (or the file is ASCII).
pub fn shortfall(bytes: &[u8], body: usize, header: &Header) -> Option<String> {
    let big = match header.encoding {
        Encoding::BinaryLittleEndian => false,
        Encoding::BinaryBigEndian => true,
        Encoding::Ascii => return None,
    };
    let len = bytes.len();
    let short = |e: &ElementDef, k: usize, need: usize| {
        Some(format!(
            "the binary body ends at byte {len}, in record {} of {} of element \"{}\", which needs byte {need}",
            k + 1,
            e.count,
            e.name
        ))
    };
    let mut at = body;
    for e in header.elements.values() {
        for k in 0..e.count {
            for p in e.properties.values() {
                match &p.data_type {
                    PropertyType::Scalar(t) => at = at.saturating_add(size(t)),
                    PropertyType::List(c, i) => {
                        let cs = size(c);
                        let Some(b) = bytes.get(at..at.saturating_add(cs)) else {
                            return short(e, k, at.saturating_add(cs));
                        };
                        let n = value(c, b, big).max(0.0) as usize;
                        at = at.saturating_add(cs).saturating_add(n.saturating_mul(size(i)));
                    }
                }
                if at > len {
                    return short(e, k, at);
                }
            }
        }
    }
    None
}
