//! Wavefront MTL materials onto glint's model: `Ka → ka`, `Kd → kd`, `Ks → ks`, `Ns → n`,
//! `Ni → ior`, `d` (or `Tr = 1 - d`) the transmission, and `illum` deciding which terms exist:
//!
//! | illum | glint |
//! |---|---|
//! | 0 | colour = kd, no lighting |
//! | 1 | ambient + diffuse (ks = 0) |
//! | 2 | + Blinn's highlight (the half vector, as the MTL specification writes it) |
//! | 3 | + reflected ray, kr = Ks |
//! | 4 | as 3, transparent: kt = 1 - d |
//! | 5 | as 3 with the Fresnel equation |
//! | 6 | as 3 + refracted ray, kt = (1 - Ks)·Tf (Tf white when absent), ior = Ni |
//! | 7 | as 6 with the Fresnel equation |
//! | 8, 9 | as 2 and 4, with a warning (no reflection maps) |
//! | 10 | shadow matte: a warning, treated as 1 |
//!
//! The text is read here first, to expand one-component colours (`Ks 0.5`, on which tobj panics)
//! and to warn, with file and line, of statements glint does not use; then tobj parses it.

use crate::color::Rgb;
use crate::material::Material;
use crate::scene::builder::SceneBuilder;
use crate::scene::files::Files;
use crate::shade::Highlight;
use crate::texture::TextureRef;
use std::collections::HashMap;
use std::io::BufReader;
use std::path::Path;

/// The statements glint reads.
const USED: [&str; 13] =
    ["newmtl", "Ka", "Kd", "Ks", "Ns", "Ni", "d", "Tr", "Tf", "illum", "map_Ka", "map_Kd", "map_Ks"];

/// A library's materials by name, added to the builder, with what it warned of.
pub struct Library {
    pub ids: HashMap<String, u32>,
    /// The first material's id, for faces with no `usemtl` when the library was given explicitly.
    pub first: Option<u32>,
}

/// An MTL file read and checked, not yet added to a scene.
pub struct Parsed {
    pub materials: Vec<tobj::Material>,
    /// Warnings with file and line: statements glint does not use.
    pub warnings: Vec<String>,
    /// The line of each material's `illum`, for warnings about it.
    illum_lines: HashMap<String, usize>,
    /// The line of each (material, map statement), for errors about its file.
    map_lines: HashMap<(String, String), usize>,
    label: String,
}

/// Reads `path`: one-component colours expanded, unused statements noted, then tobj parses it.
pub fn parse(path: &Path, files: &Files) -> Result<Parsed, String> {
    let text = files.read_text(path)?;
    let label = path.display().to_string();
    let mut fixed = String::with_capacity(text.len());
    let mut warnings = Vec::new();
    let mut illum_lines = HashMap::new();
    let mut map_lines = HashMap::new();
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("");
        let rest: Vec<&str> = words.collect();
        if key.is_empty() || key.starts_with('#') {
            fixed.push('\n');
            continue;
        }
        if key == "newmtl" {
            current = rest.join(" ");
            if current.is_empty() {
                // tobj refuses the whole file; a placeholder keeps this material's statements
                // from landing on the previous one.
                current = format!("(unnamed, line {})", i + 1);
                warnings.push(format!("{label}:{}: `newmtl` without a name: no usemtl can name it", i + 1));
                fixed.push_str(&format!("newmtl {current}\n"));
                continue;
            }
        }
        if key == "illum" {
            illum_lines.insert(current.clone(), i + 1);
        }
        if key.starts_with("map_") {
            map_lines.insert((current.clone(), key.to_string()), i + 1);
        }
        if !USED.contains(&key) {
            // A statement of zeros (`Ke 0 0 0`, as exporters write for every material) loses
            // nothing by being ignored.
            let zeros = !rest.is_empty() && rest.iter().all(|w| w.parse::<f32>().is_ok_and(|v| v == 0.0));
            if !zeros {
                warnings.push(format!("{label}:{}: `{key}` is not used by glint (ignored)", i + 1));
            }
            fixed.push('\n');
            continue;
        }
        // What tobj would refuse the whole file for (or panic on: a colour of two numbers) is
        // dropped here with a located warning, so that one bad line costs only itself.
        if let Some(need) = malformed(key, &rest) {
            warnings.push(format!("{label}:{}: `{key}` {need}: the line is ignored", i + 1));
            fixed.push('\n');
            continue;
        }
        // One number where three are expected means a grey: tobj would panic on it.
        if ["Ka", "Kd", "Ks", "Tf"].contains(&key) && rest.len() == 1 {
            fixed.push_str(&format!("{key} {0} {0} {0}\n", rest[0]));
        } else {
            // Without leading white space: tobj slices some lines by byte offsets.
            fixed.push_str(line.trim_start());
            fixed.push('\n');
        }
    }
    let (materials, _) = crate::scene::formats::guard::guarded("MTL (tobj)", || {
        tobj::load_mtl_buf(&mut BufReader::new(fixed.as_bytes()))
    })?
    .map_err(|e| e.to_string())?;
    Ok(Parsed { materials, warnings, illum_lines, map_lines, label })
}

