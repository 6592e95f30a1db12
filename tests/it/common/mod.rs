//! An independent implementation of glint's model contract, in f64 and recursive (glint's is f32
//! and iterative), used to check whole renders pixel by pixel. It shares no code with glint: its
//! own camera, quadratic, Möller-Trumbore triangle test, Fresnel (the sin/tan form), Snell's law.
#![allow(dead_code)]

pub type V = [f64; 3];

pub fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn mul(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn hadamard(a: V, b: V) -> V {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
pub fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub fn norm(a: V) -> V {
    mul(a, 1.0 / dot(a, a).sqrt())
}

#[derive(Clone, Debug)]
pub struct Mat {
    pub name: &'static str,
    pub ka: V,
    pub kd: V,
    pub ks: V,
    pub n: f64,
    pub kr: V,
    pub kt: V,
    pub ior: f64,
    pub fresnel: bool,
}

impl Mat {
    pub fn matte(name: &'static str, kd: V) -> Mat {
        Mat { name, ka: kd, kd, ks: [0.0; 3], n: 32.0, kr: [0.0; 3], kt: [0.0; 3], ior: 1.5, fresnel: false }
    }
}

#[derive(Clone, Debug)]
pub enum Light {
    Point { pos: V, ip: V, att: V },
    Dir { dir: V, ip: V },
}

#[derive(Clone, Debug)]
pub enum Prim {
    Sphere { c: V, r: f64, mat: usize },
    Tri { p: [V; 3], mat: usize },
}

#[derive(Clone, Debug)]
pub struct RefScene {
    pub w: u32,
    pub h: u32,
    pub eye: V,
    pub look: V,
    pub up: V,
    pub fov: f64,
    pub bg: V,
    pub ia: V,
    pub max_depth: u32,
    pub mats: Vec<Mat>,
    pub prims: Vec<Prim>,
    pub lights: Vec<Light>,
    /// NFF's camera and procedure instead: `fov` is the angle between the outermost eye rays
    /// (through the image corners), eye rays through pixel corners, each pixel the mean of four.
    pub nff: bool,
    pub hither: f64,
}

fn f(v: f64) -> String {
    format!("{v:?}")
}
fn fv(v: V) -> String {
    format!("[{}, {}, {}]", f(v[0]), f(v[1]), f(v[2]))
}

impl RefScene {
    /// The same scene as a glint TOML file.
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "[image]\nwidth = {}\nheight = {}\nmax_depth = {}\nbackground = {}\n\n[camera]\neye = {}\nlook_at = {}\nup = {}\nfov = {}\n\n[ambient]\nintensity = {}\n\n",
            self.w, self.h, self.max_depth, fv(self.bg), fv(self.eye), fv(self.look), fv(self.up), f(self.fov), fv(self.ia)
        );
        for m in &self.mats {
            s += &format!(
                "[material.{}]\nka = {}\nkd = {}\nks = {}\nn = {}\nkr = {}\nkt = {}\nior = {}\nfresnel = {}\n\n",
                m.name, fv(m.ka), fv(m.kd), fv(m.ks), f(m.n), fv(m.kr), fv(m.kt), f(m.ior), m.fresnel
            );
        }
        for l in &self.lights {
            match l {
                Light::Point { pos, ip, att } => {
                    s += &format!(
                        "[[point_light]]\nposition = {}\nintensity = {}\nattenuation = {}\n\n",
                        fv(*pos),
                        fv(*ip),
                        fv(*att)
                    )
                }
                Light::Dir { dir, ip } => {
                    s += &format!(
                        "[[directional_light]]\ndirection = {}\nintensity = {}\n\n",
                        fv(*dir),
                        fv(*ip)
                    )
                }
            }
        }
        for p in &self.prims {
            match p {
                Prim::Sphere { c, r, mat } => {
                    s += &format!(
                        "[[sphere]]\ncenter = {}\nradius = {}\nmaterial = \"{}\"\n\n",
                        fv(*c),
                        f(*r),
                        self.mats[*mat].name
                    )
                }
                Prim::Tri { p, mat } => {
                    s += &format!(
                        "[[triangle]]\nvertices = [{}, {}, {}]\nmaterial = \"{}\"\n\n",
                        fv(p[0]),
                        fv(p[1]),
                        fv(p[2]),
                        self.mats[*mat].name
                    )
                }
            }
        }
        s
    }

    /// The scene as an NFF file (materials as `f`, with ka = kd and kr = ks as NFF implies; the
    /// lights' intensities are NFF's own business: √L/(2L)).
    pub fn to_nff(&self) -> String {
        let mut s = format!(
            "b {} {} {}\nv\nfrom {} {} {}\nat {} {} {}\nup {} {} {}\nangle {}\nhither {}\nresolution {} {}\n",
            self.bg[0],
            self.bg[1],
            self.bg[2],
            self.eye[0],
            self.eye[1],
            self.eye[2],
            self.look[0],
            self.look[1],
            self.look[2],
            self.up[0],
            self.up[1],
            self.up[2],
            self.fov,
            self.hither,
            self.w,
            self.h
        );
        for l in &self.lights {
            if let Light::Point { pos, ip, .. } = l {
                s += &format!("l {} {} {} {} {} {}\n", pos[0], pos[1], pos[2], ip[0], ip[1], ip[2]);
            }
        }
        for p in &self.prims {
            let m = match p {
                Prim::Sphere { mat, .. } | Prim::Tri { mat, .. } => &self.mats[*mat],
            };
            // kd = Kd·rgb with Kd = 1.
            s += &format!(
                "f {} {} {} 1 {} {} {} {}\n",
                m.kd[0], m.kd[1], m.kd[2], m.ks[0], m.n, m.kt[0], m.ior
            );
            match p {
                Prim::Sphere { c, r, .. } => s += &format!("s {} {} {} {}\n", c[0], c[1], c[2], r),
                Prim::Tri { p, .. } => {
                    s += "p 3\n";
                    for v in p {
                        s += &format!("{} {} {}\n", v[0], v[1], v[2]);
                    }
                }
            }
        }
        s
    }

    /// The eye ray through the image point (px, py) under NFF's camera: u = (2px/W - 1)·tan(angle/2).
    pub fn nff_primary(&self, px: f64, py: f64) -> V {
        let fwd = norm(sub(self.look, self.eye));
        let right = norm(cross(fwd, self.up));
        let up = cross(right, fwd);
        let t = (self.fov.to_radians() / 2.0).tan();
        let u = (2.0 * px / self.w as f64 - 1.0) * t;
        let v = (1.0 - 2.0 * py / self.h as f64) * t;
        norm(add(add(fwd, mul(right, u)), mul(up, v)))
    }

    /// The primary ray through the centre of pixel (x, y), as the contract writes it.
    pub fn primary(&self, x: u32, y: u32) -> V {
        let fwd = norm(sub(self.look, self.eye));
        let right = norm(cross(fwd, self.up));
        let up = cross(right, fwd);
        let t = (self.fov.to_radians() / 2.0).tan();
        let (w, h) = (self.w as f64, self.h as f64);
        let u = (2.0 * (x as f64 + 0.5) / w - 1.0) * t * w / h;
        let v = (1.0 - 2.0 * (y as f64 + 0.5) / h) * t;
        norm(add(add(fwd, mul(right, u)), mul(up, v)))
    }

    /// The hits along the ray in (tmin, tmax): (t, primitive, outward normal); a sphere's nearest,
    /// or with `every` each of its surface crossings (the shadow contract: `S` multiplies `kt`
    /// for every surface a shadow ray crosses).
    fn hits(&self, o: V, d: V, tmin: f64, tmax: f64, every: bool) -> Vec<(f64, usize, V)> {
        let mut out = Vec::new();
        for (i, p) in self.prims.iter().enumerate() {
            match p {
                Prim::Sphere { c, r, .. } => {
                    // a t² + 2 b t + cc = 0 with a = 1
                    let oc = sub(o, *c);
                    let b = dot(oc, d);
                    let cc = dot(oc, oc) - r * r;
                    let disc = b * b - cc;
                    if disc < 0.0 {
                        continue;
                    }
                    let sq = disc.sqrt();
                    for t in [-b - sq, -b + sq] {
                        if t > tmin && t < tmax {
                            let n = mul(sub(add(o, mul(d, t)), *c), 1.0 / r);
                            out.push((t, i, n));
                            if !every {
                                break; // the nearest in range
                            }
                        }
                    }
                }
                Prim::Tri { p, .. } => {
                    // Möller-Trumbore
                    let e1 = sub(p[1], p[0]);
                    let e2 = sub(p[2], p[0]);
                    let pv = cross(d, e2);
                    let det = dot(e1, pv);
                    if det.abs() < 1e-300 {
                        continue;
                    }
                    let inv = 1.0 / det;
                    let tv = sub(o, p[0]);
                    let u = dot(tv, pv) * inv;
                    if !(0.0..=1.0).contains(&u) {
                        continue;
                    }
                    let q = cross(tv, e1);
                    let v = dot(d, q) * inv;
                    if v < 0.0 || u + v > 1.0 {
                        continue;
                    }
                    let t = dot(e2, q) * inv;
                    if t > tmin && t < tmax {
                        out.push((t, i, norm(cross(e1, e2))));
                    }
                }
            }
        }
        out
    }

    fn mat_of(&self, prim: usize) -> &Mat {
        match &self.prims[prim] {
            Prim::Sphere { mat, .. } | Prim::Tri { mat, .. } => &self.mats[*mat],
        }
    }

    /// The intensity along a ray at the given depth, recursively.
    pub fn trace(&self, o: V, d: V, depth: u32) -> V {
        let eps = if depth == 0 && self.nff { self.hither } else { 1e-7 };
        let hits = self.hits(o, d, eps, f64::INFINITY, false);
        let Some(&(t, prim, ng)) = hits.iter().min_by(|a, b| a.0.total_cmp(&b.0)) else {
            return self.bg;
        };
        let m = self.mat_of(prim).clone();
        let p = add(o, mul(d, t));
        let entering = dot(d, ng) < 0.0;
        let n = if entering { ng } else { mul(ng, -1.0) };
        let mu = if entering { m.ior } else { 1.0 / m.ior };
        let v = mul(d, -1.0);
        let mut c = hadamard(m.ka, self.ia);
        for l in &self.lights {
            let (lv, dist, ip_d) = match l {
                Light::Point { pos, ip, att } => {
                    let to = sub(*pos, p);
                    let dd = dot(to, to).sqrt();
                    (mul(to, 1.0 / dd), dd, mul(*ip, 1.0 / (att[0] + att[1] * dd + att[2] * dd * dd)))
                }
                Light::Dir { dir, ip } => (mul(norm(*dir), -1.0), f64::INFINITY, *ip),
            };
            let ndl = dot(n, lv);
            if ndl <= 0.0 {
                continue;
            }
            let mut s = [1.0; 3];
            for (_, q, _) in self.hits(p, lv, 1e-6, dist, true) {
                s = hadamard(s, self.mat_of(q).kt);
            }
            let r = sub(mul(n, 2.0 * ndl), lv);
            let ks = if m.fresnel { [fresnel_sin_tan(ndl.acos(), mu); 3] } else { m.ks };
            let spec = dot(r, v).max(0.0).powf(m.n);
            let term = add(mul(m.kd, ndl), mul(ks, spec));
            c = add(c, hadamard(hadamard(s, ip_d), term));
        }
        if depth < self.max_depth {
            let cos_i = dot(n, v);
            let (mut kr, mut kt) = if m.fresnel {
                let fr = fresnel_sin_tan(cos_i.clamp(-1.0, 1.0).acos(), mu);
                (mul(m.kr, fr), mul(m.kt, 1.0 - fr))
            } else {
                (m.kr, m.kt)
            };
            let eta = 1.0 / mu;
            let sin2t = eta * eta * (1.0 - cos_i * cos_i);
            if kt != [0.0; 3] && sin2t >= 1.0 {
                kr = add(kr, kt);
                kt = [0.0; 3];
            }
            if kt != [0.0; 3] {
                let cos_t = (1.0 - sin2t).sqrt();
                let td = norm(add(mul(d, eta), mul(n, eta * cos_i - cos_t)));
                let po = add(p, mul(n, -1e-7));
                c = add(c, hadamard(kt, self.trace(po, td, depth + 1)));
            }
            if kr != [0.0; 3] {
                let rd = norm(sub(d, mul(n, 2.0 * dot(d, n))));
                let po = add(p, mul(n, 1e-7));
                c = add(c, hadamard(kr, self.trace(po, rd, depth + 1)));
            }
        }
        c
    }

    pub fn render(&self) -> Vec<V> {
        let mut out = Vec::new();
        if self.nff {
            for y in 0..self.h {
                for x in 0..self.w {
                    let mut c = [0.0; 3];
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let d = self.nff_primary((x + dx) as f64, (y + dy) as f64);
                        c = add(c, mul(self.trace(self.eye, d, 0), 0.25));
                    }
                    out.push(c);
                }
            }
            return out;
        }
        for y in 0..self.h {
            for x in 0..self.w {
                out.push(self.trace(self.eye, self.primary(x, y), 0));
            }
        }
        out
    }
}

