//! A small deterministic generator shared by the tests that shoot random rays.

#![allow(dead_code)]

use glam::{vec3a, Vec3A};

/// xorshift64*: a small deterministic generator so that failures reproduce.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 40) as f32) / (1u64 << 24) as f32
    }
    pub fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
    pub fn point(&mut self, s: f32) -> Vec3A {
        vec3a(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }
    pub fn dir(&mut self) -> Vec3A {
        loop {
            let v = self.point(1.0);
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}
