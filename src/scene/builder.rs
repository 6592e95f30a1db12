//! Assembling a scene: every format's reader hands checked values to one [`SceneBuilder`], which
//! names materials and textures by id, triangulates polygons, and builds the BVH at the end.

use super::files::Files;
use super::model::{InstanceInfo, MeshGeom, PrimInfo, Scene, NONE};
use super::report::LoadReport;
use super::settings::RenderSettings;
use super::sources::{Place, Sources};
use crate::accel::{Accel, Instance};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::geometry::{Cone, Shape, Sphere, Triangle};
use crate::light::Light;
use crate::material::Material;
use crate::texture::Texture;
use glam::{Vec3, Vec3A};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Where triangles go: the scene itself, or a mesh to be instanced.
pub trait TriangleSink {
    /// Adds a triangle; false (and nothing added) when it is degenerate.
    fn add_triangle(
        &mut self,
        tri: Triangle,
        normals: Option<[Vec3A; 3]>,
        uvs: Option<[[f32; 2]; 3]>,
        material: u32,
    ) -> bool;

    /// Room for `n` more triangles, so that a large mesh's arrays grow once instead of doubling
    /// (each doubling copies them and touches fresh pages).
    fn reserve(&mut self, n: usize);
}

impl TriangleSink for MeshGeom {
    fn add_triangle(
        &mut self,
        tri: Triangle,
        normals: Option<[Vec3A; 3]>,
        uvs: Option<[[f32; 2]; 3]>,
        material: u32,
    ) -> bool {
        if tri.is_degenerate() {
            return false;
        }
        let normals = normals.map_or(NONE, |n| {
            self.normals.push(n.map(Vec3::from));
            (self.normals.len() - 1) as u32
        });
        let uvs = uvs.map_or(NONE, |uv| {
            self.uvs.push(uv);
            (self.uvs.len() - 1) as u32
        });
        self.shapes.push(Shape::Triangle(tri));
        self.prims.push(PrimInfo { material, normals, uvs });
        true
    }

    fn reserve(&mut self, n: usize) {
        self.shapes.reserve(n);
        self.prims.reserve(n);
    }
}

impl TriangleSink for SceneBuilder {
    fn add_triangle(
        &mut self,
        tri: Triangle,
        normals: Option<[Vec3A; 3]>,
        uvs: Option<[[f32; 2]; 3]>,
        material: u32,
    ) -> bool {
        SceneBuilder::add_triangle(self, tri, normals, uvs, material)
    }

    fn reserve(&mut self, n: usize) {
        self.top.reserve(n);
    }
}

/// What became of a polygon handed to `SceneBuilder::add_polygon`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolygonOutcome {
    Added,
    /// Self-intersecting: triangulated as well as possible, perhaps covering area outside it.
    NotSimple,
    /// No area (fewer than three distinct vertices, collinear, non-finite): nothing added.
    Degenerate,
}

/// Assembles a `Scene` from already-checked values; readers of every format share it, through
/// its methods.
pub struct SceneBuilder {
    settings: RenderSettings,
    camera: Camera,
    /// The box an automatic camera frames, made again for the image's shape at render time.
    framing: Option<(Vec3A, Vec3A)>,
    background: Rgb,
    ambient: Rgb,
    materials: Vec<Material>,
    lights: Vec<Light>,
    /// Where a BVH of the same geometry may be kept from an earlier load.
    reuse: Option<super::reuse::Reuse>,
    /// The scene's own primitives (a mesh used once is flattened in here).
    top: MeshGeom,
    default_material: Option<u32>,
    textures: Vec<Texture>,
    texture_ids: HashMap<PathBuf, u32>,
    meshes: Vec<MeshGeom>,
    instances: Vec<InstanceInfo>,
    /// The gate every referenced file is read through.
    files: Files,
    /// Referenced files the gate refused, with their locations: these fail the load.
    denied: Vec<String>,
    /// Where the primitives were defined.
    sources: Sources,
    /// Each material's name, as `glint explain` shows it.
    material_names: Vec<String>,
    /// What the readers had to say, handed over with the scene.
    report: LoadReport,
}

impl SceneBuilder {
    /// A builder for a scene seen through `camera`, its referenced files read through `files`.
    pub fn new(camera: Camera, files: Files) -> Self {
        SceneBuilder {
            settings: RenderSettings::default(),
            camera,
            framing: None,
            background: Rgb::ZERO,
            ambient: Rgb::ZERO,
            materials: Vec::new(),
            lights: Vec::new(),
            reuse: None,
            top: MeshGeom::default(),
            default_material: None,
            textures: Vec::new(),
            texture_ids: HashMap::new(),
            meshes: Vec::new(),
            instances: Vec::new(),
            files,
            denied: Vec::new(),
            sources: Sources::default(),
            material_names: Vec::new(),
            report: LoadReport::default(),
        }
    }

