//! Scenes: the render model (`Scene`), how it is assembled (`SceneBuilder`), and the readers of scene
//! files that feed it (`file` mirrors the TOML text, `build` checks it and resolves names to ids).
//!
//! The scene file model is not the render model: the file holds names, optional values and spans;
//! the render model holds ids, resolved coefficients and a built BVH.

pub mod build;
pub mod error;
pub mod file;
pub mod files;
pub mod mesh;
pub mod mtl;
pub mod nff;
pub mod obj;
pub mod overrides;

pub use error::{SceneError, Source};
pub use files::Files;

use crate::accel::{Accel, Hit};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::geometry::{Cone, Ray, Shape, Sphere, Triangle};
use crate::light::Light;
use crate::material::Material;
use glam::{Vec3, Vec3A};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Largest image side accepted, and largest pixel count: a film of 2^27 pixels already takes 2 GiB.
pub const MAX_IMAGE_SIDE: u32 = 65536;
pub const MAX_PIXELS: u64 = 1 << 27;
/// Largest number of samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 65536;
/// The deepest ray tree traced; a larger `max_depth` is capped, with a warning. POV-Ray caps its
/// `max_trace_level` at the same 256. Deeper trees change nothing visible (each level's weight is
/// a product of `kr`, `kt` ≤ 1), but between two perfect mirrors they cost one ray per level per
/// pixel: 10^6 levels would be 10^6 rays a pixel.
pub const MAX_DEPTH: u32 = 256;

/// Where eye rays go through the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// One ray through each pixel centre (`samples` must be 1).
    Centre,
    /// `samples` rays per pixel, stratified and jittered, averaged with equal weights.
    Stratified,
    /// The SPD procedure: one ray through each pixel corner, `(W+1)·(H+1)` rays, each pixel the
    /// mean of its four corners (`samples` must be 1).
    Corners,
}

impl Sampling {
    /// What `--samples N` asks for: the pixel centre for one, stratified for more.
    pub fn for_samples(n: u32) -> Sampling {
        if n == 1 {
            Sampling::Centre
        } else {
            Sampling::Stratified
        }
    }
}

/// The `[image]` settings, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSettings {
    pub width: u32,
    pub height: u32,
    /// Rays per pixel; 1 is one ray through the pixel centre.
    pub samples: u32,
    pub sampling: Sampling,
    /// Secondary rays spawned at depth k are traced only while k < max_depth.
    pub max_depth: u32,
    /// The colour of rays that hit nothing.
    pub background: Rgb,
    /// The layers to render besides the beauty.
    pub aov: crate::aov::AovSet,
    /// Render only this window of the image (a region render); `None` for all of it.
    pub crop: Option<Window>,
}

/// A window of pixels: columns `x0..x1`, rows `y0..y1` (half-open, 0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
}

impl Window {
    /// `X0,X1,Y0,Y1`, checked against a `width × height` image.
    pub fn parse(s: &str, width: u32, height: u32) -> Result<Window, String> {
        let v: Vec<u32> = s
            .split(',')
            .map(|t| t.trim().parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("expected X0,X1,Y0,Y1 (four whole numbers), not \"{s}\""))?;
        let [x0, x1, y0, y1] = v[..] else {
            return Err(format!("expected X0,X1,Y0,Y1 (four whole numbers), not \"{s}\""));
        };
        let w = Window { x0, x1, y0, y1 };
        w.check(width, height)?;
        Ok(w)
    }

    pub fn check(&self, width: u32, height: u32) -> Result<(), String> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 || self.x1 > width || self.y1 > height {
            return Err(format!(
                "window {},{},{},{} is empty or outside the {width}x{height} image",
                self.x0, self.x1, self.y0, self.y1
            ));
        }
        Ok(())
    }

    /// Tile `i` of `n`: the image cut into `n` horizontal bands of whole rows, band `i` (0-based)
    /// being rows `floor(i·H/n)..floor((i+1)·H/n)`.
    pub fn band(i: u32, n: u32, width: u32, height: u32) -> Result<Window, String> {
        if n == 0 || i >= n || n > height {
            return Err(format!("tile {i}/{n}: need 0 <= I < N <= the image height ({height})"));
        }
        let y = |k: u32| (k as u64 * height as u64 / n as u64) as u32;
        Ok(Window { x0: 0, x1: width, y0: y(i), y1: y(i + 1) })
    }
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            width: 640,
            height: 480,
            samples: 1,
            sampling: Sampling::Centre,
            max_depth: 5,
            background: Rgb::ZERO,
            aov: crate::aov::AovSet::default(),
            crop: None,
        }
    }
}

