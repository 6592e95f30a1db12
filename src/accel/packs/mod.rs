//! A leaf's primitives four to a pack (structure of arrays), each pack's test run on its four
//! lanes at once, every lane bit for bit the scalar test of `geometry`.

pub mod cone4;
pub mod sphere4;
pub mod tri4;

pub use cone4::Cone4;
pub use sphere4::Sphere4;
pub use tri4::Tri4;
