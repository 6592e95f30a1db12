//! OBJ geometry as glint keeps it ([`ObjMesh`]), and glint's own parallel reader for the statements
//! nearly every OBJ file is made of: `v`, `vt`, `vn`, `f`, `usemtl`, `mtllib`, `o`, `g`, `s`, `p`
//! and comments.
//!
//! Why a reader of its own: tobj reads one line at a time on one thread (about 100 MB/s) and gives each `(v, vt, vn)` corner a single index through
//! a hash map. This reader cuts the text into pieces at line ends, counts the vertex statements of
//! every piece (so that each piece knows how many came before it, for relative indices), then
//! parses the pieces in parallel and keeps the three index lists as the file writes them.
//!
//! It decides no error and no unusual case: on anything it is not sure of (a malformed number, an
//! index out of range or forward, a vertex colour, an `l` element, a face of fewer than three
//! corners, two `mtllib` statements) it gives up, and tobj reads the file instead, with glint's
//! error locating ([`super::mesh`]). What it accepts, it reads as tobj does (tested against tobj):
//! the same numbers (`str::parse`), the same fan triangulation, the same `usemtl` and `mtllib`
//! names (the rest of the line after the first space, trimmed).

use crate::scene::sources::add_face;
pub use crate::scene::sources::{face_line, FaceRun};
use rayon::prelude::*;

/// An index list entry that is absent (a corner without `vt` or `vn`).
pub const NONE: u32 = u32::MAX;

/// One triangle: the position, texture coordinate and normal index of each corner, into the
/// mesh's arrays (`NONE` where a corner has no `vt` or `vn`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tri {
    pub p: [u32; 3],
    pub t: [u32; 3],
    pub n: [u32; 3],
}

/// A run of triangles sharing one material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Group {
    /// The `usemtl` name in force, if any (this reader).
    pub usemtl: Option<String>,
    /// The index into the MTL's material list, once resolved.
    pub material: Option<usize>,
    pub tris: Vec<Tri>,
}

/// An OBJ's geometry: the vertex arrays and the triangles, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjMesh {
    pub positions: Vec<[f32; 3]>,
    pub texcoords: Vec<[f32; 2]>,
    pub normals: Vec<[f32; 3]>,
    pub groups: Vec<Group>,
    /// The line of each triangle's face, as runs (empty where not known: the file was not an
    /// OBJ read by this reader).
    pub faces: Vec<FaceRun>,
}

/// The face runs of an OBJ text, scanned alone (for a file tobj read): a face of `n` corners makes
/// `n - 2` triangles, a fan, as both readers triangulate.
pub fn face_runs(text: &str) -> Vec<FaceRun> {
    let mut runs = Vec::new();
    let mut tri = 0;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("f") {
            let n = words.count().saturating_sub(2);
            if n > 0 {
                add_face(&mut runs, tri, i + 1, n);
                tri += n;
            }
        }
    }
    runs
}

impl ObjMesh {
    /// tobj's models (read with `single_index` and `triangulate`) in this form.
    pub fn from_tobj(models: &[tobj::Model]) -> ObjMesh {
        let mut out = ObjMesh::default();
        for model in models {
            let m = &model.mesh;
            let (p0, t0, n0) = (out.positions.len(), out.texcoords.len(), out.normals.len());
            out.positions.extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
            // Single index: a model's normals and texture coordinates are either one per position or
            // absent (tobj leaves them short when only some corners have them: absent then).
            let has_n = m.normals.len() == m.positions.len();
            let has_t = m.texcoords.len() * 3 == m.positions.len() * 2;
            if has_n {
                out.normals.extend(m.normals.chunks_exact(3).map(|n| [n[0], n[1], n[2]]));
            }
            if has_t {
                out.texcoords.extend(m.texcoords.chunks_exact(2).map(|t| [t[0], t[1]]));
            }
            let at = |base: usize, i: u32| u32::try_from(base + i as usize).unwrap_or(NONE);
            let tris = m
                .indices
                .chunks_exact(3)
                .map(|c| {
                    let idx = [c[0], c[1], c[2]];
                    Tri {
                        p: idx.map(|i| at(p0, i)),
                        t: if has_t { idx.map(|i| at(t0, i)) } else { [NONE; 3] },
                        n: if has_n { idx.map(|i| at(n0, i)) } else { [NONE; 3] },
                    }
                })
                .collect();
            out.groups.push(Group { usemtl: None, material: m.material_id, tris });
        }
        out
    }
}