/// The `[image]` value that a failed check is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageField {
    Width,
    Height,
    Samples,
}

impl ImageSettings {
    /// Caps `max_depth` at [`MAX_DEPTH`]; the warning says so.
    pub fn cap_depth(&mut self) -> Option<String> {
        (self.max_depth > MAX_DEPTH).then(|| {
            let w = format!("max_depth {} is more than glint traces: capped at {MAX_DEPTH}", self.max_depth);
            self.max_depth = MAX_DEPTH;
            w
        })
    }

    /// Checks the limits; the message says which value is wrong and why.
    pub fn validate(&self) -> Result<(), (ImageField, String)> {
        for (field, name, v) in
            [(ImageField::Width, "width", self.width), (ImageField::Height, "height", self.height)]
        {
            if v == 0 || v > MAX_IMAGE_SIDE {
                return Err((
                    field,
                    format!("image {name} must be between 1 and {MAX_IMAGE_SIDE} pixels, not {v}"),
                ));
            }
        }
        let pixels = self.width as u64 * self.height as u64;
        if pixels > MAX_PIXELS {
            let msg = format!(
                "image of {}x{} = {pixels} pixels is larger than the limit of {MAX_PIXELS} pixels",
                self.width, self.height
            );
            return Err((ImageField::Width, msg));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err((
                ImageField::Samples,
                format!("samples must be between 1 and {MAX_SAMPLES}, not {}", self.samples),
            ));
        }
        if self.samples != 1 && self.sampling != Sampling::Stratified {
            let mode = if self.sampling == Sampling::Corners { "corners" } else { "centre" };
            return Err((
                ImageField::Samples,
                format!(
                    "sampling \"{mode}\" takes one ray per point: samples must be 1, not {}",
                    self.samples
                ),
            ));
        }
        Ok(())
    }
}

/// Per-primitive shading data beside the shape: material id, and indices of optional vertex
/// normals and texture coordinates (`NONE` when absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimInfo {
    pub material: u32,
    pub normals: u32,
    pub uvs: u32,
}

pub const NONE: u32 = u32::MAX;

/// The geometry at a hit, as shading needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// The hit point, on the surface (not `o + t·d`, which drifts off it).
    pub p: Vec3A,
    /// The outward unit geometric normal (sphere: away from the centre; triangle: the winding normal).
    pub ng: Vec3A,
    /// The unit shading normal, on the same side as `ng`.
    pub ns: Vec3A,
    /// Texture coordinates; on spheres and cones `[0, 0]` where the material uses none.
    pub uv: [f32; 2],
    pub material: u32,
}

/// A mesh that instances place: its triangles in its own space, with their shading data.
#[derive(Clone, Debug, Default)]
pub struct MeshGeom {
    pub shapes: Vec<Shape>,
    pub prims: Vec<PrimInfo>,
    pub normals: Vec<[Vec3; 3]>,
    pub uvs: Vec<[[f32; 2]; 3]>,
}

/// One placed copy of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstanceInfo {
    pub mesh: u32,
    pub to_world: glam::Affine3A,
    /// The inverse transpose of the linear part: how normals go to the world.
    pub normal_to_world: glam::Mat3A,
    /// A material for every face of this copy, instead of the mesh's own.
    pub material: Option<u32>,
}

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
}

