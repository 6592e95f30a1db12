//! A BVH kept from one load for the next: frames of a sequence whose geometry does not move, or
//! a file loaded alone and then with its `--set`s, build it once. The BVH is a function of the
//! shapes, the meshes and the instances alone, so a load whose geometry hashes as the kept one's
//! takes the kept BVH instead of building it; materials, lights, the camera and the image are
//! built anew each time.

use super::model::Scene;
use crate::accel::{Accel, Instance};
use crate::geometry::Shape;
use std::sync::{Arc, Mutex, PoisonError};

/// What a load may take from the one before it; clones share it. `Default`: nothing kept yet.
#[derive(Clone, Debug, Default)]
pub struct Reuse(Arc<Mutex<Kept>>);

#[derive(Debug, Default)]
struct Kept {
    /// The geometry key of the last scene built with this `Reuse`.
    last: Option<u64>,
    /// A BVH handed back, with the key of the geometry it was built from.
    accel: Option<(u64, Accel)>,
}

impl Reuse {
    /// Hands a scene built with this `Reuse` back when done with it: its BVH is kept for the
    /// next load (the rest is dropped).
    pub fn keep(&self, scene: Scene) {
        let Scene { accel, .. } = scene;
        let mut k = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        k.accel = k.last.map(|key| (key, accel));
    }

    /// The kept BVH if it was built from geometry of `key` (and `true`), else `build`'s; noted
    /// as the last scene's geometry either way. A kept BVH of other geometry is dropped before
    /// `build` runs.
    pub(crate) fn accel(&self, key: u64, build: impl FnOnce() -> Accel) -> (Accel, bool) {
        let kept = {
            let mut k = self.0.lock().unwrap_or_else(PoisonError::into_inner);
            k.last = Some(key);
            k.accel.take()
        };
        match kept {
            Some((kept_key, accel)) if kept_key == key => (accel, true),
            other => {
                drop(other);
                (build(), false)
            }
        }
    }
}

/// A 64-bit hash of everything the BVH is built from: every shape's numbers, every mesh's, every
/// instance's mesh and transform, and their counts.
pub(crate) fn geometry_key(top: &[Shape], meshes: &[&[Shape]], instances: &[Instance]) -> u64 {
    let mut h = Hasher(0x243f_6a88_85a3_08d3);
    shapes(&mut h, top);
    h.word(meshes.len() as u64);
    for m in meshes {
        shapes(&mut h, m);
    }
    h.word(instances.len() as u64);
    for i in instances {
        h.word(i.mesh as u64);
        h.floats(&i.to_world.to_cols_array());
    }
    h.0
}

fn shapes(h: &mut Hasher, shapes: &[Shape]) {
    h.word(shapes.len() as u64);
    for s in shapes {
        match s {
            Shape::Sphere(s) => {
                h.word(1 | (s.inside_only as u64) << 8);
                h.floats(&[s.center.x, s.center.y, s.center.z, s.radius]);
            }
            Shape::Triangle(t) => {
                h.word(2);
                for p in &t.p {
                    h.floats(&p.to_array());
                }
            }
            Shape::Cone(c) => {
                h.word(3 | (c.inside_only as u64) << 8);
                h.floats(&c.base.to_array());
                h.floats(&c.axis.to_array());
                h.floats(&[c.height, c.base_radius, c.apex_radius]);
            }
        }
    }
}

/// A multiply-rotate hash over 64-bit words (not for adversaries: a scene does not attack its
/// own BVH).
struct Hasher(u64);

impl Hasher {
    #[inline]
    fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
    }

    #[inline]
    fn floats(&mut self, v: &[f32]) {
        for pair in v.chunks(2) {
            let lo = pair[0].to_bits() as u64;
            let hi = pair.get(1).map_or(0, |x| x.to_bits() as u64);
            self.word(lo | hi << 32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Sphere, Triangle};
    use glam::{Vec3, Vec3A};

    #[test]
    fn the_key_tells_geometry_apart() {
        let tri = |z: f32| Shape::Triangle(Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::new(0.0, 1.0, z)] });
        let a = [tri(0.0), Shape::Sphere(Sphere::new(Vec3A::ONE, 0.5))];
        let key = geometry_key(&a, &[], &[]);
        assert_eq!(key, geometry_key(&a, &[], &[]));
        assert_ne!(key, geometry_key(&[tri(1e-7), a[1]], &[], &[]));
        assert_ne!(key, geometry_key(&a[..1], &[], &[]));
        assert_ne!(key, geometry_key(&[a[1], a[0]], &[], &[]));
        assert_ne!(key, geometry_key(&a, &[&a[..1]], &[]));
    }

    #[test]
    fn a_kept_bvh_serves_the_same_geometry_only() {
        let r = Reuse::default();
        let mut built = 0;
        let _ = r.accel(7, || {
            built += 1;
            Accel::default()
        });
        r.0.lock().unwrap().accel = Some((7, Accel::default()));
        let _ = r.accel(7, || {
            built += 1;
            Accel::default()
        });
        assert_eq!(built, 1, "the same key takes the kept BVH");
        r.0.lock().unwrap().accel = Some((7, Accel::default()));
        let _ = r.accel(8, || {
            built += 1;
            Accel::default()
        });
        assert_eq!(built, 2, "another key builds");
        assert!(r.0.lock().unwrap().accel.is_none(), "and the kept one is gone");
    }
}
