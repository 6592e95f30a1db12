//! Where each primitive and material of a scene was defined, for `glint explain`: runs of
//! primitives, each from one place of one file (a TOML entry, an NFF line, a mesh file), and a
//! mesh file's faces' lines.

/// A place in a scene's files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Place {
    /// Index into [`Sources::files`].
    pub file: u32,
    /// 1-based; 0 where the file alone is known (a mesh's triangles).
    pub line: u32,
    pub col: u32,
}

/// The primitives from `first` on, up to the next run's, were defined at `place`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Run {
    first: u32,
    place: Place,
}

/// The places of a scene's primitives (16 bytes a run: one run an entry of the file).
#[derive(Clone, Debug, Default)]
pub struct Sources {
    pub files: Vec<String>,
    runs: Vec<Run>,
    /// The place of each mesh that instances place, by mesh id.
    pub meshes: Vec<Place>,
    /// Mesh files some of whose triangles were dropped (degenerate): their triangles no longer
    /// count the file's faces one for one.
    pub inexact: Vec<u32>,
    /// The lines of each mesh file's faces, as its reader found them.
    pub faces: Vec<(u32, Vec<FaceRun>)>,
}

/// Where a primitive was defined: a place, and for a mesh's triangle its index among the
/// mesh's triangles (in file order) where that still counts the file's faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Origin {
    pub place: Place,
    pub triangle: Option<u32>,
}

impl Sources {
    /// The id of file `name`, added on first use.
    pub fn file(&mut self, name: &str) -> u32 {
        match self.files.iter().position(|f| f == name) {
            Some(i) => i as u32,
            None => {
                self.files.push(name.to_string());
                (self.files.len() - 1) as u32
            }
        }
    }

    /// The primitives added from `first` on come from `place`.
    pub fn run(&mut self, first: usize, place: Place) {
        if let Some(last) = self.runs.last_mut().filter(|r| r.first as usize == first) {
            last.place = place;
        } else {
            self.runs.push(Run { first: first as u32, place });
        }
    }

    /// Mesh `id` (placed by instances) comes from file `file`.
    pub fn mesh(&mut self, id: u32, file: u32) {
        let id = id as usize;
        if self.meshes.len() <= id {
            self.meshes.resize(id + 1, Place { file, line: 0, col: 0 });
        }
        self.meshes[id] = Place { file, line: 0, col: 0 };
    }

    /// Where primitive `prim` of the scene's own was defined.
    pub fn of_prim(&self, prim: u32) -> Option<Origin> {
        let k = self.runs.partition_point(|r| r.first <= prim).checked_sub(1)?;
        let Run { first, place } = self.runs[k];
        Some(Origin { place, triangle: self.triangle(place, prim - first) })
    }

    /// Where triangle `sub` of mesh `mesh` (placed by instances) was defined.
    pub fn of_mesh(&self, mesh: u32, sub: u32) -> Option<Origin> {
        let place = *self.meshes.get(mesh as usize)?;
        Some(Origin { place, triangle: self.triangle(place, sub) })
    }

    /// The triangle's index in its mesh file, for a mesh file whose triangles are its faces'.
    fn triangle(&self, place: Place, index: u32) -> Option<u32> {
        (place.line == 0 && !self.inexact.contains(&place.file)).then_some(index)
    }

    /// Where a primitive was defined, as `FILE:LINE:COL`: for a mesh's triangle its face's line,
    /// where the reader knew it.
    pub fn describe_origin(&self, origin: Origin) -> String {
        let file = origin.place.file;
        let faces = self.faces.iter().find(|(f, _)| *f == file).map(|(_, r)| r);
        match (origin.triangle, faces) {
            (Some(k), Some(runs)) => match face_line(runs, k) {
                Some(line) => {
                    format!("{}:{line}:1", self.files.get(file as usize).map_or("?", |f| f.as_str()))
                }
                None => self.describe(origin.place),
            },
            _ => self.describe(origin.place),
        }
    }

    /// `FILE:LINE:COL` (or `FILE` where the line is not known).
    pub fn describe(&self, p: Place) -> String {
        let file = self.files.get(p.file as usize).map_or("?", |f| f.as_str());
        match p.line {
            0 => file.to_string(),
            line => format!("{file}:{line}:{}", p.col),
        }
    }
}

/// The starts of a text's lines, to turn byte offsets into places without a scan from the start
/// each time (a TOML file of a million spheres has a million entries).
/// One edit of a text: the bytes `start..start + old` became `new` bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Splice {
    pub start: usize,
    pub old: usize,
    pub new: usize,
}

/// Maps a byte offset of a text after `splices` (applied in order) back to the text before
/// them: an offset inside an edit goes to where the edit began.
pub fn original_offset(splices: &[Splice], mut offset: usize) -> usize {
    for s in splices.iter().rev() {
        if offset >= s.start + s.new {
            offset = offset - s.new + s.old;
        } else if offset > s.start {
            offset = s.start;
        }
    }
    offset
}

/// Lines of a text, to turn byte offsets into lines and columns: of the text parsed, or of the
/// text before edits where the text parsed is an edited copy (a scene with `--set` written in).
pub struct Lines<'a> {
    text: &'a str,
    starts: Vec<usize>,
    splices: Vec<Splice>,
}

impl<'a> Lines<'a> {
    pub fn new(text: &'a str) -> Self {
        let starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Lines { text, starts, splices: Vec::new() }
    }

    /// Offsets of `text` after `splices` told as places of `text` before them.
    pub fn before(original: &'a str, splices: Vec<Splice>) -> Self {
        Lines { splices, ..Lines::new(original) }
    }

    /// The 1-based line and column (in characters) of byte `offset`.
    pub fn at(&self, offset: usize) -> (u32, u32) {
        let offset = original_offset(&self.splices, offset).min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let col = self.text.get(start..offset).map_or(1, |s| s.chars().count() + 1);
        (line as u32, col as u32)
    }
}

/// `faces` faces of `per_face` triangles each, on consecutive lines from `line` (1-based), their
/// triangles from `tri` on: how `glint explain` names a mesh triangle's face without reading the
/// file again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaceRun {
    pub tri: u32,
    pub line: u32,
    pub per_face: u32,
    pub faces: u32,
}

/// Adds a face of `per_face` triangles on `line`, its first triangle `tri`, to `runs`.
pub(crate) fn add_face(runs: &mut Vec<FaceRun>, tri: usize, line: usize, per_face: usize) {
    let (tri, line, per_face) = (tri as u32, line as u32, per_face as u32);
    if let Some(r) = runs.last_mut() {
        if r.per_face == per_face && r.line + r.faces == line && r.tri + r.faces * per_face == tri {
            r.faces += 1;
            return;
        }
    }
    runs.push(FaceRun { tri, line, per_face, faces: 1 });
}

/// The line of triangle `k`'s face, from `runs`.
pub fn face_line(runs: &[FaceRun], k: u32) -> Option<u32> {
    let r = runs[..runs.partition_point(|r| r.tri <= k)].last()?;
    let face = (k - r.tri) / r.per_face.max(1);
    (face < r.faces).then_some(r.line + face)
}