/// The render model: everything resolved, the BVH built.
pub struct Scene {
    pub image: ImageSettings,
    pub camera: Camera,
    /// `Ia`.
    pub ambient: Rgb,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// How many shapes the scene has (its own, not those of instanced meshes): primitive ids
    /// below this are shapes, from it on instances. The shapes themselves live in the BVH only
    /// ([`Accel::shape_at`], [`Scene::shapes`]), in its order, so that a 1M-triangle mesh is held
    /// once, not twice.
    pub shape_count: usize,
    pub prims: Vec<PrimInfo>,
    pub normals: Vec<[Vec3; 3]>,
    pub uvs: Vec<[[f32; 2]; 3]>,
    pub accel: Accel,
    /// Meshes placed by instances (a file used by several entries), and the instances; instance
    /// `k` is primitive `shapes.len() + k` of the BVH.
    pub meshes: Vec<MeshGeom>,
    pub instances: Vec<InstanceInfo>,
    /// Image textures, linear.
    pub textures: Vec<crate::texture::Texture>,
    /// How many mesh files were read (each once, however many entries use it).
    pub meshes_read: usize,
    /// Things the reader accepted but the user should hear about.
    pub warnings: Vec<String>,
}

/// How long reading took, split as the statistics report it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadTimes {
    pub parse: Duration,
    pub build: Duration,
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
    /// The scene's own primitives (a mesh used once is flattened in here).
    top: MeshGeom,
    pub warnings: Vec<String>,
    default_material: Option<u32>,
    textures: Vec<crate::texture::Texture>,
    texture_ids: std::collections::HashMap<std::path::PathBuf, u32>,
    /// OBJ files already read, by (path, with its MTL, the MTL given).
    pub(crate) mesh_cache: std::collections::HashMap<MeshKey, std::rc::Rc<mesh::LoadedObj>>,
    /// How many OBJ files were read (each once, however many entries use it).
    pub meshes_read: usize,
    pub meshes: Vec<MeshGeom>,
    pub instances: Vec<InstanceInfo>,
    /// The gate every referenced file is read through.
    pub(crate) files: Files,
    /// Referenced files the gate refused, with their locations: these fail the load.
    pub(crate) denied: Vec<String>,
}

pub(crate) type MeshKey = (std::path::PathBuf, bool, Option<std::path::PathBuf>);

impl SceneBuilder {
    pub fn new(camera: Camera) -> Self {
        SceneBuilder {
            image: ImageSettings::default(),
            camera,
            ambient: Rgb::ZERO,
            materials: Vec::new(),
            lights: Vec::new(),
            top: MeshGeom::default(),
            warnings: Vec::new(),
            default_material: None,
            textures: Vec::new(),
            texture_ids: std::collections::HashMap::new(),
            mesh_cache: std::collections::HashMap::new(),
            meshes_read: 0,
            meshes: Vec::new(),
            instances: Vec::new(),
            files: Files::default(),
            denied: Vec::new(),
        }
    }

    /// The id of the texture in `path`, read on first use only.
    pub fn texture(&mut self, path: &Path) -> Result<u32, String> {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if let Some(&id) = self.texture_ids.get(&key) {
            return Ok(id);
        }
        let t = crate::texture::Texture::load(path, &self.files)?;
        self.textures.push(t);
        let id = (self.textures.len() - 1) as u32;
        self.texture_ids.insert(key, id);
        Ok(id)
    }

    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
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

    /// Builds the BVH and hands over the finished scene.
    pub fn finish(mut self) -> Scene {
        // The OBJ files as tobj read them are not needed any more: free them before the BVH build
        // allocates (peak memory for a 1M-triangle OBJ measured 505 MB before, 472 MB after).
        self.mesh_cache.clear();
        let mesh_shapes: Vec<&[Shape]> = self.meshes.iter().map(|m| &m.shapes[..]).collect();
        let placed: Vec<crate::accel::Instance> = self
            .instances
            .iter()
            .map(|i| crate::accel::Instance { mesh: i.mesh, to_world: i.to_world })
            .collect();
        let accel = Accel::build_with_instances(&self.top.shapes, &mesh_shapes, &placed);
        Scene {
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
            meshes_read: self.meshes_read,
            warnings: self.warnings,
        }
    }
}

