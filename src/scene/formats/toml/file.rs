//! The TOML scene file, mirrored as plain serde structs ("parse dumb"): no defaults applied, no
//! names resolved, no ranges checked; `build` does all of that. Every value keeps its byte span
//! (`Spanned`) so that a later check can point at it; unknown keys are rejected here.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

pub type Vec3Def = Spanned<[f32; 3]>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub image: ImageDef,
    pub camera: Option<Spanned<CameraDef>>,
    #[serde(default)]
    pub ambient: AmbientDef,
    #[serde(default)]
    pub material: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    pub point_light: Vec<PointLightDef>,
    #[serde(default)]
    pub directional_light: Vec<DirectionalLightDef>,
    #[serde(default)]
    pub spot_light: Vec<SpotLightDef>,
    #[serde(default)]
    pub area_light: Vec<Spanned<AreaLightDef>>,
    #[serde(default)]
    pub sphere: Vec<SphereDef>,
    #[serde(default)]
    pub triangle: Vec<TriangleDef>,
    #[serde(default)]
    pub quad: Vec<QuadDef>,
    #[serde(default)]
    pub mesh: Vec<MeshDef>,
    #[serde(default)]
    pub cylinder: Vec<CylinderDef>,
    #[serde(default)]
    pub cone: Vec<ConeDef>,
    #[serde(default)]
    pub polygon: Vec<PolygonDef>,
    #[serde(default)]
    pub gltf: Vec<GltfDef>,
    /// Read by [`super::animation`]; a frame's scene is the file with its keys set.
    pub animation: Option<AnimationDef>,
}

