//! Mesh files: Wavefront OBJ, read by glint's parallel reader ([`super::reader`]), or by tobj
//! (triangulated, one index per vertex) for what that reader leaves to it, with their MTL
//! materials, and PLY ([`super::ply`]) in the same form; transformed into the scene, degenerate
//! triangles dropped and counted. A file used by
//! several `[[mesh]]` entries is read once; each entry transforms it anew.

use super::guard::{guarded, tobj_options};
use super::obj::mtl;
use super::obj::reader::{self as obj, ObjMesh};
use crate::geometry::Triangle;
use crate::scene::builder::{SceneBuilder, TriangleSink};
use crate::scene::model::MeshGeom;
use glam::{Affine3A, Vec3A};
use std::cell::RefCell;
use std::collections::HashMap;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// What loading a mesh did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshStats {
    pub triangles: usize,
    /// Triangles with zero area or a non-finite vertex, after the transform.
    pub dropped: usize,
}

/// An OBJ file as read, kept for further entries that use it.
pub struct LoadedObj {
    pub mesh: ObjMesh,
    /// Material ids by the MTL's material index, when the file's (or the given) MTL was read.
    pub materials: Vec<u32>,
    /// For faces with no `usemtl`: the given MTL's first material, else none.
    pub first: Option<u32>,
    /// An MTL was named (given, or by the file's `mtllib`), whether or not it could be read.
    pub mtl_named: bool,
}

impl LoadedObj {
    /// Whether some faces have no material of their own (and take the default).
    pub(crate) fn needs_default(&self) -> bool {
        self.first.is_none()
            && self.mesh.groups.iter().any(|g| g.material.and_then(|i| self.materials.get(i)).is_none())
    }
}

/// Whether `path` names a PLY file (by its extension, in any case); every other mesh is OBJ.
pub fn is_ply(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ply"))
}