/// The surface of a triangle at barycentrics `(b1, b2)`, with its optional vertex normals and
/// texture coordinates looked up in `normals` and `uvs`.
fn triangle_surface(
    t: &Triangle,
    info: PrimInfo,
    normals: &[[Vec3; 3]],
    uvs: &[[[f32; 2]; 3]],
    b1: f32,
    b2: f32,
) -> Surface {
    let p = t.point_at(b1, b2);
    let ng = t.cross().normalize();
    let b0 = 1.0 - b1 - b2;
    let ns = match normals.get(info.normals as usize) {
        None => ng,
        Some(n) => {
            let n = n.map(Vec3A::from);
            let ns = (b0 * n[0] + b1 * n[1] + b2 * n[2]).normalize_or(ng);
            if ns.dot(ng) < 0.0 {
                -ns
            } else {
                ns
            }
        }
    };
    let uv = match uvs.get(info.uvs as usize) {
        None => [b1, b2],
        Some(w) => [b0 * w[0][0] + b1 * w[1][0] + b2 * w[2][0], b0 * w[0][1] + b1 * w[1][1] + b2 * w[2][1]],
    };
    Surface { p, ng, ns, uv, material: info.material }
}

impl Scene {
    /// The surface geometry at a hit of `ray`.
    pub fn surface(&self, hit: &Hit, ray: &Ray) -> Surface {
        if hit.sub != crate::accel::NO_SUB {
            return self.instance_surface(hit);
        }
        let info = self.prims[hit.prim as usize];
        let Some(shape) = self.accel.shape_at(hit) else {
            // Not a hit of this scene's BVH (a caller's own query): nothing sensible to shade.
            return Surface {
                p: ray.at(hit.t),
                ng: -ray.dir,
                ns: -ray.dir,
                uv: [0.0; 2],
                material: info.material,
            };
        };
        let uses_uv = self.materials.get(info.material as usize).is_some_and(Material::uses_uv);
        match shape {
            Shape::Sphere(s) => {
                // Project back onto the sphere: o + t·d is off it by the rounding of t.
                let dir = (ray.at(hit.t) - s.center).normalize_or(Vec3A::Y);
                let p = s.center + s.radius * dir;
                Surface {
                    p,
                    ng: dir,
                    ns: dir,
                    uv: if uses_uv { s.uv_at(p) } else { [0.0; 2] },
                    material: info.material,
                }
            }
            Shape::Triangle(t) => triangle_surface(&t, info, &self.normals, &self.uvs, hit.b1, hit.b2),
            Shape::Cone(c) => {
                let (p, n) = c.surface_at(ray.at(hit.t));
                Surface {
                    p,
                    ng: n,
                    ns: n,
                    uv: if uses_uv { c.uv_at(p) } else { [0.0; 2] },
                    material: info.material,
                }
            }
        }
    }

    /// A hit inside an instance: the mesh triangle's surface, taken to the world. Normals go by the
    /// inverse transpose, which keeps them outward under mirroring too.
    fn instance_surface(&self, hit: &Hit) -> Surface {
        let inst = &self.instances[hit.prim as usize - self.shape_count];
        let mesh = &self.meshes[inst.mesh as usize];
        let info = mesh.prims[hit.sub as usize];
        let Shape::Triangle(t) = mesh.shapes[hit.sub as usize] else {
            // Meshes hold triangles only.
            return Surface {
                p: Vec3A::ZERO,
                ng: Vec3A::Y,
                ns: Vec3A::Y,
                uv: [0.0; 2],
                material: info.material,
            };
        };
        let s = triangle_surface(&t, info, &mesh.normals, &mesh.uvs, hit.b1, hit.b2);
        let ng = (inst.normal_to_world * s.ng).normalize_or(Vec3A::Y);
        let ns = (inst.normal_to_world * s.ns).normalize_or(ng);
        Surface {
            p: inst.to_world.transform_point3a(s.p),
            ng,
            ns: if ns.dot(ng) < 0.0 { -ns } else { ns },
            uv: s.uv,
            material: inst.material.unwrap_or(s.material),
        }
    }

    /// The material of primitive `prim` (and, inside an instance, its triangle `sub`).
    pub fn material_of(&self, prim: u32, sub: u32) -> u32 {
        if sub == crate::accel::NO_SUB {
            return self.prims[prim as usize].material;
        }
        let inst = &self.instances[prim as usize - self.shape_count];
        inst.material.unwrap_or(self.meshes[inst.mesh as usize].prims[sub as usize].material)
    }

