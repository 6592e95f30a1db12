//! Assembling a scene: every format's reader hands checked values to one [`SceneBuilder`], which
//! names materials and textures by id, triangulates polygons, and builds the BVH at the end.

use super::files::Files;
use super::model::{InstanceInfo, MeshGeom, PrimInfo, Scene, NONE};
use super::settings::ImageSettings;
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

/// Assembles a `Scene` from already-checked values; readers of every format share it.
pub struct SceneBuilder {
    pub image: ImageSettings,
    pub camera: Camera,
    pub ambient: Rgb,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Where a BVH of the same geometry may be kept from an earlier load.
    pub reuse: Option<super::reuse::Reuse>,
    /// The scene's own primitives (a mesh used once is flattened in here).
    pub(crate) top: MeshGeom,
    pub warnings: Vec<String>,
    /// What the file holds, in words, for `glint check` (glTF's nodes, instances, cameras).
    pub summary: Vec<String>,
    default_material: Option<u32>,
    textures: Vec<Texture>,
    texture_ids: HashMap<PathBuf, u32>,
    /// How many OBJ files were read (each once, however many entries use it).
    pub meshes_read: usize,
    /// The time spent reading mesh files, which the statistics count as parsing.
    pub read_time: std::time::Duration,
    pub meshes: Vec<MeshGeom>,
    pub instances: Vec<InstanceInfo>,
    /// Whether the scene named its sampling (see [`BuildNotes::sampling_given`]).
    pub sampling_given: bool,
    /// The gate every referenced file is read through.
    pub(crate) files: Files,
    /// Referenced files the gate refused, with their locations: these fail the load.
    pub(crate) denied: Vec<String>,
    /// Where the primitives were defined.
    pub sources: Sources,
    /// Each material's name, as `glint explain` shows it.
    pub material_names: Vec<String>,
}

/// What a reader had to say beside the scene it built.
#[derive(Clone, Debug, Default)]
pub struct BuildNotes {
    /// Things the reader accepted but the user should hear about.
    pub warnings: Vec<String>,
    /// What the file holds, in words (see [`SceneBuilder::summary`]).
    pub summary: Vec<String>,
    /// How many mesh files were read (each once, however many entries use it).
    pub meshes_read: usize,
    /// The time spent reading them.
    pub read_time: std::time::Duration,
    /// The scene names its sampling (the `sampling` key): `--samples` then keeps it, and is held
    /// to the same rule as the file's own `samples`. Otherwise `--samples` picks the sampling
    /// (the pixel centre for 1, stratified for more), replacing a default such as NFF's corners.
    pub sampling_given: bool,
    /// The BVH was one kept from an earlier load of the same geometry ([`super::Reuse`]).
    pub bvh_reused: bool,
}

impl SceneBuilder {
    pub fn new(camera: Camera) -> Self {
        SceneBuilder {
            image: ImageSettings::default(),
            camera,
            ambient: Rgb::ZERO,
            materials: Vec::new(),
            lights: Vec::new(),
            reuse: None,
            top: MeshGeom::default(),
            warnings: Vec::new(),
            summary: Vec::new(),
            default_material: None,
            textures: Vec::new(),
            texture_ids: HashMap::new(),
            meshes_read: 0,
            read_time: std::time::Duration::ZERO,
            meshes: Vec::new(),
            instances: Vec::new(),
            sampling_given: false,
            files: Files::default(),
            denied: Vec::new(),
            sources: Sources::default(),
            material_names: Vec::new(),
        }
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

    /// Builds the BVH and hands over the finished scene, with what the reader had to say.
    pub fn finish(self) -> (Scene, BuildNotes) {
        let mesh_shapes: Vec<&[Shape]> = self.meshes.iter().map(|m| &m.shapes[..]).collect();
        let placed: Vec<Instance> =
            self.instances.iter().map(|i| Instance { mesh: i.mesh, to_world: i.to_world }).collect();
        let build = || Accel::build_with_instances(&self.top.shapes, &mesh_shapes, &placed);
        let (accel, bvh_reused) = match &self.reuse {
            Some(r) => r.accel(super::reuse::geometry_key(&self.top.shapes, &mesh_shapes, &placed), build),
            None => (build(), false),
        };
        let notes = BuildNotes {
            warnings: self.warnings,
            summary: self.summary,
            meshes_read: self.meshes_read,
            read_time: self.read_time,
            sampling_given: self.sampling_given,
            bvh_reused,
        };
        let scene = Scene {
            image: self.image,
            camera: self.camera,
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
        (scene, notes)
    }
}
