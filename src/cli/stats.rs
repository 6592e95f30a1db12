//! What a render did, as `--stats-json` writes it and the end-of-render summary prints it.

use glint::scene::{LoadReport, RenderSettings, Scene};
use glint::trace::RayCounts;
use serde::Serialize;
use std::time::Duration;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub rays: Rays,
    pub seconds: Seconds,
    pub primitives: Primitives,
    pub lights: usize,
    pub bvh_nodes: usize,
    /// The BVH was the one an earlier frame of the sequence (or the file before its `--set`s)
    /// built from the same geometry: `build` did not build it again.
    pub bvh_reused: bool,
    /// Bytes the render model holds (geometry, shading data, BVH, textures): `Scene::memory_bytes`.
    pub scene_bytes: usize,
    pub threads: usize,
    pub image: Image,
    /// Pixels that came out NaN or infinite and were written black.
    pub nonfinite_pixels: u64,
    /// The process's peak resident memory (Linux's VmHWM), where the system tells it.
    pub peak_memory_bytes: Option<u64>,
}

/// The peak resident set size of this process, from /proc/self/status (Linux); `None` elsewhere.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Rays traced, by kind; a shadow ray is one segment towards one light, counted even when it
/// stops at its first blocker.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Rays {
    pub primary: u64,
    pub primary_hits: u64,
    pub reflected: u64,
    pub refracted: u64,
    pub shadow: u64,
    pub total: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Seconds {
    pub parse: f64,
    /// Building the render model, the BVH included.
    pub build: f64,
    pub render: f64,
    pub write: f64,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Primitives {
    pub spheres: usize,
    pub triangles: usize,
    /// Cones and cylinders.
    pub cones: usize,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub sampling: String,
    /// Adaptive sampling's settings; absent under the other modes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive_depth: Option<u32>,
    pub max_depth: u32,
}

impl Stats {
    pub fn new(
        (scene, img, report): (&Scene, &RenderSettings, &LoadReport),
        counts: &RayCounts,
        render: Duration,
        write: Duration,
        threads: usize,
    ) -> Self {
        let (spheres, triangles, cones) = scene.primitive_counts();
        let adaptive = img.sampling == glint::scene::Sampling::Adaptive;
        Stats {
            rays: Rays {
                primary: counts.primary,
                primary_hits: counts.primary_hits,
                reflected: counts.reflected,
                refracted: counts.refracted,
                shadow: counts.shadow,
                total: counts.total(),
            },
            seconds: Seconds {
                parse: report.times.parse.as_secs_f64(),
                build: report.times.build.as_secs_f64(),
                render: render.as_secs_f64(),
                write: write.as_secs_f64(),
            },
            primitives: Primitives { spheres, triangles, cones },
            lights: scene.lights.len(),
            bvh_nodes: scene.accel.node_count(),
            bvh_reused: report.bvh_reused,
            scene_bytes: scene.memory_bytes(),
            threads,
            image: Image {
                width: img.width,
                height: img.height,
                samples: img.samples,
                sampling: img.sampling.name().to_string(),
                threshold: adaptive.then_some(img.adaptive.threshold),
                adaptive_depth: adaptive.then_some(img.adaptive.depth),
                max_depth: img.max_depth,
            },
            nonfinite_pixels: counts.nonfinite_pixels,
            peak_memory_bytes: peak_memory_bytes(),
        }
    }

    pub fn to_json(&self) -> String {
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Million rays per second in the render phase, every kind counted.
    pub fn mrays_per_second(&self) -> f64 {
        self.rays.total as f64 / self.seconds.render.max(1e-9) / 1e6
    }

    /// The end-of-render summary for stderr.
    pub fn summary(&self) -> String {
        let s = &self.seconds;
        let r = &self.rays;
        let p = &self.primitives;
        format!(
            "glint: {}x{} ({} sampling, max_depth {}), {} spheres, {} triangles, {} cones, {} lights, {} threads\n\
             glint: parse {:.3} s, build {:.3} s, render {:.3} s, write {:.3} s\n\
             glint: rays: {} primary ({} hit), {} reflected, {} refracted, {} shadow, {} in all; {:.2} Mrays/s{}",
            self.image.width,
            self.image.height,
            self.image.sampling,
            self.image.max_depth,
            p.spheres,
            p.triangles,
            p.cones,
            self.lights,
            self.threads,
            s.parse,
            s.build,
            s.render,
            s.write,
            r.primary,
            r.primary_hits,
            r.reflected,
            r.refracted,
            r.shadow,
            r.total,
            self.mrays_per_second(),
            self.peak_memory_bytes.map_or(String::new(), |b| format!("; peak memory {:.1} MiB", b as f64 / 1048576.0))
        )
    }
}