    /// The scene's own shapes in the caller's order (a copy, from the BVH; shapes with
    /// non-finite bounds, which the BVH leaves out, are missing).
    pub fn shapes(&self) -> Vec<Shape> {
        self.accel.shapes().into_iter().map(|(_, s)| s).collect()
    }

    /// Bytes the render model holds: geometry (inside the BVH, in its order),
    /// per-primitive shading data, vertex normals and texture coordinates, the BVH, meshes and
    /// textures. Capacities, not lengths: what was allocated.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        // Shading data per primitive; the scene's own shapes are counted inside the BVH.
        let shading = |prims: &Vec<PrimInfo>, normals: &Vec<[Vec3; 3]>, uvs: &Vec<[[f32; 2]; 3]>| {
            prims.capacity() * size_of::<PrimInfo>()
                + normals.capacity() * size_of::<[Vec3; 3]>()
                + uvs.capacity() * size_of::<[[f32; 2]; 3]>()
        };
        shading(&self.prims, &self.normals, &self.uvs)
            + self
                .meshes
                .iter()
                .map(|m| m.shapes.capacity() * size_of::<Shape>() + shading(&m.prims, &m.normals, &m.uvs))
                .sum::<usize>()
            + self.accel.memory_bytes()
            + self.textures.iter().map(|t| t.texel_count() * size_of::<Rgb>()).sum::<usize>()
            + self.materials.capacity() * size_of::<Material>()
            + self.instances.capacity() * size_of::<InstanceInfo>()
    }

    /// Primitives by kind: (spheres, triangles, cones and cylinders); an instanced mesh's triangles
    /// count once per instance.
    pub fn primitive_counts(&self) -> (usize, usize, usize) {
        let mut n = (0, 0, 0);
        for i in &self.instances {
            n.1 += self.meshes[i.mesh as usize].shapes.len();
        }
        for s in self.accel.shape_iter() {
            match s {
                Shape::Sphere(_) => n.0 += 1,
                Shape::Triangle(_) => n.1 += 1,
                Shape::Cone(_) => n.2 += 1,
            }
        }
        n
    }
}

/// The formats of scene files, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Toml,
    Nff,
    /// A bare Wavefront OBJ: framed automatically.
    Obj,
}

impl Format {
    /// `.nff` files are NFF; everything else is read as a glint TOML scene.
    pub fn of(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("nff") => Format::Nff,
            Some(e) if e.eq_ignore_ascii_case("obj") => Format::Obj,
            _ => Format::Toml,
        }
    }
}

/// The scene file's text (a leading byte-order mark dropped).
fn read_scene_text(path: &Path) -> Result<String, SceneError> {
    Files::default()
        .read_text(path)
        .map_err(|e| SceneError::whole(&path.display().to_string(), format!("cannot read scene file: {e}")))
}

/// How a scene file is loaded, beyond its path.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `--set PATH=VALUE` overrides (TOML scenes only).
    pub sets: Vec<String>,
    /// For a bare OBJ: the MTL to use instead of the file's own `mtllib`.
    pub mtl: Option<PathBuf>,
    /// `--restrict-paths`: every file the scene references must lie inside the scene's folder.
    pub restrict_paths: bool,
}

/// Reads and builds a scene file (TOML, NFF or a bare OBJ, by extension), timing the two phases.
pub fn load(path: &Path, opts: &LoadOptions) -> Result<(Scene, LoadTimes), SceneError> {
    let label = path.display().to_string();
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let files = if opts.restrict_paths {
        Files::restricted(folder).map_err(|e| SceneError::whole(&label, e))?
    } else {
        Files::default()
    };
    let format = Format::of(path);
    if opts.mtl.is_some() && format != Format::Obj {
        return Err(SceneError::whole("--mtl", "applies to a bare .obj scene only"));
    }
    if format == Format::Obj {
        if !opts.sets.is_empty() {
            return Err(SceneError::whole("--set", "overrides apply to TOML scenes only"));
        }
        return load_obj_with(path, opts.mtl.as_deref(), &files);
    }
    let text = read_scene_text(path)?;
    if format == Format::Nff {
        if !opts.sets.is_empty() {
            return Err(SceneError::whole("--set", "overrides apply to TOML scenes only"));
        }
        return load_nff_str(&text, &label);
    }
    if opts.sets.is_empty() {
        load_toml_with(&text, &label, folder, &files)
    } else {
        // The file alone first, so that its own errors point into it.
        load_toml_with(&text, &label, folder, &files)?;
        apply_overrides(&text, &label, folder, &opts.sets, &files)
    }
}