    /// The file's render settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    pub fn settings_mut(&mut self) -> &mut RenderSettings {
        &mut self.settings
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// The camera frames the box `lo..hi` automatically: made for the image's shape when it is
    /// rendered (a bare mesh, a glTF file without a camera).
    pub fn frame(&mut self, lo: Vec3A, hi: Vec3A) -> Result<(), String> {
        let aspect = self.settings.width as f32 / self.settings.height as f32;
        self.camera = Camera::framing(lo, hi, aspect).ok_or("the scene's bounds are not finite")?;
        self.framing = Some((lo, hi));
        Ok(())
    }

    pub fn set_background(&mut self, c: Rgb) {
        self.background = c;
    }

    pub fn set_ambient(&mut self, ia: Rgb) {
        self.ambient = ia;
    }

    pub fn add_light(&mut self, l: Light) {
        self.lights.push(l);
    }

    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    pub fn set_reuse(&mut self, reuse: Option<super::reuse::Reuse>) {
        self.reuse = reuse;
    }

    /// The gate the scene's files are read through.
    pub fn files(&self) -> &Files {
        &self.files
    }

    /// A warning for the user.
    pub fn warn(&mut self, w: impl Into<String>) {
        self.report.warnings.push(w.into());
    }

    /// A line of what the file holds, for `glint check`.
    pub fn note(&mut self, line: impl Into<String>) {
        self.report.summary.push(line.into());
    }

    /// The scene names its sampling ([`LoadReport::sampling_given`]).
    pub fn sampling_given(&mut self, given: bool) {
        self.report.sampling_given = given;
    }

    /// A mesh file read, in `took`.
    pub fn mesh_read(&mut self, took: std::time::Duration) {
        self.report.read_time += took;
        self.report.meshes_read += 1;
    }

    /// A referenced file the gate refused; the load fails with it.
    pub fn deny(&mut self, why: String) {
        self.denied.push(why);
    }

    /// The refusals so far, taken.
    pub fn take_denied(&mut self) -> Vec<String> {
        std::mem::take(&mut self.denied)
    }

    /// The id of source file `name`, added on first use.
    pub fn source_file(&mut self, name: &str) -> u32 {
        self.sources.file(name)
    }

    /// Some triangles of source file `file` were dropped: its faces are not one a triangle any
    /// more (explain then names the file alone).
    pub fn inexact(&mut self, file: u32) {
        self.sources.inexact.push(file);
    }

    /// The lines of mesh file `name`'s faces, for `glint explain` to name a triangle's face.
    pub fn face_lines(&mut self, name: &str, runs: &[super::sources::FaceRun]) {
        if !runs.is_empty() {
            let file = self.sources.file(name);
            self.sources.faces.push((file, runs.to_vec()));
        }
    }

    /// Adds a mesh for instances to place, defined in source file `file`; its id.
    pub fn add_mesh(&mut self, geom: MeshGeom, file: u32) -> u32 {
        self.meshes.push(geom);
        let id = (self.meshes.len() - 1) as u32;
        self.sources.mesh(id, file);
        id
    }

    /// The primitives added from now on were defined at `place` (of file `file`, 1-based `line`
    /// and `col`; line 0 for the file alone).
    pub fn source(&mut self, file: u32, line: u32, col: u32) {
        self.sources.run(self.top.shapes.len(), Place { file, line, col });
    }

    /// Names material `id` (readers with names: TOML, MTL).
    pub fn name_material(&mut self, id: u32, name: &str) {
        if let Some(n) = self.material_names.get_mut(id as usize) {
            *n = name.to_string();
        }
    }

    /// The id of the texture in `path`, read on first use only.
    pub fn texture(&mut self, path: &Path) -> Result<u32, String> {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if let Some(&id) = self.texture_ids.get(&key) {
            return Ok(id);
        }
        let t = Texture::decode(&self.files.read(path)?)?;
        self.textures.push(t);
        let id = (self.textures.len() - 1) as u32;
        self.texture_ids.insert(key, id);
        Ok(id)
    }

