//! Eric Haines' Neutral File Format (NFF.TXT, version 3.9), as the SPD writes it, onto glint's model.
//!
//! The text is tokenised (whitespace separated, `#` to the end of the line a comment anywhere), so
//! that the one-line and the three-line layouts of `c` read alike. Mapping (glint's contract):
//! - `f r g b Kd Ks Shine T ior`: `kd = Kd·(r,g,b)`, `ka = kd`, `ks = Ks`, `kr = Ks`, `n = Shine`,
//!   `kt = T`, `ior` (unused, and then allowed to be 0, when `T = 0`).
//! - With `L` lights, each has intensity `c·√L/(2L)` (`c` its RGB, white if not given) and no
//!   attenuation; the ambient intensity is `√L/(2L)`; `b` is the background.
//! - `v`: `angle` between the outermost eye rays, `hither` the eye rays' minimum distance.
//! - Negative radii (`s`, both radii of `c`): only the inside is visible.
//! - `p` polygons are triangulated by ear clipping (concave ones included); `pp` patches carry
//!   vertex normals and are smooth shaded.
//! - The SPD testing procedure is the default: eye rays through the pixel corners, maximum tree
//!   depth 5 counting the eye ray (max_depth 4).

use crate::camera::Camera;
use crate::color::Rgb;
use crate::geometry::Cone;
use crate::light::Light;
use crate::material::Material;
use crate::scene::builder::{PolygonOutcome, SceneBuilder};
use crate::scene::error::{SceneError, Source};
use crate::scene::files::Files;
use crate::scene::settings::Sampling;
use crate::scene::sources::Lines;
use glam::Vec3A;
use std::collections::HashMap;

/// A token: its text and its byte offset in the file.
#[derive(Clone, Copy, Debug)]
struct Token<'a> {
    text: &'a str,
    at: usize,
}

/// The token that starts at or after byte `from` of `text`: tokens are runs of anything but
/// whitespace, and `#` starts a comment to the end of its line.
fn token_at(text: &str, from: usize) -> Option<Token<'_>> {
    let bytes = text.as_bytes();
    let mut i = from;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'#' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else {
            let start = i;
            while i < bytes.len() && !bytes[i].is_ascii_whitespace() && bytes[i] != b'#' {
                i += 1;
            }
            // Token boundaries are ASCII, so the slice is on character boundaries.
            return Some(Token { text: &text[start..i], at: start });
        }
    }
    None
}

/// `text.parse::<f32>()`, the same value bit for bit, with Clinger's fast path first for the
/// plain decimals NFF files are made of (`-0.902861`): where the digits, the point taken out, make
/// an integer `m ≤ 2^24` and there are `k ≤ 10` digits after the point, `m` and `10^k` are exact
/// in single precision and one correctly rounded division gives the correctly rounded value
/// (W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990; std's own fast
/// path, reached after its own checks). Anything else (exponents, more digits, words) goes to
/// std. Measured: float parsing was a third of teapot_12's parse phase.
fn parse_f32(text: &str) -> Result<f32, std::num::ParseFloatError> {
    match fast_decimal(text.as_bytes()) {
        Some(v) => Ok(v),
        None => text.parse::<f32>(),
    }
}

/// [`parse_f32`]'s fast path: `None` where it does not apply.
#[inline]
fn fast_decimal(b: &[u8]) -> Option<f32> {
    decimal_prefix(b).map(|(v, _)| v)
}