/// Reads and builds a scene file with the default options.
pub fn load_file(path: &Path) -> Result<(Scene, LoadTimes), SceneError> {
    load(path, &LoadOptions::default())
}

/// A bare OBJ as a scene: its MTL materials (`mtl` instead of the file's own mtllib if given), or
/// a neutral grey plastic without one; a camera framing its bounds from a three-quarter view
/// (front right, above), a key and a fill light at infinity, some ambient light, a neutral grey
/// background.
pub fn load_obj_file(path: &Path, mtl: Option<&Path>) -> Result<(Scene, LoadTimes), SceneError> {
    load_obj_with(path, mtl, &Files::default())
}

/// [`load_obj_file`], reading the OBJ and what it references through `files`.
pub fn load_obj_with(
    path: &Path,
    mtl: Option<&Path>,
    files: &Files,
) -> Result<(Scene, LoadTimes), SceneError> {
    let label = path.display().to_string();
    let t0 = Instant::now();
    let placeholder = Camera::look_at(Vec3A::Z, Vec3A::ZERO, Vec3A::Y, 35.0)
        .ok_or_else(|| SceneError::whole(&label, "cannot set up a camera"))?;
    let mut b = SceneBuilder::new(placeholder);
    b.files = files.clone();
    let obj = mesh::cached_obj(path, true, mtl, &mut b)
        .map_err(|e| SceneError::whole(&label, format!("cannot load mesh: {e}")))?;
    // No MTL named at all: a neutral grey plastic for every face.
    let material = (!obj.mtl_named).then(|| {
        b.add_material(Material {
            ka: Rgb::splat(0.6),
            kd: Rgb::splat(0.6),
            ks: Rgb::splat(0.3),
            n: 40.0,
            highlight: crate::shade::Highlight::Blinn,
            ..Material::default()
        })
    });
    let default = if material.is_none() && obj.needs_default() { b.default_material() } else { 0 };
    let stats = mesh::add_triangles(&obj, &glam::Affine3A::IDENTITY, material, default, &mut b);
    // The read file is not needed any more: `finish` frees the cache's copy before the BVH build.
    drop(obj);
    if stats.dropped > 0 {
        b.warnings.push(format!("{label}: dropped {} degenerate triangle(s)", stats.dropped));
    }
    let (lo, hi) = crate::accel::bounds(&b.top.shapes)
        .ok_or_else(|| SceneError::whole(&label, "the mesh has no triangles to render"))?;
    let aspect = b.image.width as f32 / b.image.height as f32;
    b.camera = auto_camera(lo, hi, aspect)
        .ok_or_else(|| SceneError::whole(&label, "the mesh's bounds are not finite"))?;
    b.ambient = Rgb::splat(0.12);
    b.image.background = Rgb::splat(0.18);
    b.lights.push(Light::Directional {
        direction: -Vec3A::new(-0.6, 1.0, 0.8).normalize(),
        intensity: Rgb::splat(0.85),
    });
    b.lights.push(Light::Directional {
        direction: -Vec3A::new(1.0, 0.3, 0.4).normalize(),
        intensity: Rgb::splat(0.3),
    });
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let scene = b.finish();
    Ok((scene, LoadTimes { parse, build: t1.elapsed() }))
}

/// The camera of a bare OBJ: from the front right and above (a three-quarter view), a 35°
/// vertical field of view, as close as shows the whole box `lo..hi` in an image of `aspect`
/// (width / height) with a margin. `None` if the box is not finite.
pub fn auto_camera(lo: Vec3A, hi: Vec3A, aspect: f32) -> Option<Camera> {
    let center = (lo + hi) * 0.5;
    let fov = 35.0f32;
    let view = Vec3A::new(0.8, 0.55, 1.2).normalize();
    let d = framing_distance(lo, hi, view, fov, aspect);
    Camera::look_at(center + d * view, center, Vec3A::Y, fov)
}

