//! Whitted's recursion: at each hit the local model over every light (with shadow rays), plus the
//! reflected and the refracted ray, weighted by `kr_eff` and `kt_eff`.
//!
//! The recursion `I = local + kr_eff·I(reflected) + kt_eff·I(refracted)` is linear, so it runs as a
//! loop over an explicit stack of pending rays, each carrying the product of the weights on its
//! path: the call stack stays flat whatever `max_depth` is, and the pending list never holds more
//! than `max_depth + 1` rays (depth first, at most one sibling waiting per level).

use super::record::{HitEvent, LightEvent, NoRecord, RayEvent, Recorder};
use super::tree::{At, Lineage, RayCounts, RayKind, Sample};
use crate::accel::{Hit, Occluder, Visit};
use crate::color::{is_black, Rgb};
use crate::geometry::{offset_ray_origin, Ray};
use crate::light::{AreaLight, Incident, Light};
use crate::scene::Scene;
use crate::shade;
use glam::Vec3A;

/// A ray waiting to be traced: its depth and the weight of its contribution to the pixel.
///
/// 64 bytes without a byte of padding (the ray's fields unpacked, the enums two bytes each):
/// holding a `Ray`, with its 8 bytes of padding and byte-sized enums after it, the struct was
/// copied in unaligned, overlapping pieces, and the load after every pop stalled on them (perf:
/// a tenth of mount's `trace` on one instruction).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Pending {
    origin: Vec3A,
    dir: Vec3A,
    weight: Rgb,
    tmin: f32,
    tmax: f32,
    depth: u32,
    kind: RayKind,
    /// Which ray of the primary hit this one descends from, for the term layers (`Primary` for
    /// the primary ray itself).
    branch: RayKind,
}

impl Pending {
    fn new(ray: Ray, weight: Rgb, lineage: Lineage) -> Self {
        let Ray { origin, dir, tmin, tmax } = ray;
        let Lineage { depth, kind, branch } = lineage;
        Pending { origin, dir, weight, tmin, tmax, depth, kind, branch }
    }

    /// The lineage of a ray of `kind` spawned at this ray's hit: one level deeper, in the branch
    /// of the primary hit's ray it descends from.
    fn child(&self, kind: RayKind) -> Lineage {
        let branch = if self.branch == RayKind::Primary { kind } else { self.branch };
        Lineage { depth: self.depth + 1, kind, branch }
    }

    fn ray(&self) -> Ray {
        Ray { origin: self.origin, dir: self.dir, tmin: self.tmin, tmax: self.tmax }
    }

    fn lineage(&self) -> Lineage {
        Lineage { depth: self.depth, kind: self.kind, branch: self.branch }
    }
}

/// The secondary ray from `p` (moved off the surface to the side `side`) along `dir` with path
/// weight `weight`, unless it is not traced: a ray that degenerate input made non-finite (it
/// contributes nothing), or one whose weight has underflowed to zero (it cannot add anything, and
/// without this a ray trapped inside a glass sphere, 10% reflected at each hit, would bounce on
/// to max_depth).
fn spawned_ray(p: Vec3A, side: Vec3A, dir: Vec3A, weight: Rgb) -> Option<Ray> {
    let ray = Ray::new(offset_ray_origin(p, side), dir);
    (ray.is_valid() && weight.is_finite() && !is_black(weight)).then_some(ray)
}

/// The shadow ray from `p` (moved off the surface of normal `ng`, to the light's side) along
/// `l` to the light `distance` away, or, where none is traced, the `S` to use instead: 1 when
/// the light sits closer than the offset (nothing can lie between), 0 for a non-finite ray,
/// which carries no light at all.
fn shadow_segment(p: Vec3A, ng: Vec3A, l: Vec3A, distance: f32) -> Result<Ray, Rgb> {
    let side = if ng.dot(l) >= 0.0 { ng } else { -ng };
    let origin = offset_ray_origin(p, side);
    let tmax = if distance.is_finite() { distance - (origin - p).length() } else { f32::INFINITY };
    let ray = Ray::segment(origin, l, tmax);
    if ray.is_valid() {
        return Ok(ray);
    }
    let finite = origin.is_finite() && l.is_finite() && l != Vec3A::ZERO;
    Err(if finite { Rgb::ONE } else { Rgb::ZERO })
}