/// The fast path's decimal at the start of `b`, up to the first whitespace or the end, with the
/// bytes it took: `None` where the fast path does not apply to it, or where anything but
/// whitespace follows it (a `#`, an exponent, a word), so that the token's reader decides.
#[inline]
fn decimal_prefix(b: &[u8]) -> Option<(f32, usize)> {
    const POW10: [f32; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let (negative, mut i) = match b.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let (mut m, mut after, mut point, mut any) = (0u32, 0usize, false, false);
    while let Some(&c) = b.get(i) {
        if c.is_ascii_digit() {
            m = m * 10 + (c - b'0') as u32;
            if m > 1 << 24 {
                return None;
            }
            after += point as usize;
            any = true;
        } else if c == b'.' && !point {
            point = true;
        } else if c.is_ascii_whitespace() {
            break;
        } else {
            return None;
        }
        i += 1;
    }
    if !any || after >= POW10.len() {
        return None;
    }
    let v = m as f32 / POW10[after];
    Some((if negative { -v } else { v }, i))
}

use crate::limits::MAX_POLYGON_VERTICES;
use crate::names::quote;

/// Reads the tokens as it goes: a list of them all, made first, took 24 bytes a token, and its
/// page faults and copies were a quarter of the parse.
struct Parser<'a> {
    src: &'a Source<'a>,
    /// Where the next token is looked for.
    at: usize,
}

impl<'a> Parser<'a> {
    fn err_at(&self, t: Token, msg: impl Into<String>) -> SceneError {
        self.src.error(t.at..t.at + t.text.len(), msg)
    }

    fn err_eof(&self, what: &str) -> SceneError {
        self.src.error(
            self.src.text.len()..self.src.text.len(),
            format!("unexpected end of file: expected {what}"),
        )
    }

