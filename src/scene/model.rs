//! The render model: everything a render needs, resolved (ids, not names; coefficients, not
//! optional keys) and the BVH built. What a reader had to say about its file is not part of it.

use super::settings::RenderSettings;
use crate::accel::{Accel, Hit, NO_SUB};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::geometry::{Ray, Shape, Triangle};
use crate::light::Light;
use crate::material::Material;
use crate::texture::Texture;
use glam::{Vec3, Vec3A};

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

/// The render model, what is rendered: geometry, materials, lights, camera, background;
/// everything resolved, the BVH built. How it is rendered is a [`RenderSettings`] beside it.
pub struct Scene {
    pub camera: Camera,
    /// The box an automatic camera frames (a bare mesh's, a glTF file's without a camera): the
    /// camera is made again for the image's shape ([`Scene::camera_for`]).
    pub framing: Option<(Vec3A, Vec3A)>,
    /// What rays that hit nothing see.
    pub background: Rgb,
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
    pub textures: Vec<Texture>,
    /// Where each primitive was defined.
    pub sources: super::sources::Sources,
    /// Each material's name.
    pub material_names: Vec<String>,
}

/// The surface of a triangle at barycentrics `(b1, b2)`, with its optional vertex normals and
/// texture coordinates looked up in `normals` and `uvs`.
#[inline]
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
    /// The camera for an image of `settings`' shape: the scene's, or where it frames its box
    /// automatically, that camera made for the shape.
    pub fn camera_for(&self, settings: &RenderSettings) -> Camera {
        let aspect = settings.width as f32 / settings.height as f32;
        self.framing.and_then(|(lo, hi)| Camera::framing(lo, hi, aspect)).unwrap_or(self.camera)
    }

    /// The surface geometry at a hit of `ray`.
    pub fn surface(&self, hit: &Hit, ray: &Ray) -> Surface {
        if hit.sub != NO_SUB {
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

    /// Where primitive `prim` (triangle `sub` of an instanced mesh) was defined.
    pub fn origin_of(&self, prim: u32, sub: u32) -> Option<super::sources::Origin> {
        if sub == NO_SUB {
            self.sources.of_prim(prim)
        } else {
            let inst = self.instances.get((prim as usize).wrapping_sub(self.shape_count))?;
            self.sources.of_mesh(inst.mesh, sub)
        }
    }

    /// The material of primitive `prim` (and, inside an instance, its triangle `sub`).
    pub fn material_of(&self, prim: u32, sub: u32) -> u32 {
        if sub == NO_SUB {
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

    /// The bounds of everything the scene renders: its own shapes and every instance's mesh
    /// (the box of the mesh's box corners, placed); `None` for an empty scene.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        let own = crate::accel::bounds(&self.shapes());
        let placed = self.instances.iter().filter_map(|i| {
            let (lo, hi) = crate::accel::bounds(&self.meshes.get(i.mesh as usize)?.shapes)?;
            let corners = crate::geometry::box_corners(lo, hi).map(|c| i.to_world.transform_point3a(c));
            Some(corners.iter().fold((corners[0], corners[0]), |(a, b), &c| (a.min(c), b.max(c))))
        });
        own.into_iter().chain(placed).reduce(|(a0, a1), (b0, b1)| (a0.min(b0), a1.max(b1)))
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
