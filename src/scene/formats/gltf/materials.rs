//! glTF's `pbrMetallicRoughness` onto the local illumination model (the table in
//! docs/gltf.md). With `b` the base colour (`baseColorFactor` times `baseColorTexture`), `m`
//! metallic, `r` roughness, `F0 = mix(0.04·s·c, b, m)` (`s`, `c` KHR_materials_specular's factor
//! and colour, 1 without it), `t` KHR_materials_transmission's factor:
//! `kd = (1 - m)(1 - t)·b`, `ka = kd`, `ks = (1 - r)·F0`, `n = 2/α² - 2` with `α = r²` (the
//! Blinn-Phong exponent of a GGX lobe of that roughness, within 1 to 10,000), Blinn's highlight,
//! `kr = m(1 - r)·b`, `kt = (1 - m)·t·b` with the Fresnel equation at KHR_materials_ior's `ior`,
//! `emission = emissiveFactor·strength`. `alphaMode = BLEND` lets `1 - alpha` of the light
//! through, unrefracted.

use super::file::{uri_bytes, Doc};
use crate::color::Rgb;
use crate::material::Material;
use crate::scene::builder::SceneBuilder;
use crate::texture::TextureRef;

/// The Blinn-Phong exponent for roughness `r`.
pub fn exponent(r: f32) -> f32 {
    let alpha = (r * r).max(1e-4);
    (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 10_000.0)
}

/// The model's material for glTF material `mat`; its base colour texture, if any, added to the
/// builder (read once per image), with the texture coordinate set it uses.
pub fn material(mat: &gltf::Material, d: &Doc, b: &mut SceneBuilder) -> Result<(Material, u32), String> {
    let files = b.files().clone();
    let pbr = mat.pbr_metallic_roughness();
    let [br, bg, bb, alpha] = pbr.base_color_factor();
    let base = Rgb::new(br, bg, bb);
    let m = pbr.metallic_factor().clamp(0.0, 1.0);
    let r = pbr.roughness_factor().clamp(0.0, 1.0);
    let (s, c) =
        mat.specular().map_or((1.0, [1.0; 3]), |sp| (sp.specular_factor(), sp.specular_color_factor()));
    let ior = mat.ior().unwrap_or(1.5);
    let t = mat.transmission().map_or(0.0, |tr| tr.transmission_factor()).clamp(0.0, 1.0);
    let dielectric = Rgb::new(c[0], c[1], c[2]) * (0.04 * s);
    let f0 = dielectric * (1.0 - m) + base * m;
    let kd = base * ((1.0 - m) * (1.0 - t));
    let strength = mat.emissive_strength().unwrap_or(1.0);
    let [er, eg, eb] = mat.emissive_factor();
    let mut out = Material {
        ka: kd,
        kd,
        ks: f0 * (1.0 - r),
        n: exponent(r),
        kr: base * (m * (1.0 - r)),
        kt: base * ((1.0 - m) * t),
        ior,
        fresnel: t > 0.0,
        highlight: crate::shade::Highlight::Blinn,
        emission: Rgb::new(er, eg, eb) * strength,
        ..Material::default()
    };
    if mat.alpha_mode() == gltf::material::AlphaMode::Blend && alpha < 1.0 {
        let through = 1.0 - alpha.clamp(0.0, 1.0);
        out.kt += Rgb::splat(through);
        out.kd *= alpha;
        out.ka = out.kd;
        if t == 0.0 {
            out.ior = 1.0;
        }
    }
    let mut set = 0;
    if let Some(info) = pbr.base_color_texture() {
        set = info.tex_coord();
        let image = info.texture().source();
        let at = format!("images[{}]", image.index());
        let key = format!("{}#images[{}]", d.base.display(), image.index());
        let id = b.texture_from(&key, || match image.source() {
            gltf::image::Source::View { view, .. } => {
                let data = d.buffers.get(view.buffer().index()).ok_or("its buffer is missing")?;
                data.get(view.offset()..view.offset() + view.length())
                    .map(<[u8]>::to_vec)
                    .ok_or_else(|| format!("bufferViews[{}] runs past its buffer", view.index()))
            }
            gltf::image::Source::Uri { uri, .. } => uri_bytes(uri, &d.base, &files),
        });
        let id = id.map_err(|e| format!("{at}: {e}"))?;
        out.kd_texture = Some(TextureRef::new(id));
        out.ka_texture = Some(TextureRef::new(id));
    }
    Ok((out, set))
}
