//! A BVH over shapes and instances: each instance a placed copy of a mesh whose own BVH
//! ([`ShapeBvh`]) is built once and shared by every copy. Rays are taken into the mesh's space
//! (`o' = M⁻¹o`, `d' = M⁻¹d`, the direction not renormalised, so that distances `t` stay those of
//! the world ray).

use super::bvh::{traversal_ray, Tree};
use super::hit::{take_nearest, Hit, Visit, NO_SUB, OTHER};
use super::leaf::Span;
use super::shapes::ShapeBvh;
use crate::geometry::{Ray, Shape, ShapeHit, WatertightRay};
use glam::Affine3A;

/// What the top-level BVH holds: a shape, or (the index of) an instance of a mesh. Kept to the
/// size of a shape, the instance's transform aside: with the transform inline the items grew by a
/// quarter and renders without any instance measured 7-8% slower.
#[derive(Clone, Copy, Debug)]
pub(super) enum Item {
    Shape(Shape),
    Instance(u32),
}

/// An instance as traversal needs it: its mesh (`None` for an empty one, never hit) and the
/// transform from the world into the mesh's space.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placed {
    pub mesh: u32,
    pub to_object: Affine3A,
}

#[derive(Debug)]
pub(super) struct InstancedBvh {
    pub tree: Tree,
    pub leaves: Vec<Span>,
    /// The items in BVH order, and the caller's index of each.
    pub items: Vec<Item>,
    pub ids: Vec<u32>,
    /// The meshes instances place (`None`: a mesh without triangles), and the instances.
    pub meshes: Vec<Option<ShapeBvh>>,
    pub placed: Vec<Placed>,
}

impl InstancedBvh {
    /// A ray taken into an instance's mesh space; the same `t` along it reaches the same point.
    #[inline]
    fn to_object(ray: &Ray, m: &Affine3A, tmax: f32) -> Ray {
        Ray {
            origin: m.transform_point3a(ray.origin),
            dir: m.transform_vector3a(ray.dir),
            tmin: ray.tmin,
            tmax,
        }
    }

    /// The mesh instance `k` places, if it can be hit.
    fn mesh_of(&self, k: u32) -> Option<(&Placed, &ShapeBvh)> {
        let p = &self.placed[k as usize];
        Some((p, self.meshes.get(p.mesh as usize)?.as_ref()?))
    }

    /// The nearest shape or instance along the ray; inside an instance `sub` is the mesh's
    /// triangle.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let w = WatertightRay::new(ray.dir);
        let intersect = |local: &Ray, k: usize| match &self.items[k] {
            Item::Shape(s) => s.intersect(local, &w).map(|h| (h, NO_SUB)),
            Item::Instance(i) => {
                let (p, mesh) = self.mesh_of(*i)?;
                let inner = Self::to_object(ray, &p.to_object, local.tmax);
                mesh.closest_hit(&inner).map(|h| (ShapeHit { t: h.t, b1: h.b1, b2: h.b2 }, h.prim))
            }
        };
        let mut best = None;
        self.tree.closest(&traversal_ray(ray), |leaf, tmax| {
            for k in self.leaves[leaf as usize].range() {
                let local = Ray { tmax: *tmax, ..*ray };
                if let Some((h, sub)) = intersect(&local, k as usize) {
                    let (slot, prim) = (OTHER | k, self.ids[k as usize]);
                    take_nearest(&mut best, tmax, Hit { prim, sub, t: h.t, b1: h.b1, b2: h.b2, slot });
                }
            }
        });
        best
    }

    /// Shows `visit` every blocker along the ray (its index and, inside an instance, the mesh's
    /// triangle), until it answers `Stop`; each instance asks its mesh.
    pub fn occluded_by(&self, ray: &Ray, visit: &mut dyn FnMut(u32, u32) -> Visit) -> bool {
        let w = WatertightRay::new(ray.dir);
        self.tree.any(&traversal_ray(ray), |leaf| {
            self.leaves[leaf as usize].range().any(|slot| match &self.items[slot as usize] {
                Item::Shape(s) => {
                    (0..s.crossings(ray, &w)).any(|_| visit(self.ids[slot as usize], NO_SUB) == Visit::Stop)
                }
                Item::Instance(k) => {
                    let top = self.ids[slot as usize];
                    let Some((p, mesh)) = self.mesh_of(*k) else { return false };
                    let inner = Self::to_object(ray, &p.to_object, ray.tmax);
                    mesh.occluded_by_at(&inner, &mut |sub, _, _| visit(top, sub))
                }
            })
        })
    }

    /// The shape at `slot` (`None` for an instance, or no slot of this BVH).
    pub fn shape_in(&self, slot: u32) -> Option<Shape> {
        if slot & OTHER == 0 {
            return None;
        }
        match self.items.get((slot & !OTHER) as usize) {
            Some(Item::Shape(s)) => Some(*s),
            _ => None,
        }
    }

    /// Every shape (not instance) with the caller's index of it, in BVH order; a cut cone's first
    /// piece stands for it, whole.
    pub fn shapes_with_ids(&self) -> impl Iterator<Item = (u32, Shape)> + '_ {
        self.ids.iter().zip(&self.items).filter_map(|(&id, item)| match *item {
            Item::Shape(Shape::Cone(c)) if c.piece > 0 => None,
            Item::Shape(Shape::Cone(c)) => Some((id, Shape::Cone(c.whole()))),
            Item::Shape(s) => Some((id, s)),
            Item::Instance(_) => None,
        })
    }

    /// Bytes held: the tree, leaves, items, ids, instances and the meshes they place.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.tree.memory_bytes()
            + self.leaves.capacity() * size_of::<Span>()
            + self.items.capacity() * size_of::<Item>()
            + self.ids.capacity() * size_of::<u32>()
            + self.placed.capacity() * size_of::<Placed>()
            + self.meshes.iter().flatten().map(ShapeBvh::memory_bytes).sum::<usize>()
    }
}