/// `[[gltf]]`: a glTF file's content placed like a mesh, its camera and lights taken on request.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GltfDef {
    pub file: Spanned<String>,
    pub translate: Option<Vec3Def>,
    pub rotate: Option<Vec3Def>,
    pub scale: Option<Spanned<Num3>>,
    /// Take the file's camera (then the scene has no `[camera]`).
    pub use_camera: Option<Spanned<bool>>,
    /// Take the file's lights, besides the scene's own.
    pub use_lights: Option<bool>,
    /// Which of the file's scenes (from 0) instead of its default one.
    pub scene_index: Option<usize>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDef {
    pub width: Option<Spanned<u32>>,
    pub height: Option<Spanned<u32>>,
    pub samples: Option<Spanned<u32>>,
    pub sampling: Option<Spanned<String>>,
    pub threshold: Option<Spanned<f32>>,
    pub adaptive_depth: Option<Spanned<u32>>,
    pub max_depth: Option<Spanned<u32>>,
    pub background: Option<Vec3Def>,
    pub aov: Option<Spanned<Vec<String>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDef {
    pub eye: Vec3Def,
    pub look_at: Vec3Def,
    pub up: Option<Vec3Def>,
    pub fov: Option<Spanned<f32>>,
    /// NFF's angle between the outermost eye rays, horizontally and vertically (instead of `fov`).
    pub angle: Option<Spanned<f32>>,
    /// "perspective" (the default) or "orthographic".
    pub projection: Option<Spanned<String>>,
    /// The orthographic camera's extent: the world-space height the image spans.
    pub ortho_height: Option<Spanned<f32>>,
    /// The thin lens's radius (0: the pinhole) and focus distance (default: eye to look_at).
    pub aperture: Option<Spanned<f32>>,
    pub focus_distance: Option<Spanned<f32>>,
    pub hither: Option<Spanned<f32>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientDef {
    pub intensity: Option<Vec3Def>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDef {
    pub ka: Option<Vec3Def>,
    pub kd: Option<Vec3Def>,
    pub ks: Option<Spanned<Num3>>,
    pub n: Option<Spanned<f32>>,
    pub kr: Option<Spanned<Num3>>,
    pub kt: Option<Spanned<Num3>>,
    pub ior: Option<Spanned<f32>>,
    pub fresnel: Option<bool>,
    pub checker: Option<CheckerDef>,
    pub highlight: Option<Spanned<String>>,
    pub ka_texture: Option<Spanned<String>>,
    pub kd_texture: Option<Spanned<String>>,
    pub ks_texture: Option<Spanned<String>>,
    /// Texture coordinates are multiplied by this (scalar, or [u, v]) before lookup.
    pub uv_scale: Option<Spanned<Numbers>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerDef {
    pub squares: Spanned<f32>,
    pub kd: Vec3Def,
    pub ka: Option<Vec3Def>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLightDef {
    pub position: Vec3Def,
    pub intensity: Vec3Def,
    pub attenuation: Option<Vec3Def>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalLightDef {
    pub direction: Vec3Def,
    pub intensity: Vec3Def,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotLightDef {
    pub position: Vec3Def,
    pub direction: Vec3Def,
    pub cutoff: Spanned<f32>,
    pub exponent: Option<Spanned<f32>>,
    pub intensity: Vec3Def,
    pub attenuation: Option<Vec3Def>,
}

/// `[[area_light]]`: a parallelogram (`corner`, `edge1`, `edge2`) or a sphere (`center`,
/// `radius`); which one is checked in `build`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaLightDef {
    pub corner: Option<Vec3Def>,
    pub edge1: Option<Vec3Def>,
    pub edge2: Option<Vec3Def>,
    pub center: Option<Vec3Def>,
    pub radius: Option<Spanned<f32>>,
    pub intensity: Vec3Def,
    pub attenuation: Option<Vec3Def>,
    pub samples: Option<Spanned<u32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDef {
    pub center: Vec3Def,
    pub radius: Spanned<f32>,
    pub inside_only: Option<bool>,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderDef {
    pub base: Vec3Def,
    pub apex: Vec3Def,
    pub radius: Spanned<f32>,
    pub inside_only: Option<bool>,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConeDef {
    pub base: Vec3Def,
    pub base_radius: Spanned<f32>,
    pub apex: Vec3Def,
    pub apex_radius: Spanned<f32>,
    pub inside_only: Option<bool>,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonDef {
    pub vertices: Spanned<Vec<[f32; 3]>>,
    pub normals: Option<Spanned<Vec<[f32; 3]>>>,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangleDef {
    pub vertices: Spanned<[[f32; 3]; 3]>,
    pub normals: Option<Spanned<[[f32; 3]; 3]>>,
    pub uv: Option<Spanned<[[f32; 2]; 3]>>,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadDef {
    pub corner: Vec3Def,
    pub edge1: Vec3Def,
    pub edge2: Vec3Def,
    pub material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDef {
    pub file: Spanned<String>,
    /// An MTL to use instead of the OBJ's own `mtllib` (faces without `usemtl` take its first).
    pub mtl: Option<Spanned<String>>,
    pub material: Option<Spanned<String>>,
    pub translate: Option<Vec3Def>,
    pub rotate: Option<Vec3Def>,
    pub scale: Option<Spanned<Num3>>,
}

/// A number or a triple of numbers: `ks = 0.5` means `ks = [0.5, 0.5, 0.5]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Num3 {
    Scalar(f32),
    Triple([f32; 3]),
}

impl Num3 {
    pub fn to_array(self) -> [f32; 3] {
        match self {
            Num3::Scalar(s) => [s; 3],
            Num3::Triple(t) => t,
        }
    }
}

impl<'de> Deserialize<'de> for Num3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Num3;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num3, E> {
                Ok(Num3::Scalar(v as f32))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num3, E> {
                Ok(Num3::Scalar(v as f32))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num3, E> {
                Ok(Num3::Scalar(v as f32))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Num3, A::Error> {
                let mut out = [0.0f32; 3];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f32>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Num3::Triple(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number or an array of numbers (`uv_scale = 2` or `uv_scale = [2, 1]`), as written; the
/// build checks how many there are.
#[derive(Clone, Debug, PartialEq)]
pub struct Numbers(pub Vec<f32>);

impl<'de> Deserialize<'de> for Numbers {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Numbers;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Numbers, E> {
                Ok(Numbers(vec![v as f32]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Numbers, E> {
                Ok(Numbers(vec![v as f32]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Numbers, E> {
                Ok(Numbers(vec![v as f32]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Numbers, A::Error> {
                let mut out = Vec::new();
                // At most a few are kept: more is an error the build reports with its span.
                while let Some(v) = seq.next_element::<f32>()? {
                    if out.len() < 8 {
                        out.push(v);
                    } else {
                        return Err(de::Error::invalid_length(out.len() + 1, &self));
                    }
                }
                Ok(Numbers(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[animation]`: the frames and the keys (read by `animation`, not by the build).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDef {
    pub frames: Spanned<u32>,
    #[serde(default)]
    pub key: Vec<KeyDef>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyDef {
    pub path: Spanned<String>,
    pub frame: Spanned<u32>,
    pub value: Spanned<toml::Value>,
    pub interpolation: Option<Spanned<String>>,
}