    fn next(&mut self, what: &str) -> Result<Token<'a>, SceneError> {
        let t = self.peek().ok_or_else(|| self.err_eof(what))?;
        self.bump(t);
        Ok(t)
    }

    fn peek(&self) -> Option<Token<'a>> {
        token_at(self.src.text, self.at)
    }

    /// Moves past `t`, the token `peek` gave.
    fn bump(&mut self, t: Token<'a>) {
        self.at = t.at + t.text.len();
    }

    /// A finite number. A plain decimal is read in the one scan that finds its end (a sixth of
    /// the parse's instructions saved); anything else goes through its token.
    #[inline]
    fn num(&mut self, what: &str) -> Result<(f32, Token<'a>), SceneError> {
        let text = self.src.text;
        let b = text.as_bytes();
        let mut i = self.at;
        while b.get(i).is_some_and(u8::is_ascii_whitespace) {
            i += 1;
        }
        if let Some((v, n)) = b.get(i..).and_then(decimal_prefix) {
            // Token boundaries are ASCII, so the slice is on character boundaries.
            let t = Token { text: &text[i..i + n], at: i };
            self.bump(t);
            return Ok((v, t));
        }
        self.num_token(what)
    }

    /// [`Parser::num`] through the next token.
    fn num_token(&mut self, what: &str) -> Result<(f32, Token<'a>), SceneError> {
        let t = self.next(what)?;
        match parse_f32(t.text) {
            Ok(v) if v.is_finite() => Ok((v, t)),
            Ok(v) => Err(self.err_at(t, format!("{what} must be a finite number, not {v}"))),
            Err(_) => Err(self.err_at(t, format!("expected {what} (a number), found `{}`", quote(t.text)))),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<(Vec3A, Token<'a>), SceneError> {
        let (x, t) = self.num(what)?;
        let (y, _) = self.num(what)?;
        let (z, _) = self.num(what)?;
        Ok((Vec3A::new(x, y, z), t))
    }

    fn count(&mut self, what: &str, max: usize) -> Result<(usize, Token<'a>), SceneError> {
        let t = self.next(what)?;
        match t.text.parse::<usize>() {
            Ok(n) if n >= 1 && n <= max => Ok((n, t)),
            _ => Err(self.err_at(
                t,
                format!("expected {what} (a whole number from 1 to {max}), found `{}`", quote(t.text)),
            )),
        }
    }

    fn next_is_number(&self) -> bool {
        self.peek().is_some_and(|t| parse_f32(t.text).is_ok())
    }
}

/// What `v` says.
struct View {
    from: Vec3A,
    at: Vec3A,
    up: Vec3A,
    angle: f32,
    hither: f32,
    resolution: (u32, u32),
}

/// An object as read, before the builder exists.
enum Object {
    Sphere {
        center: Vec3A,
        radius: f32,
        inside_only: bool,
        material: Option<u32>,
    },
    Cone(Cone, Option<u32>),
    /// The polygon's `n` vertices from `start` in `corners`; a patch's normals from `normals` in
    /// `corner_normals`.
    Polygon {
        start: usize,
        n: usize,
        normals: Option<usize>,
        material: Option<u32>,
    },
}

/// What the directives have said so far. Objects are collected first: the camera (and so the
/// builder) exists only once `v` is read, and NFF allows `b` and lights before it.
#[derive(Default)]
struct Reading<'a> {
    view: Option<(View, Token<'a>)>,
    background: Rgb,
    lights: Vec<(Vec3A, Rgb)>,
    materials: Vec<Material>,
    /// Each distinct `f` line's material, by its eight values' bits.
    material_ids: HashMap<[u32; 8], u32>,
    /// The material of the objects that follow (the last `f`).
    current: Option<u32>,
    /// With the byte offset of the directive that made each.
    objects: Vec<(usize, Object)>,
    /// Every polygon's vertices in one buffer, and every patch's normals in another, rather than
    /// two vectors a polygon: their allocations and frees were a tenth of tetra's parse.
    corners: Vec<Vec3A>,
    corner_normals: Vec<Vec3A>,
}

/// Reads an NFF text into a scene builder (the BVH is built by `finish`).
pub fn parse(src: &Source) -> Result<SceneBuilder, SceneError> {
    let mut p = Parser { src, at: 0 };
    let mut r = Reading::default();
    while let Some(t) = p.peek() {
        p.bump(t);
        match t.text {
            "v" => {
                if r.view.is_some() {
                    return Err(p.err_at(t, "a second view (`v`): an NFF file has one"));
                }
                r.view = Some((view(&mut p, t)?, t));
            }
            "b" => r.background = rgb(&mut p, "the background colour")?,
            "l" => {
                let (pos, _) = p.vec3("the light position")?;
                let c = if p.next_is_number() { rgb(&mut p, "the light colour")? } else { Rgb::ONE };
                r.lights.push((pos, c));
            }
            "f" => r.current = Some(r.material(&mut p)?),
            "s" => {
                let (center, _) = p.vec3("the sphere centre")?;
                let (radius, rt) = p.num("the sphere radius")?;
                if radius == 0.0 {
                    return Err(p.err_at(rt, "the sphere radius must not be zero"));
                }
                let (inside_only, material) = (radius < 0.0, r.current);
                r.objects
                    .push((t.at, Object::Sphere { center, radius: radius.abs(), inside_only, material }));
            }
            "c" => {
                let cone = cone(&mut p)?;
                r.objects.push((t.at, Object::Cone(cone, r.current)));
            }
            "p" | "pp" => r.polygon(&mut p, t.text == "pp", t.at)?,
            other => {
                let msg = if other.parse::<f32>().is_ok() {
                    format!(
                        "unexpected number `{}`: too many values for the directive before it",
                        quote(other)
                    )
                } else {
                    format!("unknown NFF directive `{}` (expected v, b, l, f, c, s, p or pp)", quote(other))
                };
                return Err(p.err_at(t, msg));
            }
        }
    }
    r.into_builder(&p)
}

/// The view's keys after `v` (token `t`), each at most once; `from`, `at`, `angle` and
/// `resolution` required.
fn view(p: &mut Parser, t: Token) -> Result<View, SceneError> {
    let mut v = View {
        from: Vec3A::ZERO,
        at: Vec3A::ZERO,
        up: Vec3A::Y,
        angle: 0.0,
        hither: 0.0,
        resolution: (0, 0),
    };
    let mut seen = [false; 6];
    while let Some(k) = p.peek() {
        let slot = match k.text {
            "from" => 0,
            "at" => 1,
            "up" => 2,
            "angle" => 3,
            "hither" => 4,
            "resolution" => 5,
            _ => break,
        };
        p.bump(k);
        if seen[slot] {
            return Err(p.err_at(k, format!("`{}` given twice in the view", k.text)));
        }
        seen[slot] = true;
        match slot {
            0 => v.from = p.vec3("the eye position (from)")?.0,
            1 => v.at = p.vec3("the point looked at (at)")?.0,
            2 => {
                let (up, ut) = p.vec3("the up vector")?;
                if up == Vec3A::ZERO {
                    return Err(p.err_at(ut, "the up vector must not be zero"));
                }
                v.up = up;
            }
            3 => {
                let (a, at) = p.num("the view angle")?;
                if !(a > 0.0 && a < 180.0) {
                    return Err(p.err_at(
                        at,
                        format!("the view angle must be between 0 and 180 degrees (exclusive), not {a}"),
                    ));
                }
                v.angle = a;
            }
            4 => {
                let (h, ht) = p.num("hither")?;
                if h < 0.0 {
                    return Err(p.err_at(ht, format!("hither must not be negative, not {h}")));
                }
                v.hither = h;
            }
            _ => {
                let max = crate::limits::MAX_IMAGE_SIDE as usize;
                let (w, _) = p.count("the resolution in x", max)?;
                let (h, _) = p.count("the resolution in y", max)?;
                v.resolution = (w as u32, h as u32);
            }
        }
    }
    for (i, name) in ["from", "at", "", "angle", "", "resolution"].iter().enumerate() {
        if !name.is_empty() && !seen[i] {
            return Err(p.err_at(t, format!("the view (`v`) has no `{name}`")));
        }
    }
    Ok(v)
}

/// `c`: base, base radius, apex, apex radius; negative radii (both) for the inside only.
fn cone(p: &mut Parser) -> Result<Cone, SceneError> {
    let (base, _) = p.vec3("the cone base")?;
    let (r0, r0t) = p.num("the base radius")?;
    let (apex, _) = p.vec3("the cone apex")?;
    let (r1, r1t) = p.num("the apex radius")?;
    if (r0 < 0.0 && r1 > 0.0) || (r0 > 0.0 && r1 < 0.0) {
        return Err(
            p.err_at(r1t, "the cone radii must have the same sign (negative: only the inside is visible)")
        );
    }
    let inside = r0 < 0.0 || r1 < 0.0;
    Cone::new(base, r0.abs(), apex, r1.abs(), inside).ok_or_else(|| {
        if base == apex {
            p.err_at(r0t, "the cone's base and apex coincide")
        } else {
            p.err_at(r0t, "the cone's radii are both zero")
        }
    })
}

impl Reading<'_> {
    /// `f r g b Kd Ks Shine T ior`: the material's id, one per distinct line.
    fn material(&mut self, p: &mut Parser) -> Result<u32, SceneError> {
        let mut vals = [0.0f32; 8];
        let names = ["red", "green", "blue", "Kd", "Ks", "Shine", "T", "index of refraction"];
        let mut ior_token = None;
        for (k, name) in names.iter().enumerate() {
            let (v, vt) = p.num(name)?;
            if v < 0.0 && k < 7 {
                return Err(p.err_at(vt, format!("{name} must not be negative, not {v}")));
            }
            vals[k] = v;
            ior_token = Some(vt);
        }
        let [r, g, b, kd, ks, shine, tr, ior] = vals;
        if let (true, Some(t)) = (tr > 0.0 && ior <= 0.0, ior_token) {
            return Err(p.err_at(
                t,
                format!("a transparent surface (T > 0) needs a positive index of refraction, not {ior}"),
            ));
        }
        let materials = &mut self.materials;
        Ok(*self.material_ids.entry(vals.map(f32::to_bits)).or_insert_with(|| {
            let kd = kd * Rgb::new(r, g, b);
            materials.push(Material {
                ka: kd,
                kd,
                ks: Rgb::splat(ks),
                n: shine,
                kr: Rgb::splat(ks),
                kt: Rgb::splat(tr),
                ior: if ior > 0.0 { ior } else { 1.0 },
                fresnel: false,
                ..Material::default()
            });
            (materials.len() - 1) as u32
        }))
    }

    /// `p n` and `n` vertices, or `pp n` and `n` vertices each with its normal.
    fn polygon(&mut self, p: &mut Parser, patch: bool, at: usize) -> Result<(), SceneError> {
        let (n, _) = p.count("the number of vertices", MAX_POLYGON_VERTICES)?;
        let (start, normals) = (self.corners.len(), patch.then_some(self.corner_normals.len()));
        for _ in 0..n {
            self.corners.push(p.vec3("a vertex")?.0);
            if patch {
                let (nv, nt) = p.vec3("a vertex normal")?;
                let nv =
                    nv.try_normalize().ok_or_else(|| p.err_at(nt, "a vertex normal must not be zero"))?;
                self.corner_normals.push(nv);
            }
        }
        self.objects.push((at, Object::Polygon { start, n, normals, material: self.current }));
        Ok(())
    }

    /// The builder of what was read: the camera, the SPD procedure's image settings and light
    /// intensities, the materials and the objects.
    fn into_builder(self, p: &Parser) -> Result<SceneBuilder, SceneError> {
        let src = p.src;
        let Some((v, vt)) = self.view else {
            return Err(src.error(0..0, "no view (`v`): an NFF file must say where the eye is"));
        };
        let camera = Camera::nff(v.from, v.at, v.up, v.angle, v.hither).ok_or_else(|| {
            if v.from == v.at {
                p.err_at(vt, "the view's `from` and `at` coincide")
            } else {
                p.err_at(vt, "the view's up vector is parallel to the view direction")
            }
        })?;
        // NFF refers to no other file.
        let mut b = SceneBuilder::new(camera, Files::default());
        let s = b.settings_mut();
        (s.width, s.height) = v.resolution;
        s.samples = 1;
        s.sampling = Sampling::Corners;
        s.max_depth = 4; // tree depth 5 with the eye ray as depth 1
        let valid = s.validate();
        b.set_background(self.background);
        if let Err((_, msg)) = valid {
            return Err(p.err_at(vt, msg));
        }
        // The SPD's suggestion: every light and the ambient term at √L/(2L); one light's worth
        // (0.5) of ambient when there is no light at all, so that such a file still shows its
        // objects.
        let l = self.lights.len().max(1) as f32;
        let share = l.sqrt() / (2.0 * l);
        b.set_ambient(Rgb::splat(share));
        for (position, c) in self.lights {
            b.add_light(Light::Point { position, intensity: c * share, kc: 1.0, kl: 0.0, kq: 0.0 });
        }
        for m in self.materials {
            b.add_material(m);
        }
        let (mut degenerate, mut not_simple) = (0usize, 0usize);
        let (lines, file) = (Lines::new(src.text), b.source_file(src.file));
        for (at, o) in self.objects {
            let (line, col) = lines.at(at);
            b.source(file, line, col);
            match o {
                Object::Sphere { center, radius, inside_only, material } => {
                    let m = material.unwrap_or_else(|| b.default_material());
                    b.add_sphere(center, radius, inside_only, m);
                }
                Object::Cone(cone, m) => {
                    let m = m.unwrap_or_else(|| b.default_material());
                    b.add_cone(cone, m);
                }
                Object::Polygon { start, n, normals, material } => {
                    let m = material.unwrap_or_else(|| b.default_material());
                    let normals = normals.map(|k| &self.corner_normals[k..k + n]);
                    match b.add_polygon(&self.corners[start..start + n], normals, m) {
                        PolygonOutcome::Added => {}
                        PolygonOutcome::NotSimple => not_simple += 1,
                        PolygonOutcome::Degenerate => degenerate += 1,
                    }
                }
            }
        }
        if degenerate > 0 {
            b.warn(format!("{}: {degenerate} polygon(s) without area skipped", src.file));
        }
        if not_simple > 0 {
            b.warn(format!(
                "{}: {not_simple} polygon(s) are not simple (self-intersecting); triangulated as well as possible",
                src.file
            ));
        }
        Ok(b)
    }
}