/// Fresnel's equation for unpolarised light as textbooks write it,
/// `F = ½ [sin²(φ-θ)/sin²(φ+θ) + tan²(φ-θ)/tan²(φ+θ)]`, `sin θ = sin φ / μ`, with its limit at
/// normal incidence and 1 under total internal reflection.
pub fn fresnel_sin_tan(phi: f64, mu: f64) -> f64 {
    if phi.abs() < 1e-9 {
        return ((mu - 1.0) / (mu + 1.0)).powi(2);
    }
    let st = phi.sin() / mu;
    if st >= 1.0 {
        return 1.0;
    }
    let th = st.asin();
    0.5 * ((phi - th).sin().powi(2) / (phi + th).sin().powi(2)
        + (phi - th).tan().powi(2) / (phi + th).tan().powi(2))
}

/// Renders TOML text with glint at the given thread count; returns the film.
pub fn glint_render(toml: &str, threads: Option<usize>) -> glint::Film {
    let (scene, mut settings, _) = glint::scene::load(
        glint::scene::Input::toml(toml, "test.toml", std::path::Path::new(".")),
        &Default::default(),
    )
    .unwrap_or_else(|e| panic!("scene did not load: {e}\n{toml}"));
    settings.threads = threads;
    glint::render::render(&scene, &settings, None).expect("render").0
}

/// Compares a glint film against the reference: returns (pixels beyond `tol`, worst difference).
pub fn compare(film: &glint::Film, reference: &[V], tol: f64) -> (usize, f64) {
    let mut bad = 0;
    let mut worst = 0.0f64;
    for (p, r) in film.pixels.iter().zip(reference) {
        let d = (0..3).map(|k| (p[k] as f64 - r[k]).abs() / r[k].abs().max(1.0)).fold(0.0, f64::max);
        worst = worst.max(d);
        if d > tol {
            bad += 1;
        }
    }
    (bad, worst)
}