/// What a statement glint reads lacks, if anything: the rule tobj applies, said in words.
fn malformed(key: &str, rest: &[&str]) -> Option<&'static str> {
    let num = |w: &&str| w.parse::<f32>().is_ok();
    match key {
        "Ka" | "Kd" | "Ks" | "Tf" => {
            let ok = (rest.len() == 1 || rest.len() >= 3) && rest.iter().take(3).all(num);
            (!ok).then_some("takes one number (a grey) or three (RGB)")
        }
        "Ns" | "Ni" | "d" | "Tr" => rest.first().is_none_or(|w| !num(w)).then_some("takes a number"),
        "illum" => rest
            .first()
            .is_none_or(|w| w.parse::<u8>().is_err())
            .then_some("takes a whole number (the illumination model)"),
        "map_Ka" | "map_Kd" | "map_Ks" => rest.is_empty().then_some("names no file"),
        _ => None,
    }
}

/// Adds the parsed materials to the builder; textures are relative to `dir` (the MTL's folder).
pub fn add(p: &Parsed, dir: &Path, b: &mut SceneBuilder) -> Library {
    for w in &p.warnings {
        b.warn(w.clone());
    }
    let mut lib = Library { ids: HashMap::new(), first: None };
    for m in &p.materials {
        let line = p.illum_lines.get(&m.name).copied().unwrap_or(0);
        let mat = map(m, dir, b, &p.label, line, &p.map_lines);
        let id = b.add_material(mat);
        b.name_material(id, &m.name);
        lib.first.get_or_insert(id);
        lib.ids.insert(m.name.clone(), id);
    }
    lib
}

fn rgb(v: Option<[f32; 3]>) -> Option<Rgb> {
    v.filter(|c| c.iter().all(|x| x.is_finite())).map(|c| Rgb::from_array(c).max(Rgb::ZERO))
}

