//! The small deterministic generator (xorshift) of the unit tests, so that failures reproduce
//! without seed handling. (The integration tests have their own in `tests/common/rng.rs`.)

use glam::{vec3a, Vec3A};

pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in the cube of side `s` around the origin.
    pub fn v(&mut self, s: f32) -> Vec3A {
        vec3a(self.f() - 0.5, self.f() - 0.5, self.f() - 0.5) * s
    }
}