/// What [`parse`] read besides the geometry.
#[derive(Debug, Default)]
pub struct Parsed {
    pub mesh: ObjMesh,
    /// The `mtllib` file named, if any.
    pub mtllib: Option<String>,
    /// `p` statements (dropped: glint renders faces).
    pub points: usize,
}

/// Pieces of about this many bytes are parsed in parallel; a smaller file is one piece.
const PIECE: usize = 1 << 20;

/// The text cut into pieces of about [`PIECE`] bytes, each ending at a line end (or the text's).
fn pieces(text: &str) -> Vec<&str> {
    let mut out = Vec::with_capacity(text.len() / PIECE + 1);
    let mut rest = text;
    while rest.len() > PIECE {
        let cut =
            rest.as_bytes()[PIECE..].iter().position(|&b| b == b'\n').map_or(rest.len(), |i| PIECE + i + 1);
        let (a, b) = rest.split_at(cut);
        out.push(a);
        rest = b;
    }
    if !rest.is_empty() {
        out.push(rest);
    }
    out
}

/// The lines of a piece as tobj's `BufRead::lines` gives them: split at `\n`, a `\r` before it removed.
fn lines(piece: &str) -> impl Iterator<Item = &str> {
    piece.split_terminator('\n').map(|l| l.strip_suffix('\r').unwrap_or(l))
}

/// The first word of a line, without allocating.
fn keyword(line: &str) -> Option<&str> {
    if line.is_ascii() {
        line.split_ascii_whitespace().next()
    } else {
        line.split_whitespace().next()
    }
}

/// `v`, `vt` and `vn` statements in a piece.
fn count_vertices(piece: &str) -> [usize; 3] {
    let mut c = [0; 3];
    for line in lines(piece) {
        match keyword(line) {
            Some("v") => c[0] += 1,
            Some("vt") => c[1] += 1,
            Some("vn") => c[2] += 1,
            _ => {}
        }
    }
    c
}

/// A piece, parsed. Its first run continues the material of the piece before it; each later run
/// starts at a `usemtl`.
#[derive(Default)]
struct Piece {
    positions: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    normals: Vec<[f32; 3]>,
    runs: Vec<(Option<String>, Vec<Tri>)>,
    mtllib: Vec<String>,
    points: usize,
    /// Its faces' lines, triangles and lines counted from the piece's start.
    faces: Vec<FaceRun>,
    /// Its triangles and lines.
    tris: usize,
    lines: usize,
}

/// The rest of a line after its first space, trimmed: how tobj reads `usemtl` and `mtllib` names.
fn name_of(line: &str) -> &str {
    line.split_once(' ').map_or("", |(_, rest)| rest.trim())
}

/// `n` floats from `words`, as tobj reads them (`str::parse`); `None` if fewer or not numbers.
fn floats<const N: usize>(words: &mut dyn Iterator<Item = &str>) -> Option<[f32; N]> {
    let mut out = [0.0; N];
    for v in &mut out {
        *v = words.next()?.parse().ok()?;
    }
    Some(out)
}

/// One face corner `v[/vt[/vn]]` as absolute 0-based indices; `counts` are the statements read so
/// far (relative indices count back from them). `None` for what tobj would refuse or resolve
/// later: a malformed or zero index, one not yet defined, a corner without a position.
fn corner(word: &str, counts: [usize; 3]) -> Option<[u32; 3]> {
    let mut out = [NONE; 3];
    for (k, part) in word.split('/').enumerate() {
        let slot = out.get_mut(k)?;
        if part.is_empty() {
            continue;
        }
        let x: isize = part.parse().ok()?;
        let idx = if x < 0 { counts[k] as isize + x } else { x - 1 };
        if idx < 0 || idx as usize >= counts[k] {
            return None;
        }
        *slot = u32::try_from(idx).ok().filter(|&i| i != NONE)?;
    }
    (out[0] != NONE).then_some(out)
}