/// How far from the centre of the box `lo..hi`, along `view` (unit, from the centre towards the
/// eye), a camera with vertical field of view `fov` degrees sees all eight corners within the
/// middle 1/1.08 of an image of `aspect`, both ways. Fitting the corners rather than the
/// bounding sphere frames flat models as well as round ones: a 1M-triangle height field filled
/// 11% of a 640 × 480 frame inside its bounding sphere.
fn framing_distance(lo: Vec3A, hi: Vec3A, view: Vec3A, fov: f32, aspect: f32) -> f32 {
    let center = (lo + hi) * 0.5;
    let forward = -view;
    let right = forward.cross(Vec3A::Y).normalize();
    let up = right.cross(forward);
    let tan_v = (fov.to_radians() * 0.5).tan() / 1.08;
    let tan_h = tan_v * if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
    let size = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let mut d = 0.0f32;
    for c in crate::geometry::box_corners(lo, hi) {
        let r = c - center;
        // The corner's depth in front of the eye is `d - r·view`; it fits when its offsets
        // across the view are at most `tan` times that depth.
        let need = (r.dot(right).abs() / tan_h).max(r.dot(up).abs() / tan_v);
        d = d.max(r.dot(view) + need);
    }
    // Never inside the box, whatever its shape.
    d.max(size)
}

/// Applies overrides to a TOML scene text that already loads, checking after each one.
pub fn apply_overrides(
    text: &str,
    label: &str,
    base: &Path,
    sets: &[String],
    files: &Files,
) -> Result<(Scene, LoadTimes), SceneError> {
    let mut doc: toml::Table =
        toml::from_str(text).map_err(|e| SceneError::whole(label, format!("cannot read scene file: {e}")))?;
    let parsed = sets.iter().map(|s| overrides::parse(s)).collect::<Result<Vec<_>, _>>()?;
    let mut result = None;
    for o in &parsed {
        overrides::apply(&mut doc, o)?;
        let modified = toml::to_string(&doc).map_err(|e| SceneError::whole("--set", e.to_string()))?;
        let loaded = load_toml_with(&modified, label, base, files).map_err(|e| {
            let len = o.text.chars().count().saturating_sub(o.value_col - 1);
            SceneError::at("--set", 1, o.value_col, format!("{} (in {})", e.message, o.text), &o.text, len)
        })?;
        result = Some(loaded);
    }
    result.ok_or_else(|| SceneError::whole("--set", "no override"))
}

/// Reads and builds an NFF scene from text; `label` names it in errors.
pub fn load_nff_str(text: &str, label: &str) -> Result<(Scene, LoadTimes), SceneError> {
    let src = Source { file: label, text };
    let t0 = Instant::now();
    let builder = nff::parse(&src)?;
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let scene = builder.finish();
    Ok((scene, LoadTimes { parse, build: t1.elapsed() }))
}

/// Reads and builds a TOML scene from text; `label` names it in errors, `base` is where relative
/// mesh paths start.
pub fn load_toml_str(text: &str, label: &str, base: &Path) -> Result<(Scene, LoadTimes), SceneError> {
    load_toml_with(text, label, base, &Files::default())
}

/// [`load_toml_str`], reading referenced files through `files`.
pub fn load_toml_with(
    text: &str,
    label: &str,
    base: &Path,
    files: &Files,
) -> Result<(Scene, LoadTimes), SceneError> {
    let src = Source { file: label, text };
    let t0 = Instant::now();
    let def = build::parse(&src)?;
    let parse = t0.elapsed();
    let t1 = Instant::now();
    let scene = build::build(def, &src, base, files)?;
    Ok((scene, LoadTimes { parse, build: t1.elapsed() }))
}

/// The built-in default scene: a recreation of Whitted's 1980 picture (`scenes/whitted.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/whitted.toml");
/// The name the default scene goes by in messages and default output names.
pub const DEFAULT_SCENE_NAME: &str = "whitted.toml";