fn rgb(p: &mut Parser, what: &str) -> Result<Rgb, SceneError> {
    let (v, t) = p.vec3(what)?;
    if v.min_element() < 0.0 {
        return Err(p.err_at(t, format!("{what} must not be negative")));
    }
    Ok(Rgb::from(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Parser::num` reading a plain decimal in one scan answers as it does through the token:
    /// the same value bit for bit, the same token and place, the same error, for numbers followed
    /// by every kind of whitespace, a comment, an exponent, a word, or the end of the text.
    #[test]
    fn numbers_are_read_in_one_scan_as_through_their_token() {
        let texts = [
            "1.5 2",
            "  -0.902861\n",
            "\t+3\r\n4",
            "7",
            "-",
            "1.5#c\n2",
            "1.5e3 1",
            "1.5x",
            "1.5.2",
            "16777217 1",
            "0.00000000001",
            "",
            "   ",
            "# only\n9",
            "12345678.5",
            "nan",
            "-0",
            ".5 .",
        ];
        for text in texts {
            let src = Source { file: "t.nff", text };
            let (mut fast, mut slow) = (Parser { src: &src, at: 0 }, Parser { src: &src, at: 0 });
            for _ in 0..2 {
                let (a, b) = (fast.num("x"), slow.num_token("x"));
                fn key<'t>(
                    r: &Result<(f32, Token<'t>), SceneError>,
                ) -> Result<(u32, &'t str, usize), String> {
                    r.as_ref().map(|(v, t)| (v.to_bits(), t.text, t.at)).map_err(|e| e.to_string())
                }
                assert_eq!(key(&a), key(&b), "{text:?}");
                assert_eq!(fast.at, slow.at, "{text:?}");
                if a.is_err() {
                    break;
                }
            }
        }
    }

    /// The fast path gives std's value bit for bit, or leaves the text to std: random decimals of
    /// every shape the fast path takes or refuses (signs, leading zeros, up to 12 digits either
    /// side of the point, a bare point, exponents), and words.
    #[test]
    fn numbers_are_read_as_std_reads_them() {
        let mut rng = crate::test_rng::Rng(0x853C49E6748FEA9B);
        let digits = |n: usize, rng: &mut crate::test_rng::Rng| -> String {
            (0..n).map(|_| char::from(b'0' + (rng.f() * 10.0) as u8 % 10)).collect()
        };
        let mut fast = 0;
        for i in 0..200_000 {
            let sign = ["", "-", "+"][i % 3];
            let int = digits((rng.f() * 9.0) as usize, &mut rng);
            let frac = digits((rng.f() * 13.0) as usize, &mut rng);
            let mut text = match i % 4 {
                0 => format!("{sign}{int}"),
                _ => format!("{sign}{int}.{frac}"),
            };
            if i % 17 == 0 {
                text.push_str(&format!("e{}", (rng.f() * 20.0) as i32 - 10));
            }
            let want = text.parse::<f32>();
            let got = parse_f32(&text);
            assert_eq!(got.clone().map(f32::to_bits), want.clone().map(f32::to_bits), "{text:?}");
            assert_eq!(got.is_err(), want.is_err(), "{text:?}");
            fast += fast_decimal(text.as_bytes()).is_some() as usize;
        }
        assert!(fast > 80_000, "the fast path took only {fast}");
        for text in [
            "",
            "-",
            "+",
            ".",
            "-.",
            "1..2",
            "1.2.3",
            "nan",
            "inf",
            "-0",
            "-0.0",
            "0.",
            ".5",
            "16777216",
            "16777217",
            "1677721.7",
            "0.0000000001",
            "0.00000000001",
            "3.4028235e38",
            "1e40",
            "0x10",
            "1_000",
        ] {
            let (got, want) = (parse_f32(text), text.parse::<f32>());
            assert_eq!(got.clone().map(f32::to_bits), want.clone().map(f32::to_bits), "{text:?}");
            assert_eq!(got.is_err(), want.is_err(), "{text:?}");
        }
    }
}