/// Parses one piece; `base` is the number of `v`, `vt`, `vn` statements before it.
fn parse_piece(piece: &str, base: [usize; 3]) -> Option<Piece> {
    let mut out = Piece::default();
    let mut tris: Vec<Tri> = Vec::new();
    let mut pending: Option<String> = None;
    let mut corners: Vec<[u32; 3]> = Vec::with_capacity(8);
    let mut done = 0;
    for (at, line) in lines(piece).enumerate() {
        out.lines = at + 1;
        // The words as tobj's `split_whitespace` cuts them; the ASCII scan where the line is ASCII.
        let (mut ascii, mut unicode);
        let w: &mut dyn Iterator<Item = &str> = if line.is_ascii() {
            ascii = line.split_ascii_whitespace();
            &mut ascii
        } else {
            unicode = line.split_whitespace();
            &mut unicode
        };
        let Some(key) = w.next() else { continue };
        match key {
            "v" => {
                let p = floats::<3>(w)?;
                match (w.next(), w.next()) {
                    (None, _) => out.positions.push(p),
                    // A fourth number is a weight that divides the other three; colours (three
                    // more) are left to tobj.
                    (Some(weight), None) => {
                        let weight: f32 = weight.parse().ok()?;
                        if weight == 0.0 {
                            return None;
                        }
                        out.positions.push(p.map(|c| c / weight));
                    }
                    _ => return None,
                }
            }
            "vt" => out.texcoords.push(floats::<2>(w)?),
            "vn" => out.normals.push(floats::<3>(w)?),
            "f" => {
                let counts = [
                    base[0] + out.positions.len(),
                    base[1] + out.texcoords.len(),
                    base[2] + out.normals.len(),
                ];
                corners.clear();
                for word in w {
                    corners.push(corner(word, counts)?);
                }
                if corners.len() < 3 {
                    return None;
                }
                add_face(&mut out.faces, done + tris.len(), at + 1, corners.len() - 2);
                // A fan from the first corner, as tobj triangulates.
                let a = corners[0];
                for k in 1..corners.len() - 1 {
                    let (b, c) = (corners[k], corners[k + 1]);
                    tris.push(Tri { p: [a[0], b[0], c[0]], t: [a[1], b[1], c[1]], n: [a[2], b[2], c[2]] });
                }
            }
            "usemtl" => {
                let name = name_of(line);
                if name.is_empty() {
                    return None;
                }
                done += tris.len();
                out.runs.push((pending.take(), std::mem::take(&mut tris)));
                pending = Some(name.to_string());
            }
            "mtllib" => {
                let name = name_of(line);
                if name.is_empty() {
                    return None;
                }
                out.mtllib.push(name.to_string());
            }
            "l" => return None,
            "p" => out.points += 1,
            _ => {}
        }
    }
    out.tris = done + tris.len();
    out.runs.push((pending, tris));
    Some(out)
}

