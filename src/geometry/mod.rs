//! Shapes and their ray intersections: analytic spheres, open cones and cylinders, watertight
//! triangles, and polygons cut into triangles. Nothing here knows the BVH or the scene.

mod cone;
pub mod polygon;
mod ray;
mod shape;
mod sphere;
mod triangle;

pub(crate) use cone::cone_bound;
pub use cone::{Cone, MAX_PIECES, PIECE_COST};
pub use ray::{offset_ray_origin, Ray, ShapeHit};
pub use shape::{box_corners, intersect_in_order, Shape};
pub use sphere::Sphere;
pub(crate) use triangle::{by_axis_order, woop, INTERVAL_SLACK};
pub use triangle::{Triangle, WatertightRay};