/// Reads an OBJ (or a PLY: [`super::ply`], which has no materials) and, unless `with_mtl` is false, its MTL: `mtl` names one explicitly, else the
/// file's own `mtllib` is used. A missing or unreadable MTL, and `usemtl` names it lacks, are
/// warnings with file and line, and those faces get the default material.
pub fn read_obj(
    path: &Path,
    with_mtl: bool,
    mtl: Option<&Path>,
    b: &mut SceneBuilder,
) -> Result<LoadedObj, String> {
    // Reading and building a mesh takes a measured multiple of its text: refuse what cannot fit
    // before reading a byte.
    let len = b.files().len(path)?;
    let factor = if is_ply(path) {
        crate::limits::PLY_BYTES_PER_FILE_BYTE
    } else {
        crate::limits::OBJ_BYTES_PER_TEXT_BYTE
    };
    crate::limits::check_memory(
        &format!("a mesh of {}", crate::limits::human(len)),
        len.saturating_mul(factor),
    )?;
    if is_ply(path) {
        let label = path.display().to_string();
        let ply = super::ply::read(&b.files().read(path)?)?;
        if ply.dropped > 0 {
            b.warn(format!("{label}: dropped {} face(s) of fewer than three corners", ply.dropped));
        }
        return Ok(LoadedObj { mesh: ply.mesh, materials: Vec::new(), first: None, mtl_named: false });
    }
    let text = b.files().read_text(path)?;
    let label = path.display().to_string();
    let dir = path.parent().unwrap_or(Path::new("."));
    let opts = tobj_options();
    // tobj asks for the MTL while it reads the OBJ; glint's own reader prepares it (tobj's panics
    // on some valid files), and the parse is kept to add its materials afterwards.
    let parsed: RefCell<Option<(PathBuf, Result<mtl::Parsed, String>)>> = RefCell::new(None);
    let explicit = mtl.map(Path::to_path_buf);
    let files = b.files().clone();
    let denied: RefCell<Vec<String>> = RefCell::new(Vec::new());
    let loader = |name: &Path| -> tobj::MTLLoadResult {
        if !with_mtl {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let p = match &explicit {
            Some(p) => p.clone(),
            None => match files.resolve(dir, &name.to_string_lossy()) {
                Ok(p) => p,
                Err(e) => {
                    let line =
                        text.lines().position(|l| l.trim_start().starts_with("mtllib")).map_or(0, |i| i + 1);
                    denied.borrow_mut().push(format!("{label}:{line}: mtllib: {e}"));
                    return Err(tobj::LoadError::OpenFileFailed);
                }
            },
        };
        let r = mtl::parse(&p, &files);
        let out = match &r {
            // tobj resolves `usemtl` names through this map.
            Ok(m) => Ok((
                m.materials.clone(),
                m.materials.iter().enumerate().map(|(i, mm)| (mm.name.clone(), i)).collect(),
            )),
            Err(_) => Err(tobj::LoadError::OpenFileFailed),
        };
        *parsed.borrow_mut() = Some((p, r));
        out
    };
    let (mesh, points, lines) = if let Some(fast) = obj::parse(&text) {
        // The same MTL as tobj would ask for: the given one, else the file's own.
        let lib = if explicit.is_some() {
            Some(PathBuf::from("given.mtl"))
        } else {
            fast.mtllib.map(PathBuf::from)
        };
        let map = lib.and_then(|name| loader(&name).ok()).map(|(_, map)| map);
        let mut mesh = fast.mesh;
        for g in &mut mesh.groups {
            g.material = g.usemtl.as_ref().and_then(|n| map.as_ref()?.get(n).copied());
        }
        (mesh, fast.points, 0)
    } else {
        read_with_tobj(&text, &label, with_mtl && explicit.is_some(), &opts, loader)?
    };
    if points + lines > 0 {
        b.warn(format!(
            "{label}: dropped {points} point and {lines} line element(s): glint renders faces only"
        ));
    }
    let denied = denied.into_inner();
    if !denied.is_empty() {
        return Err(denied.join("; "));
    }
    let parsed = parsed.into_inner();
    let mut out = LoadedObj { mesh, materials: Vec::new(), first: None, mtl_named: parsed.is_some() };
    match parsed {
        Some((p, Ok(m))) => add_mtl(&mut out, &p, &m, explicit.is_some(), &text, &label, b)?,
        Some((p, Err(e))) => {
            let line = text.lines().position(|l| l.trim_start().starts_with("mtllib")).map_or(0, |i| i + 1);
            b.warn(format!(
                "{label}:{line}: mtllib: cannot read {}: {e}; the default material is used",
                p.display()
            ))
        }
        None => {}
    }
    Ok(out)
}

/// The OBJ text read by tobj, for what glint's own reader leaves to it: the mesh and the counts
/// of point and line elements. `l` statements are blanked: tobj parses them as faces, so a
/// three-point polyline became a triangle. An MTL given explicitly (`given`) applies even when the
/// OBJ names none: a mtllib line is prepended and the file's own are blanked. Lines are blanked,
/// not removed, so that line numbers stay.
fn read_with_tobj(
    text: &str,
    label: &str,
    given: bool,
    opts: &tobj::LoadOptions,
    loader: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> Result<(ObjMesh, usize, usize), String> {
    let mut for_tobj = String::with_capacity(text.len() + 32);
    if given {
        for_tobj.push_str("mtllib given.mtl\n");
    }
    let (mut points, mut lines) = (0, 0);
    for line in text.lines() {
        let key = line.split_whitespace().next();
        points += usize::from(key == Some("p"));
        lines += usize::from(key == Some("l"));
        let blank = key == Some("l") || given && key == Some("mtllib");
        for_tobj.push_str(if blank { "" } else { line });
        for_tobj.push('\n');
    }
    let (models, _) =
        guarded("OBJ (tobj)", || tobj::load_obj_buf(&mut BufReader::new(for_tobj.as_bytes()), opts, loader))?
            .map_err(|e| match locate(text, &e) {
                Some((line, col)) => format!("{label}:{line}:{col}: {e}"),
                None => format!("{e}"),
            })?;
    let mut mesh = ObjMesh::from_tobj(&models);
    // tobj says nothing of lines: the faces' are scanned from the text here, on this slow path.
    mesh.faces = obj::face_runs(text);
    Ok((mesh, points, lines))
}

/// The MTL `m` read from `path` onto the scene and the read OBJ `out`: its materials by index,
/// the first one for faces without `usemtl` when the MTL was given (`explicit`), and a warning
/// for each `usemtl` name it lacks, with its line.
fn add_mtl(
    out: &mut LoadedObj,
    path: &Path,
    m: &mtl::Parsed,
    explicit: bool,
    text: &str,
    label: &str,
    b: &mut SceneBuilder,
) -> Result<(), String> {
    let p = path;
    let lib = mtl::add(m, p.parent().unwrap_or(Path::new(".")), b);
    let denied = b.take_denied();
    if !denied.is_empty() {
        return Err(denied.join("; "));
    }
    out.materials = m.materials.iter().map(|mm| lib.ids.get(&mm.name).copied().unwrap_or(0)).collect();
    if explicit {
        out.first = lib.first;
    }
    // `usemtl` names the library lacks, with their lines.
    for (i, line) in text.lines().enumerate() {
        if let Some(name) = line.trim().strip_prefix("usemtl ") {
            if !lib.ids.contains_key(name.trim()) {
                b.warn(format!(
                    "{label}:{}: usemtl \"{}\" is not in {}: the default material is used",
                    i + 1,
                    name.trim(),
                    p.display()
                ));
            }
        }
    }
    Ok(())
}

/// Where in the OBJ text tobj's error is (tobj names no place): the first statement that breaks
/// the rule behind that error, as line and column.
fn locate(text: &str, err: &tobj::LoadError) -> Option<(usize, usize)> {
    use tobj::LoadError as E;
    let num = |w: &str| w.parse::<f32>().is_ok();
    // Is this statement (key, its words) the kind the error is about, and broken?
    let broken = |key: &str, words: &[&str]| -> Option<usize> {
        let first_bad = |n: usize| {
            words.iter().take(n).position(|w| !num(w)).or((words.len() < n).then_some(words.len()))
        };
        match (err, key) {
            (E::PositionParseError | E::ScalingByZeroError | E::ColorParseError, "v") => {
                let extra = &words[words.len().min(3)..];
                first_bad(3).or(match extra.len() {
                    0 | 3 => None,
                    1 => (!extra[0].parse::<f32>().is_ok_and(|w| w != 0.0)).then_some(3),
                    _ => Some(3),
                })
            }
            (E::TexcoordParseError, "vt") => first_bad(2),
            (E::NormalParseError, "vn") => first_bad(3),
            (E::FaceParseError, "f" | "l") => words.iter().position(|w| {
                let parts: Vec<&str> = w.split('/').collect();
                parts.len() > 3 || parts.iter().any(|p| !p.is_empty() && p.parse::<isize>().is_err())
            }),
            (E::InvalidPolygon, "f") => words.is_empty().then_some(0),
            _ => None,
        }
    };
    if matches!(err, E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds) {
        return locate_bad_index(text);
    }
    for (i, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        let Some(key) = it.next() else { continue };
        let words: Vec<&str> = it.collect();
        if let Some(k) = broken(key, &words) {
            // The column of the offending word, or just after the last one when one is missing.
            let col = match words.get(k) {
                Some(w) => col_of(line, w),
                None => line.trim_end().chars().count() + 1,
            };
            return Some((i + 1, col));
        }
    }
    None
}

/// The 1-based column, in characters, of `word`, a slice of `line`.
fn col_of(line: &str, word: &str) -> usize {
    let byte = (word.as_ptr() as usize).saturating_sub(line.as_ptr() as usize).min(line.len());
    line.get(..byte).map_or(1, |p| p.chars().count() + 1)
}

/// The line and column of the first face index that names no vertex (tobj reports such an
/// index without a place): 0, beyond the file's count, or relative (negative) beyond the count so
/// far.
fn locate_bad_index(text: &str) -> Option<(usize, usize)> {
    let total = |key: &str| text.lines().filter(|l| l.split_whitespace().next() == Some(key)).count() as i64;
    let totals = [total("v"), total("vt"), total("vn")];
    let mut seen = [0i64; 3];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => seen[0] += 1,
            Some("vt") => seen[1] += 1,
            Some("vn") => seen[2] += 1,
            Some("f") => {
                for w in words {
                    for (k, part) in w.split('/').enumerate().take(3) {
                        let Ok(idx) = part.parse::<i64>() else { continue };
                        let bad = idx == 0 || idx > totals[k] || (idx < 0 && -idx > seen[k]);
                        if bad {
                            return Some((i + 1, col_of(line, w)));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// What makes two uses of a mesh file the same mesh: the file, whether its own MTL gives the
/// materials, and the MTL named instead of the file's own.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct MeshKey {
    pub path: PathBuf,
    pub with_mtl: bool,
    pub mtl: Option<PathBuf>,
}

impl MeshKey {
    pub fn new(path: &Path, with_mtl: bool, mtl: Option<&Path>) -> MeshKey {
        let path = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        MeshKey { path, with_mtl, mtl: mtl.map(Path::to_path_buf) }
    }
}

/// The OBJ files a scene has read, each once (per choice of MTL). Dropped before the BVH build:
/// the files as read are not needed by then, and the build allocates.
#[derive(Default)]
pub struct MeshCache(HashMap<MeshKey, Rc<LoadedObj>>);

/// The OBJ at `path` as read once per scene (per choice of MTL).
pub fn cached_obj(
    path: &Path,
    with_mtl: bool,
    mtl: Option<&Path>,
    cache: &mut MeshCache,
    b: &mut SceneBuilder,
) -> Result<Rc<LoadedObj>, String> {
    let key = MeshKey::new(path, with_mtl, mtl);
    if let Some(o) = cache.0.get(&key) {
        return Ok(o.clone());
    }
    let t = std::time::Instant::now();
    let o = Rc::new(read_obj(path, with_mtl, mtl, b)?);
    b.mesh_read(t.elapsed());
    // Each triangle's face line, for explain: the reader knows it, the file is not read again.
    b.face_lines(&path.display().to_string(), &o.mesh.faces);
    cache.0.insert(key, o.clone());
    Ok(o)
}

/// Adds an OBJ's triangles, transformed by `transform`, with `material` for every face, or else
/// the materials of its MTL. Vertex normals, when the file has them, give smooth shading; texture
/// coordinates are kept. The file is read once per scene (per MTL choice).
pub fn load_obj(
    path: &Path,
    transform: &Affine3A,
    material: Option<u32>,
    mtl: Option<&Path>,
    cache: &mut MeshCache,
    b: &mut SceneBuilder,
) -> Result<MeshStats, String> {
    let obj = cached_obj(path, material.is_none(), mtl, cache, b)?;
    let default = if material.is_none() && obj.needs_default() { b.default_material() } else { 0 };
    Ok(add_triangles(&obj, transform, material, default, b))
}

/// Reads the OBJ once into a mesh of its own (untransformed) for instances to place; returns its
/// id. Faces take their MTL materials (an instance may override them all).
pub fn load_obj_mesh(
    path: &Path,
    with_mtl: bool,
    mtl: Option<&Path>,
    cache: &mut MeshCache,
    (b, file): (&mut SceneBuilder, u32),
) -> Result<(u32, MeshStats), String> {
    let obj = cached_obj(path, with_mtl, mtl, cache, b)?;
    let default = if obj.needs_default() { b.default_material() } else { 0 };
    let mut geom = MeshGeom::default();
    let stats = add_triangles(&obj, &Affine3A::IDENTITY, None, default, &mut geom);
    Ok((b.add_mesh(geom, file), stats))
}

/// `f` of the three corners, in `order`, when it gives all three.
fn all3<T>(order: [usize; 3], f: impl Fn(usize) -> Option<T>) -> Option<[T; 3]> {
    Some([f(order[0])?, f(order[1])?, f(order[2])?])
}

/// The triangles of a read OBJ into `sink`, transformed.
pub(crate) fn add_triangles(
    obj: &LoadedObj,
    transform: &Affine3A,
    material: Option<u32>,
    default: u32,
    sink: &mut dyn TriangleSink,
) -> MeshStats {
    let linear = transform.matrix3;
    // Normals transform by the inverse transpose; a mirroring transform flips the winding, which
    // is undone so that the geometric normal stays outward.
    let normal_m = linear.inverse().transpose();
    let mirrored = linear.determinant() < 0.0;
    let mut stats = MeshStats::default();
    let mesh = &obj.mesh;
    let vertex =
        |i: u32| mesh.positions.get(i as usize).map(|&p| transform.transform_point3a(Vec3A::from(p)));
    sink.reserve(mesh.groups.iter().map(|g| g.tris.len()).sum());
    for g in &mesh.groups {
        let mat = material
            .or_else(|| g.material.and_then(|i| obj.materials.get(i).copied()))
            .or(obj.first)
            .unwrap_or(default);
        for tri in &g.tris {
            stats.triangles += 1;
            let mut order = [0, 1, 2];
            if mirrored {
                order.swap(1, 2);
            }
            let Some([p0, p1, p2]) = all3(order, |k| vertex(tri.p[k])) else {
                stats.dropped += 1;
                continue;
            };
            // Smooth shading where all three corners have a normal; a normal that is zero or
            // non-finite after the transform makes the face flat instead.
            let normals = all3(order, |k| mesh.normals.get(tri.n[k] as usize))
                .map(|ns| ns.map(|&n| (normal_m * Vec3A::from(n)).normalize_or_zero()))
                .filter(|ns| ns.iter().all(|n| n.is_finite() && *n != Vec3A::ZERO));
            let uvs = all3(order, |k| mesh.texcoords.get(tri.t[k] as usize).copied());
            if !sink.add_triangle(Triangle::new(p0, p1, p2), normals, uvs, mat) {
                stats.dropped += 1;
            }
        }
    }
    stats
}
