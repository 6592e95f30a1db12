//! The brute-force twin of `Accel::closest_hit`: every shape tested, in the caller's order, the
//! nearest kept (an exact tie goes to the first, as the BVH's rule says).

use glint::accel::Hit;
use glint::geometry::{Ray, Shape, WatertightRay};

pub fn brute_force_closest(shapes: &[Shape], ray: &Ray) -> Option<Hit> {
    let w = WatertightRay::new(ray.dir);
    let mut r = *ray;
    let mut best = None;
    for (i, s) in shapes.iter().enumerate() {
        if let Some(h) = s.intersect(&r, &w) {
            r.tmax = h.t;
            best = Some(Hit::new(i as u32, h));
        }
    }
    best
}