/// Reads an OBJ's geometry, or `None` when the file has anything this reader leaves to tobj.
pub fn parse(text: &str) -> Option<Parsed> {
    let pieces = pieces(text);
    let counts: Vec<[usize; 3]> = pieces.par_iter().map(|p| count_vertices(p)).collect();
    let mut bases = Vec::with_capacity(pieces.len());
    let mut sum = [0usize; 3];
    for c in &counts {
        bases.push(sum);
        sum = [sum[0] + c[0], sum[1] + c[1], sum[2] + c[2]];
    }
    let parsed: Vec<Piece> = pieces
        .par_iter()
        .zip(bases.par_iter())
        .with_max_len(1)
        .map(|(p, &b)| parse_piece(p, b))
        .collect::<Option<Vec<Piece>>>()?;
    let mut out = Parsed::default();
    out.mesh.positions.reserve_exact(sum[0]);
    out.mesh.texcoords.reserve_exact(sum[1]);
    out.mesh.normals.reserve_exact(sum[2]);
    let mut current: Option<String> = None;
    let mut mtllibs = 0;
    let (mut tris, mut lines) = (0u32, 0u32);
    for piece in parsed {
        for f in &piece.faces {
            add_face(
                &mut out.mesh.faces,
                (tris + f.tri) as usize,
                (lines + f.line) as usize,
                f.per_face as usize,
            );
            // The rest of a run: one face at a time keeps runs that meet across pieces one.
            if let Some(last) = out.mesh.faces.last_mut() {
                last.faces += f.faces - 1;
            }
        }
        (tris, lines) = (tris + piece.tris as u32, lines + piece.lines as u32);
        out.mesh.positions.extend_from_slice(&piece.positions);
        out.mesh.texcoords.extend_from_slice(&piece.texcoords);
        out.mesh.normals.extend_from_slice(&piece.normals);
        for (name, tris) in piece.runs {
            if let Some(n) = name {
                current = Some(n);
            }
            if !tris.is_empty() {
                out.mesh.groups.push(Group { usemtl: current.clone(), material: None, tris });
            }
        }
        mtllibs += piece.mtllib.len();
        if out.mtllib.is_none() {
            out.mtllib = piece.mtllib.into_iter().next();
        }
        out.points += piece.points;
    }
    // Several libraries merge their materials in tobj; left to it.
    (mtllibs <= 1).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::BufReader;

    /// A triangle as rendering sees it: corner positions, texture coordinates and normals (bits),
    /// and the material's name.
    type Resolved = (Vec<[u32; 3]>, Option<Vec<[u32; 2]>>, Option<Vec<[u32; 3]>>, Option<String>);

    const NAMES: [&str; 3] = ["red", "green", "blue"];

    fn resolve(mesh: &ObjMesh, name: impl Fn(&Group) -> Option<String>) -> Vec<Resolved> {
        let mut out = Vec::new();
        for g in &mesh.groups {
            for t in &g.tris {
                let p = t.p.iter().map(|&i| mesh.positions[i as usize].map(f32::to_bits)).collect();
                let uv =
                    t.t.iter()
                        .map(|&i| mesh.texcoords.get(i as usize).map(|v| v.map(f32::to_bits)))
                        .collect();
                let n =
                    t.n.iter().map(|&i| mesh.normals.get(i as usize).map(|v| v.map(f32::to_bits))).collect();
                out.push((p, uv, n, name(g)));
            }
        }
        out
    }

    /// The file as tobj reads it for glint, with a library of the three `NAMES`.
    fn via_tobj(text: &str) -> Vec<Resolved> {
        let opts = crate::scene::formats::guard::tobj_options();
        let loader = |_: &std::path::Path| -> tobj::MTLLoadResult {
            let mats: Vec<tobj::Material> =
                NAMES.iter().map(|n| tobj::Material { name: n.to_string(), ..Default::default() }).collect();
            Ok((mats, NAMES.iter().enumerate().map(|(i, n)| (n.to_string(), i)).collect()))
        };
        let (models, _) =
            tobj::load_obj_buf(&mut BufReader::new(text.as_bytes()), &opts, loader).expect("tobj reads it");
        let mesh = ObjMesh::from_tobj(&models);
        resolve(&mesh, |g| g.material.map(|i| NAMES[i].to_string()))
    }

    /// The file as this reader reads it, names resolved as `mesh` resolves them: only when the
    /// file names a library (here the three `NAMES`).
    fn via_fast(text: &str) -> Vec<Resolved> {
        let parsed = parse(text).expect("the fast reader reads it");
        let lib = parsed.mtllib.is_some();
        resolve(&parsed.mesh, |g| g.usemtl.clone().filter(|n| lib && NAMES.contains(&n.as_str())))
    }

    /// A small deterministic generator (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
        fn float(&mut self) -> String {
            let v = (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0;
            match self.below(4) {
                0 => format!("{v}"),
                1 => format!("{v:.6}"),
                2 => format!("{v:e}"),
                _ => format!("{}", v as i32),
            }
        }
    }

    /// An OBJ of `faces` polygons in one corner format (0: `v`, 1: `v/vt`, 2: `v//vn`, 3:
    /// `v/vt/vn`), with relative indices, polygons of 3-6 corners, materials switched, groups,
    /// comments, blank lines, tabs and CRLF line ends sprinkled in.
    fn generate(seed: u64, faces: usize, format: u64) -> String {
        let mut r = Rng(seed);
        let mut s = String::from("# generated\nmtllib lib.mtl\n");
        let (mut nv, mut nt, mut nn) = (0usize, 0usize, 0usize);
        for f in 0..faces {
            // New vertices now and then, so that faces refer backwards across pieces.
            while nv < 8 || r.below(3) == 0 {
                let sep = if r.below(10) == 0 { "\t" } else { " " };
                s += &format!("v{sep}{} {} {}\n", r.float(), r.float(), r.float());
                nv += 1;
                if format & 1 == 1 {
                    s += &format!("vt {} {}\n", r.float(), r.float());
                    nt += 1;
                }
                if format & 2 == 2 {
                    s += &format!("vn {} {} {}\n", r.float(), r.float(), r.float());
                    nn += 1;
                }
            }
            match r.below(40) {
                0 => s += &format!("usemtl {}\n", NAMES[r.below(3) as usize]),
                1 => s += "usemtl unknown\n",
                2 => s += &format!("g part{f}\n"),
                3 => s += "o thing\ns 1\n",
                4 => s += "\n# a comment\n",
                _ => {}
            }
            let corners = 3 + if r.below(4) == 0 { r.below(4) as usize } else { 0 };
            s += "f";
            for _ in 0..corners {
                let idx = |r: &mut Rng, count: usize| -> String {
                    let i = r.below(count.min(50) as u64) as usize;
                    if r.below(2) == 0 {
                        format!("-{}", i + 1)
                    } else {
                        format!("{}", count - i)
                    }
                };
                let v = idx(&mut r, nv);
                s += &match format {
                    0 => format!(" {v}"),
                    1 => format!(" {v}/{}", idx(&mut r, nt)),
                    2 => format!(" {v}//{}", idx(&mut r, nn)),
                    _ => format!(" {v}/{}/{}", idx(&mut r, nt), idx(&mut r, nn)),
                };
            }
            s += if r.below(7) == 0 { " \r\n" } else { "\n" };
        }
        s
    }

    #[test]
    fn reads_what_tobj_reads() {
        for format in 0..4 {
            for (seed, faces) in [(1, 10), (2, 300), (3, 40_000)] {
                let text = generate(seed * 10 + format, faces, format);
                let fast = via_fast(&text);
                assert!(!fast.is_empty());
                assert_eq!(fast, via_tobj(&text), "format {format}, seed {seed}, {faces} faces");
            }
        }
    }

    /// Each triangle's face line, as the parallel reader records it across its pieces, is the
    /// line a plain scan of the text finds (faces of 3 to 6 corners, pieces of a megabyte).
    #[test]
    fn face_lines_are_the_text_s_across_pieces() {
        for (seed, faces) in [(5, 300), (6, 60_000)] {
            let text = generate(seed, faces, 3);
            assert!(faces < 1000 || text.len() > 2 * PIECE, "more than one piece");
            let mesh = parse(&text).expect("the fast reader").mesh;
            let scanned = face_runs(&text);
            let tris: usize = mesh.groups.iter().map(|g| g.tris.len()).sum();
            // By hand: the k-th triangle's face is the line of the f statement it came from.
            let mut by_hand = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let mut w = line.split_whitespace();
                if w.next() == Some("f") {
                    by_hand.extend(std::iter::repeat_n(i as u32 + 1, w.count() - 2));
                }
            }
            assert_eq!(by_hand.len(), tris);
            for (k, &line) in by_hand.iter().enumerate() {
                assert_eq!(face_line(&mesh.faces, k as u32), Some(line), "triangle {k}");
                assert_eq!(face_line(&scanned, k as u32), Some(line), "triangle {k}, scanned");
            }
            assert_eq!(face_line(&mesh.faces, tris as u32), None);
        }
    }

    /// Generated files with random damage (bytes replaced by OBJ-ish characters, deleted, lines
    /// doubled): whenever this reader accepts one, tobj reads the same triangles, corner positions
    /// and materials. (Texture coordinates and normals are left out here: where a damaged file
    /// mixes corner formats in one model, tobj drops them for the whole model, this reader per
    /// triangle.)
    #[test]
    fn what_it_accepts_of_damaged_files_tobj_reads_the_same() {
        let strip = |v: Vec<Resolved>| v.into_iter().map(|(p, _, _, m)| (p, m)).collect::<Vec<_>>();
        let mut accepted = 0;
        for seed in 0..400u64 {
            let mut r = Rng(seed ^ 0xA5A5_5A5A);
            let mut text = generate(seed, 60, seed % 4).into_bytes();
            for _ in 0..1 + r.below(4) {
                let at = r.below(text.len() as u64) as usize;
                match r.below(3) {
                    0 => {
                        let pick = b" /-0123456789\n\tvfl#.e+";
                        text[at] = pick[r.below(pick.len() as u64) as usize];
                    }
                    1 => {
                        text.remove(at);
                    }
                    _ => {
                        let start = text[..at].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
                        let end =
                            text[at..].iter().position(|&b| b == b'\n').map_or(text.len(), |i| at + i + 1);
                        let line = text[start..end].to_vec();
                        text.splice(end..end, line);
                    }
                }
            }
            let text = String::from_utf8(text).expect("ASCII stays UTF-8");
            if parse(&text).is_none() {
                continue;
            }
            accepted += 1;
            assert_eq!(strip(via_fast(&text)), strip(via_tobj(&text)), "seed {seed}:\n{text}");
        }
        assert!(accepted > 100, "only {accepted} damaged files accepted: too few to mean anything");
    }

    #[test]
    fn pieces_cover_the_text_at_line_ends() {
        let text = generate(7, 100_000, 3);
        let pieces = pieces(&text);
        assert!(pieces.len() > 3, "{} bytes in {} pieces", text.len(), pieces.len());
        assert_eq!(pieces.concat(), text);
        assert!(pieces.iter().all(|p| p.ends_with('\n')));
    }

    #[test]
    fn weights_divide_and_names_are_the_rest_of_the_line() {
        let text = "mtllib lib.mtl\nv 2 4 6 2\nv 1 0 0\nv 0 1 0\nusemtl  red \nf 1 2 3\n";
        assert_eq!(via_fast(text), via_tobj(text));
        let p = parse(text).expect("reads");
        assert_eq!(p.mesh.positions[0], [1.0, 2.0, 3.0]);
        assert_eq!(p.mesh.groups[0].usemtl.as_deref(), Some("red"));
    }

    #[test]
    fn leaves_to_tobj_what_it_is_not_sure_of() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for bad in [
            "v 1 2\n",
            "v 1 2 3 0\n",
            "v 1 2 3 0.5 0.5 0.5\n",
            "v 1 2 3 4 5\n",
            "vt 0.5\n",
            "vn 1 2\n",
            "v x 0 0\n",
            "f 1 2\n",
            "f\n",
            "f 0 1 2\n",
            "f 1 2 9\n",
            "f 1 2 -4\n",
            "f 1/1 2/1 3/1\n",
            "f 1/2/3/4 1 2\n",
            "f a b c\n",
            "l 1 2\n",
            "usemtl\n",
            "mtllib a.mtl\nmtllib b.mtl\n",
        ] {
            let text = format!("{tri}{bad}");
            assert!(parse(&text).is_none(), "should leave {bad:?} to tobj");
        }
        // A face before the vertex it names is left to tobj as well.
        assert!(parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").is_none());
        assert!(parse(tri).is_some());
    }
}