/// Traces rays through a scene. Holds the pending-ray list so that it is allocated once per thread.
pub struct Tracer<'a> {
    scene: &'a Scene,
    max_depth: u32,
    stack: Vec<Pending>,
    pub counts: RayCounts,
    /// Per light, the opaque blocker that stopped this worker's last shadow ray towards it: the
    /// next one is tested against it first (neighbouring shadow rays mostly share their blocker).
    /// It only short-cuts to the answer the traversal would give (an opaque blocker: no light),
    /// so images do not depend on which pixels a worker rendered before.
    occluders: Vec<Occluder>,
}

/// What an eye ray that meets nothing brings back: the background, through the eye ray's weight
/// of 1 (`0 + 1·background`, as every ray's contribution is summed).
#[inline]
fn missed(background: Rgb) -> Sample {
    Sample { color: Rgb::ZERO + Rgb::ONE * background, hit: false }
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene, max_depth: u32) -> Self {
        Tracer {
            scene,
            max_depth,
            stack: Vec::new(),
            counts: RayCounts::default(),
            occluders: vec![Occluder::NONE; scene.lights.len()],
        }
    }

    /// The intensity arriving along a primary ray, with its whole ray tree.
    pub fn trace_primary(&mut self, ray: Ray) -> Sample {
        self.trace_primary_recorded(ray, &mut NoRecord)
    }

    /// `trace_primary`, every step told to `rec`.
    pub fn trace_primary_recorded<R: Recorder>(&mut self, ray: Ray, rec: &mut R) -> Sample {
        let hit = if ray.is_valid() { self.scene.accel.closest_hit(&ray) } else { None };
        self.trace_primary_hit(ray, hit, rec)
    }

    /// As `trace_primary`, the eye ray's nearest hit found already: `hit` must be what
    /// `scene.accel.closest_hit(&ray)` gives (found with other eye rays in a packet,
    /// [`crate::accel::Accel::closest_hits`]); every step is told to `rec` ([`NoRecord`]: none).
    #[inline]
    pub fn trace_primary_hit<R: Recorder>(&mut self, ray: Ray, hit: Option<Hit>, rec: &mut R) -> Sample {
        // An eye ray that missed, with no one recording (most eye rays of many scenes), is
        // answered here, inlined into the pixel loop: the call into the whole shading function
        // cost 21 instructions of prologue and epilogue alone.
        if hit.is_none() && !R::ACTIVE && ray.is_valid() {
            self.counts.primary += 1;
            return missed(self.scene.background);
        }
        self.trace_primary_shaded(ray, hit, rec)
    }

    /// `trace_primary_hit` but for its fast miss.
    #[inline(never)]
    fn trace_primary_shaded<R: Recorder>(&mut self, ray: Ray, hit: Option<Hit>, rec: &mut R) -> Sample {
        let primary = Lineage { depth: 0, kind: RayKind::Primary, branch: RayKind::Primary };
        rec.ray(&RayEvent { ray: &ray, lineage: primary, weight: Rgb::ONE });
        // A non-finite eye ray (only degenerate input makes one) is never traced: it sees nothing.
        if !ray.is_valid() {
            return Sample { color: Rgb::ZERO, hit: false };
        }
        let background = self.scene.background;
        self.stack.clear();
        // The eye ray is shaded first and apart, not through the stack: popping the item just
        // pushed stalled on the store (a quarter of this function's time in a render without
        // secondary rays), and an eye ray that misses is done without the loop.
        self.counts.primary += 1;
        let eye = Pending::new(ray, Rgb::ONE, primary);
        let Some(local) = hit.map(|hit| self.shade_hit(&eye, &hit, rec)) else {
            rec.missed(background);
            let sample = missed(background);
            rec.added(sample.color);
            return sample;
        };
        self.counts.primary_hits += 1;
        let mut color = Rgb::ZERO + eye.weight * local;
        rec.added(color);
        while let Some(p) = self.stack.pop() {
            match p.kind {
                RayKind::Reflected => self.counts.reflected += 1,
                RayKind::Refracted => self.counts.refracted += 1,
                RayKind::Primary => unreachable!("eye rays are never pushed"),
            }
            rec.ray(&RayEvent { ray: &p.ray(), lineage: p.lineage(), weight: p.weight });
            let shaded = self.shade(&p, rec);
            if shaded.is_none() {
                rec.missed(background);
            }
            let c = p.weight * shaded.unwrap_or(background);
            color += c;
            rec.added(c);
        }
        Sample { color, hit: true }
    }

    /// The local intensity at the ray's hit (ambient + every light), pushing the secondary rays it
    /// spawns; `None` when the ray hits nothing.
    fn shade<R: Recorder>(&mut self, p: &Pending, rec: &mut R) -> Option<Rgb> {
        let hit = self.scene.accel.closest_hit(&p.ray())?;
        Some(self.shade_hit(p, &hit, rec))
    }

    /// `shade` at the ray's nearest hit `hit`.
    #[inline(always)]
    fn shade_hit<R: Recorder>(&mut self, p: &Pending, hit: &Hit, rec: &mut R) -> Rgb {
        let scene = self.scene;
        let ray = &p.ray();
        let hit = *hit;
        let s = scene.surface(&hit, ray);
        let m = &scene.materials[s.material as usize];

        let (n, ng, mu) = shade::facing(ray.dir, s.ns, s.ng, m.ior);
        let v = -ray.dir;
        let (ka, kd, ks_tex) = m.coefficients_at(s.uv, &scene.textures);
        let at = At { p: s.p, n, ng, v, mu, m, kd, ks_tex };
        if m.unlit {
            // MTL's illum 0: the colour is kd, no lighting, no rays.
            rec.hit(&HitEvent { hit: &hit, surface: &s, at: &at, ambient: kd });
            rec.shaded(kd);
            return kd;
        }

        let mut local = m.ambient_term(ka, scene.ambient);
        rec.hit(&HitEvent { hit: &hit, surface: &s, at: &at, ambient: local });
        for (i, light) in scene.lights.iter().enumerate() {
            // An area light's points in a loop of their own, apart from the other lights' one
            // incident: through one closure for both, mount's render took 6% longer.
            if let Light::Area(a) = light {
                local += self.area_light(i, a, &at, rec);
                continue;
            }
            if let Some(inc) = light.illuminate(s.p) {
                local += self.incident(i, (0, 1), &inc, &at, rec);
            }
        }
        rec.shaded(local);

        if p.depth < self.max_depth {
            let shade::Secondary { kr, kt, refracted, fresnel } =
                shade::secondary(m.kr, m.kt, m.fresnel, ray.dir, n, mu);
            rec.secondary(kr, kt, fresnel);
            if let Some(t) = refracted {
                self.spawn(s.p, -ng, t, p.weight * kt, p.child(RayKind::Refracted), rec);
            }
            if !is_black(kr) {
                let dir = shade::reflect(ray.dir, n);
                self.spawn(s.p, ng, dir, p.weight * kr, p.child(RayKind::Reflected), rec);
            }
        }
        local
    }

    /// What one incident adds to the local intensity at `at`: `S·Ip/d'·(kd (N·L) + ks (R·V)^n)`,
    /// nothing (and no shadow ray) where `N·L ≤ 0` or no light arrives (outside a spot's cone).
    /// `point` is its place among its light's incidents (an area light's points), and their
    /// number.
    #[inline(always)]
    fn incident<R: Recorder>(
        &mut self,
        i: usize,
        point: (u32, u32),
        inc: &Incident,
        at: &At,
        rec: &mut R,
    ) -> Rgb {
        let At { p, n, ng, v, mu, m, kd, ks_tex } = *at;
        let n_dot_l = n.dot(inc.l);
        let ks = || if m.fresnel { Rgb::splat(shade::fresnel(n_dot_l, mu)) } else { ks_tex };
        let event = |shadow, terms: (Rgb, Rgb)| LightEvent {
            light: i,
            point,
            incident: inc,
            at,
            n_dot_l,
            ks_eff: ks(),
            shadow,
            diffuse: terms.0,
            specular: terms.1,
        };
        if n_dot_l <= 0.0 || is_black(inc.ip_over_d) {
            if R::ACTIVE {
                rec.light(&event(None, (Rgb::ZERO, Rgb::ZERO)));
            }
            return Rgb::ZERO;
        }
        let sv = self.transmission(i, p, ng, inc.l, inc.distance, rec);
        if is_black(sv) {
            if R::ACTIVE {
                rec.light(&event(Some(sv), (Rgb::ZERO, Rgb::ZERO)));
            }
            return Rgb::ZERO;
        }
        let lobe = shade::Lobe { kd, ks_eff: ks(), n: m.n, highlight: m.highlight };
        let (d, sp) = shade::local(sv, inc.ip_over_d, &lobe, &shade::Vectors { n, l: inc.l, v });
        if R::ACTIVE {
            rec.light(&event(Some(sv), (d, sp)));
        }
        d + sp
    }

    /// The sum of an area light's points' [`Tracer::incident`]s at `at`.
    #[inline(never)]
    fn area_light<R: Recorder>(&mut self, i: usize, a: &AreaLight, at: &At, rec: &mut R) -> Rgb {
        let mut sum = Rgb::ZERO;
        let mut j = 0;
        a.for_each_point(at.p, i, |inc, _| {
            sum += self.incident(i, (j, a.samples), &inc, at, rec);
            j += 1;
        });
        sum
    }

    /// A ray from `p` (moved off the surface to the side `side`) along `dir`, pending with its
    /// weight and lineage.
    fn spawn<R: Recorder>(
        &mut self,
        p: Vec3A,
        side: Vec3A,
        dir: Vec3A,
        weight: Rgb,
        lineage: Lineage,
        rec: &mut R,
    ) {
        if let Some(ray) = spawned_ray(p, side, dir, weight) {
            self.stack.push(Pending::new(ray, weight, lineage));
            rec.spawned(lineage);
        }
    }

    /// `S`: the product of `kt` over every surface between `p` and the light (`distance` away along
    /// `l`); 1 when the path is clear, 0 at an opaque blocker. `ng` faces the incoming ray. Each
    /// surface crossed is told to `rec`, which then sees every one up to the first that makes `S`
    /// black (the last blocker's short cut, which gives the same `S`, is not taken for it).
    fn transmission<R: Recorder>(
        &mut self,
        light: usize,
        p: Vec3A,
        ng: Vec3A,
        l: Vec3A,
        distance: f32,
        rec: &mut R,
    ) -> Rgb {
        let ray = match shadow_segment(p, ng, l, distance) {
            Ok(ray) => ray,
            Err(s) => return s,
        };
        self.counts.shadow += 1;
        let scene = self.scene;
        let cached = self.occluders[light];
        if cached != Occluder::NONE && !R::BLOCKERS {
            if scene.accel.blocks(cached, &ray) {
                return Rgb::ZERO;
            }
            // Missed: the shadow has ended, and the rays after this one are likely lit too.
            // Tested again, the blocker would cost a failed intersection each (mount: 19 of
            // every 20 tests failed); it is kept again when the next ray finds one.
            self.occluders[light] = Occluder::NONE;
        }
        let mut s = Rgb::ONE;
        let mut opaque = Occluder::NONE;
        let blocked = scene.accel.occluded_by_at(&ray, |prim, sub, at| {
            let kt = scene.materials[scene.material_of(prim, sub) as usize].kt;
            rec.blocker(prim, sub, kt);
            s *= kt;
            if is_black(kt) {
                opaque = at;
            }
            if is_black(s) {
                Visit::Stop
            } else {
                Visit::Continue
            }
        });
        if blocked {
            if opaque != Occluder::NONE {
                self.occluders[light] = opaque;
            }
            Rgb::ZERO
        } else {
            s
        }
    }
}