/// One MTL material as glint's, by the table above.
fn map(
    m: &tobj::Material,
    dir: &Path,
    b: &mut SceneBuilder,
    label: &str,
    illum_line: usize,
    map_lines: &HashMap<(String, String), usize>,
) -> Material {
    let mut out = Material::default();
    out.kd = rgb(m.diffuse).unwrap_or(out.kd);
    out.ka = rgb(m.ambient).unwrap_or(out.kd);
    let ks = rgb(m.specular).unwrap_or(Rgb::ZERO);
    out.n = m.shininess.filter(|n| n.is_finite() && *n >= 0.0).unwrap_or(out.n);
    out.ior = m.optical_density.filter(|n| n.is_finite() && *n > 0.0).unwrap_or(out.ior);
    let tr = m.unknown_param.get("Tr").and_then(|t| t.trim().parse::<f32>().ok());
    let d = m.dissolve.or(tr.map(|t| 1.0 - t)).filter(|d| d.is_finite()).unwrap_or(1.0).clamp(0.0, 1.0);
    let tf = m
        .unknown_param
        .get("Tf")
        .map(|t| t.split_whitespace().filter_map(|x| x.parse::<f32>().ok()).collect::<Vec<_>>())
        .and_then(|v| match v[..] {
            [g] => Some(Rgb::splat(g)),
            [r, g, b] => Some(Rgb::new(r, g, b)),
            _ => None,
        })
        .unwrap_or(Rgb::ONE);
    let illum = m.illumination_model.unwrap_or(2);
    let warn = |b: &mut SceneBuilder, what: &str| {
        b.warn(format!("{label}:{illum_line}: material \"{}\": illum {illum} {what}", m.name));
    };
    out.highlight = Highlight::Blinn;
    match illum {
        0 => out.unlit = true,
        1 => {}
        2 => out.ks = ks,
        3 => (out.ks, out.kr) = (ks, ks),
        4 => (out.ks, out.kr, out.kt) = (ks, ks, Rgb::splat(1.0 - d)),
        5 => (out.ks, out.kr, out.fresnel) = (ks, ks, true),
        6 | 7 => {
            (out.ks, out.kr) = (ks, ks);
            out.kt = (Rgb::ONE - ks).max(Rgb::ZERO) * tf;
            out.fresnel = illum == 7;
        }
        8 => {
            warn(b, "asks for reflection maps, which glint has not: treated as illum 2");
            out.ks = ks;
        }
        9 => {
            warn(b, "asks for reflection maps, which glint has not: treated as illum 4");
            (out.ks, out.kr, out.kt) = (ks, ks, Rgb::splat(1.0 - d));
        }
        10 => warn(b, "(shadow matte) is not supported: treated as illum 1"),
        _ => {
            warn(b, "is not an MTL illumination model: treated as illum 2");
            out.ks = ks;
        }
    }
    let mut texture = |spec: &Option<String>, key: &str| -> Option<TextureRef> {
        let spec = spec.as_ref()?;
        let (file, scale, offset) = parse_map(spec);
        let Some(file) = file else {
            b.warn(format!("{label}: material \"{}\": {key} names no file", m.name));
            return None;
        };
        let line = map_lines.get(&(m.name.clone(), key.to_string())).copied().unwrap_or(0);
        let path = match b.files().resolve(dir, file) {
            Ok(p) => p,
            Err(e) => {
                b.deny(format!("{label}:{line}: {key}: {e}"));
                return None;
            }
        };
        match b.texture(&path) {
            Ok(id) => Some(TextureRef { id, scale, offset }),
            Err(e) => {
                b.warn(format!("{label}:{line}: material \"{}\": cannot read {key} \"{file}\": {e}", m.name));
                None
            }
        }
    };
    out.ka_texture = texture(&m.ambient_texture, "map_Ka");
    out.kd_texture = texture(&m.diffuse_texture, "map_Kd");
    out.ks_texture = texture(&m.specular_texture, "map_Ks");
    out
}

/// A map statement's arguments (tobj hands the whole string back): the options `-s u v w` (scale)
/// and `-o u v w` (offset) are honoured, others skipped with their arguments; the file is the last
/// word.
pub fn parse_map(spec: &str) -> (Option<&str>, [f32; 2], [f32; 2]) {
    let words: Vec<&str> = spec.split_whitespace().collect();
    let (mut scale, mut offset) = ([1.0, 1.0], [0.0, 0.0]);
    let mut i = 0;
    let mut file = None;
    while i < words.len() {
        let w = words[i];
        let numbers =
            |from: usize| words[from..].iter().take(3).take_while(|x| x.parse::<f32>().is_ok()).count();
        match w {
            "-s" | "-o" | "-t" => {
                let n = numbers(i + 1);
                let v: Vec<f32> = words[i + 1..i + 1 + n].iter().filter_map(|x| x.parse().ok()).collect();
                let target = if w == "-s" {
                    Some(&mut scale)
                } else if w == "-o" {
                    Some(&mut offset)
                } else {
                    None
                };
                if let Some(t) = target {
                    if let Some(&u) = v.first() {
                        t[0] = u;
                        t[1] = v.get(1).copied().unwrap_or(if w == "-s" { u } else { 0.0 });
                    }
                }
                i += 1 + n;
            }
            "-mm" => i += 3,
            "-blendu" | "-blendv" | "-cc" | "-clamp" | "-bm" | "-boost" | "-texres" | "-imfchan"
            | "-type" => i += 2,
            _ => {
                file = Some(w);
                i += 1;
            }
        }
    }
    (file, scale, offset)
}