    /// The id of the texture decoded from the bytes `read` gives, known by `key` (an image inside
    /// a glTF file), read on first use only.
    pub fn texture_from(
        &mut self,
        key: &str,
        read: impl FnOnce() -> Result<Vec<u8>, String>,
    ) -> Result<u32, String> {
        let key = PathBuf::from(key);
        if let Some(&id) = self.texture_ids.get(&key) {
            return Ok(id);
        }
        let t = Texture::decode(&read()?)?;
        self.textures.push(t);
        let id = (self.textures.len() - 1) as u32;
        self.texture_ids.insert(key, id);
        Ok(id)
    }

    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        self.material_names.push(format!("material {}", self.materials.len()));
        (self.materials.len() - 1) as u32
    }

    /// The id of `Material::default()`, added on first use.
    pub fn default_material(&mut self) -> u32 {
        match self.default_material {
            Some(id) => id,
            None => {
                let id = self.add_material(Material::default());
                self.default_material = Some(id);
                id
            }
        }
    }

    pub fn add_sphere(&mut self, center: Vec3A, radius: f32, inside_only: bool, material: u32) {
        self.top.shapes.push(Shape::Sphere(Sphere { center, radius, inside_only }));
        self.top.prims.push(PrimInfo { material, normals: NONE, uvs: NONE });
    }

    pub fn add_cone(&mut self, cone: Cone, material: u32) {
        self.top.shapes.push(Shape::Cone(cone));
        self.top.prims.push(PrimInfo { material, normals: NONE, uvs: NONE });
    }

    /// Places a copy of mesh `mesh` with `to_world`, optionally all in `material`.
    pub fn add_instance(&mut self, mesh: u32, to_world: glam::Affine3A, material: Option<u32>) {
        let normal_to_world = to_world.matrix3.inverse().transpose();
        self.instances.push(InstanceInfo { mesh, to_world, normal_to_world, material });
    }

    /// Adds a triangle; returns false (and adds nothing) when it is degenerate.
    pub fn add_triangle(
        &mut self,
        tri: Triangle,
        normals: Option<[Vec3A; 3]>,
        uvs: Option<[[f32; 2]; 3]>,
        material: u32,
    ) -> bool {
        self.top.add_triangle(tri, normals, uvs, material)
    }

    /// Adds a planar polygon (concave allowed), triangulated by ear clipping with each triangle in
    /// the polygon's winding; `normals`, when given, are per vertex.
    pub fn add_polygon(
        &mut self,
        verts: &[Vec3A],
        normals: Option<&[Vec3A]>,
        material: u32,
    ) -> PolygonOutcome {
        let (one, general);
        let (triangles, not_simple): (&[[usize; 3]], bool) = match <&[Vec3A; 3]>::try_from(verts) {
            // A triangle, the common case: `triangulate`'s answer without its buffers.
            Ok(three) => match crate::geometry::polygon::triangle(three) {
                None => return PolygonOutcome::Degenerate,
                Some(kept) => {
                    one = [[0, 1, 2]];
                    (&one[..kept as usize], false)
                }
            },
            Err(_) => match crate::geometry::polygon::triangulate(verts) {
                None => return PolygonOutcome::Degenerate,
                Some(t) => {
                    general = t;
                    (&general.triangles, general.not_simple)
                }
            },
        };
        for &[i, j, k] in triangles {
            let ns = normals.map(|n| [n[i], n[j], n[k]]);
            // A sliver from collinear vertices is skipped: it covers no area.
            self.add_triangle(Triangle::new(verts[i], verts[j], verts[k]), ns, None, material);
        }
        if not_simple {
            PolygonOutcome::NotSimple
        } else {
            PolygonOutcome::Added
        }
    }

    /// The bounds of everything added so far, instances placed; `None` where there is nothing.
    pub fn scene_bounds(&self) -> Option<(Vec3A, Vec3A)> {
        let mut all = crate::accel::bounds(&self.top.shapes).into_iter().collect::<Vec<_>>();
        for i in &self.instances {
            let Some((lo, hi)) =
                self.meshes.get(i.mesh as usize).and_then(|m| crate::accel::bounds(&m.shapes))
            else {
                continue;
            };
            let corners = crate::geometry::box_corners(lo, hi).map(|c| i.to_world.transform_point3a(c));
            let lo = corners.iter().fold(Vec3A::INFINITY, |a, &c| a.min(c));
            let hi = corners.iter().fold(Vec3A::NEG_INFINITY, |a, &c| a.max(c));
            all.push((lo, hi));
        }
        all.into_iter().reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// Builds the BVH and hands over the finished scene, the file's render settings and what the
    /// readers had to say.
    pub fn finish(self) -> (Scene, RenderSettings, LoadReport) {
        let mesh_shapes: Vec<&[Shape]> = self.meshes.iter().map(|m| &m.shapes[..]).collect();
        let placed: Vec<Instance> =
            self.instances.iter().map(|i| Instance { mesh: i.mesh, to_world: i.to_world }).collect();
        let build = || Accel::build_with_instances(&self.top.shapes, &mesh_shapes, &placed);
        let (accel, bvh_reused) = match &self.reuse {
            Some(r) => r.accel(super::reuse::geometry_key(&self.top.shapes, &mesh_shapes, &placed), build),
            None => (build(), false),
        };
        let mut report = self.report;
        report.bvh_reused = bvh_reused;
        let scene = Scene {
            camera: self.camera,
            framing: self.framing,
            background: self.background,
            ambient: self.ambient,
            materials: self.materials,
            lights: self.lights,
            shape_count: self.top.shapes.len(),
            prims: self.top.prims,
            normals: self.top.normals,
            uvs: self.top.uvs,
            accel,
            meshes: self.meshes,
            instances: self.instances,
            textures: self.textures,
            sources: self.sources,
            material_names: self.material_names,
        };
        (scene, self.settings, report)
    }
}
