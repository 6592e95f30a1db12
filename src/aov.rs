//! Arbitrary output variables: every term of the model at the primary hit as its own layer, and
//! the geometric layers a compositor expects, named by the usual EXR convention (`diffuse.R`, `N.X`,
//! `Z`).

use crate::color::Rgb;
use glam::Vec3A;

/// The terms of the model at a primary hit, each already weighted, so that
/// `color = ambient + diffuse + specular + reflected + refracted + background`:
/// `ambient = ka·Ia`, `diffuse = Σ_i S_i·Ip_i/d'_i·kd (N·L_i)`, `specular` likewise with
/// `ks (R_i·V)^n`, `reflected = kr_eff·I(reflected ray)`, `refracted = kt_eff·I(refracted ray)`,
/// and `background` the background a primary ray that missed sees.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Terms {
    pub ambient: Rgb,
    pub diffuse: Rgb,
    pub specular: Rgb,
    pub reflected: Rgb,
    pub refracted: Rgb,
    pub background: Rgb,
    /// `local_i` for each light, in scene order.
    pub lights: Vec<Rgb>,
    /// The mean of `S_i` over the lights (`S_i = 0` where `N·L_i ≤ 0`: no light arrives).
    pub shadow: Rgb,
    /// Distance along the primary ray; `INFINITY` where it missed.
    pub z: f32,
    /// The shading normal, turned to face the ray.
    pub n: Vec3A,
    /// `kd` at the hit.
    pub albedo: Rgb,
}

impl Terms {
    /// Every term zero, `z` infinite, one light term for each of `lights`, keeping the
    /// allocation.
    pub(crate) fn reset(&mut self, lights: usize) {
        let mut lv = std::mem::take(&mut self.lights);
        lv.clear();
        lv.resize(lights, Rgb::ZERO);
        *self = Terms { lights: lv, z: f32::INFINITY, ..Default::default() };
    }
}

/// A kind of layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AovKind {
    Ambient,
    Diffuse,
    Specular,
    Reflected,
    Refracted,
    Background,
    /// `light<k>` for every light k = 1.. in scene order.
    Lights,
    Z,
    N,
    Albedo,
    Shadow,
    /// The number of eye rays a pixel's value rests on: where adaptive sampling refined.
    Samples,
}

impl AovKind {
    pub const ALL: [AovKind; 12] = [
        AovKind::Ambient,
        AovKind::Diffuse,
        AovKind::Specular,
        AovKind::Reflected,
        AovKind::Refracted,
        AovKind::Background,
        AovKind::Lights,
        AovKind::Z,
        AovKind::N,
        AovKind::Albedo,
        AovKind::Shadow,
        AovKind::Samples,
    ];

    /// The name on the command line and in scene files (`--aov diffuse,Z`).
    pub fn name(self) -> &'static str {
        match self {
            AovKind::Ambient => "ambient",
            AovKind::Diffuse => "diffuse",
            AovKind::Specular => "specular",
            AovKind::Reflected => "reflected",
            AovKind::Refracted => "refracted",
            AovKind::Background => "background",
            AovKind::Lights => "lights",
            AovKind::Z => "Z",
            AovKind::N => "N",
            AovKind::Albedo => "albedo",
            AovKind::Shadow => "shadow",
            AovKind::Samples => "samples",
        }
    }

    fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// A set of layer kinds, and of the lights whose own layers are asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AovSet {
    kinds: u16,
    /// Bit `k - 1` for `light<k>`; [`ALL_LIGHTS`] for every light (`lights`).
    lights: u64,
}

/// `AovSet::lights` of every light, however many the scene has.
const ALL_LIGHTS: u64 = u64::MAX;

/// The highest `k` of a `light<k>` named alone; more lights are asked for with `lights`.
pub const MAX_NAMED_LIGHT: usize = 64;

impl AovSet {
    pub fn all() -> AovSet {
        AovSet { kinds: AovKind::ALL.iter().fold(0, |m, k| m | k.bit()), lights: ALL_LIGHTS }
    }

    pub fn is_empty(self) -> bool {
        self.kinds == 0
    }

    pub fn contains(self, k: AovKind) -> bool {
        self.kinds & k.bit() != 0
    }

    /// Adds a kind; `Lights` adds every light's layer.
    pub fn insert(&mut self, k: AovKind) {
        self.kinds |= k.bit();
        if k == AovKind::Lights {
            self.lights = ALL_LIGHTS;
        }
    }

    pub fn union(self, o: AovSet) -> AovSet {
        AovSet { kinds: self.kinds | o.kinds, lights: self.lights | o.lights }
    }

    /// Whether the layer of light `k` (from 1) is asked for.
    pub fn has_light(self, k: usize) -> bool {
        self.lights == ALL_LIGHTS || (1..=MAX_NAMED_LIGHT).contains(&k) && self.lights & (1 << (k - 1)) != 0
    }

    /// Checks the layers against a scene of `lights` lights: a `light<k>` past the last light is
    /// an error that says how many there are.
    pub fn check_lights(self, lights: usize) -> Result<(), String> {
        if self.lights == ALL_LIGHTS || self.lights == 0 {
            return Ok(());
        }
        let highest = 64 - self.lights.leading_zeros() as usize;
        if highest > lights {
            let have = match lights {
                0 => "no lights".to_string(),
                1 => "1 light (light1)".to_string(),
                n => format!("{n} lights (light1 to light{n})"),
            };
            return Err(format!("layer \"light{highest}\" asked for, but the scene has {have}"));
        }
        Ok(())
    }

    /// One name: a kind (`diffuse`, `Z`, ...), `light`/`lights`/`light<k>` for the light layers,
    /// or `all`. Case matters only in that `z` and `n` are accepted for `Z` and `N`.
    pub fn add_name(&mut self, name: &str) -> Result<(), String> {
        let name = name.trim();
        if name == "all" {
            *self = self.union(AovSet::all());
            return Ok(());
        }
        if name == "light" || name == "lights" {
            self.insert(AovKind::Lights);
            return Ok(());
        }
        if let Some(k) =
            name.strip_prefix("light").filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
        {
            return match k.parse::<usize>() {
                Ok(k) if (1..=MAX_NAMED_LIGHT).contains(&k) => {
                    self.kinds |= AovKind::Lights.bit();
                    self.lights |= 1 << (k - 1);
                    Ok(())
                }
                _ => Err(format!(
                    "layer \"{}\": lights are numbered from 1, and named one by one up to light{MAX_NAMED_LIGHT} (use lights for all)",
                    crate::names::quote(name)
                )),
            };
        }
        let kind = {
            AovKind::ALL
                .iter()
                .copied()
                .find(|k| k.name() == name || k.name().eq_ignore_ascii_case(name) && name.len() == 1)
        };
        match kind {
            Some(k) => {
                self.insert(k);
                Ok(())
            }
            None => {
                let names: Vec<&str> = AovKind::ALL.iter().map(|k| k.name()).collect();
                let quoted = crate::names::quote(name);
                let candidates = names.iter().copied().chain(["all"]);
                Err(match crate::names::closest_name(name, candidates) {
                    Some(best) => format!("unknown layer \"{quoted}\" (did you mean \"{best}\"?)"),
                    None => format!("unknown layer \"{quoted}\" (use {}, light<k> or all)", names.join(", ")),
                })
            }
        }
    }

    /// A comma-separated list.
    pub fn parse_list(list: &str) -> Result<AovSet, String> {
        let mut set = AovSet::default();
        for name in list.split(',').filter(|n| !n.trim().is_empty()) {
            set.add_name(name)?;
        }
        Ok(set)
    }
}

/// How a layer's samples combine into a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// The mean over all samples, as the beauty is: the term layers then sum to the beauty.
    MeanAll,
    /// The mean over the samples whose primary ray hit (0 where none did): normals, albedo, shadow.
    MeanHits,
    /// The nearest: depth.
    Min,
    /// The number of samples: the `samples` layer.
    Count,
}

/// One layer of the output: its name, channel suffixes and how samples combine.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LayerSpec {
    pub name: String,
    pub channels: &'static [&'static str],
    pub combine: Combine,
}

impl LayerSpec {
    /// The EXR channel names: `name.R` and so on, or the bare name for a one-channel layer (`Z`).
    pub fn channel_names(&self) -> Vec<String> {
        if self.channels.len() == 1 {
            vec![self.name.clone()]
        } else {
            self.channels.iter().map(|c| format!("{}.{c}", self.name)).collect()
        }
    }
}

const RGB: &[&str] = &["R", "G", "B"];

/// The layers of a set for a scene with `lights` lights, in a fixed order.
pub fn layout(set: AovSet, lights: usize) -> Vec<LayerSpec> {
    let mut out = Vec::new();
    let spec = |name: &str, channels, combine| LayerSpec { name: name.to_string(), channels, combine };
    for k in AovKind::ALL {
        if !set.contains(k) {
            continue;
        }
        match k {
            AovKind::Lights => {
                for i in (1..=lights).filter(|&i| set.has_light(i)) {
                    out.push(spec(&format!("light{i}"), RGB, Combine::MeanAll));
                }
            }
            AovKind::Z => out.push(spec("Z", &["Z"], Combine::Min)),
            AovKind::Samples => out.push(spec("samples", &["samples"], Combine::Count)),
            AovKind::N => out.push(spec("N", &["X", "Y", "Z"], Combine::MeanHits)),
            AovKind::Albedo | AovKind::Shadow => out.push(spec(k.name(), RGB, Combine::MeanHits)),
            _ => out.push(spec(k.name(), RGB, Combine::MeanAll)),
        }
    }
    out
}

/// Writes one sample's values for `layout` into `out` (as many values as the layout has channels).
pub fn sample_values(layout: &[LayerSpec], t: &Terms, out: &mut [f32]) {
    let mut i = 0;
    let mut put = |v: &[f32]| {
        out[i..i + v.len()].copy_from_slice(v);
        i += v.len();
    };
    for l in layout {
        match l.name.as_str() {
            "ambient" => put(&t.ambient.to_array()),
            "diffuse" => put(&t.diffuse.to_array()),
            "specular" => put(&t.specular.to_array()),
            "reflected" => put(&t.reflected.to_array()),
            "refracted" => put(&t.refracted.to_array()),
            "background" => put(&t.background.to_array()),
            "Z" => put(&[t.z]),
            "N" => put(&t.n.to_array()),
            "albedo" => put(&t.albedo.to_array()),
            "shadow" => put(&t.shadow.to_array()),
            "samples" => put(&[1.0]),
            light => {
                let k: usize = light.strip_prefix("light").and_then(|k| k.parse().ok()).unwrap_or(1);
                put(&t.lights.get(k - 1).copied().unwrap_or_default().to_array());
            }
        }
    }
}

/// The number of values a layout takes per pixel.
pub fn width(layout: &[LayerSpec]) -> usize {
    layout.iter().map(|l| l.channels.len()).sum()
}

/// Combines the samples of one pixel into `out`. `samples` holds `n` rows of `width` values and
/// `hits[i]` says whether sample `i`'s primary ray hit.
pub fn combine(layout: &[LayerSpec], samples: &[f32], hits: &[bool], out: &mut [f32]) {
    let w = width(layout);
    let n = hits.len();
    let nh = hits.iter().filter(|&&h| h).count();
    let mut c = 0;
    for l in layout {
        for _ in 0..l.channels.len() {
            let col = (0..n).map(|s| (samples[s * w + c], hits[s]));
            out[c] = match l.combine {
                Combine::MeanAll => col.map(|(v, _)| v).sum::<f32>() / n as f32,
                Combine::MeanHits if nh == 0 => 0.0,
                Combine::MeanHits => col.filter(|&(_, h)| h).map(|(v, _)| v).sum::<f32>() / nh as f32,
                Combine::Min => col.map(|(v, _)| v).fold(f32::INFINITY, f32::min),
                Combine::Count => n as f32,
            };
            c += 1;
        }
    }
}

/// Combines weighted samples of one pixel into `out`, as [`combine`] does equal ones: sample `i`
/// has weight `weights[i]` (the weights sum to 1). `MeanAll` is `Σ w_i v_i`; `MeanHits` the same
/// over the samples that hit, divided by their weights' sum; `Min` and `Count` ignore weights.
pub fn combine_weighted(
    layout: &[LayerSpec],
    samples: &[f32],
    hits: &[bool],
    weights: &[f32],
    out: &mut [f32],
) {
    let w = width(layout);
    let n = hits.len();
    let hit_weight: f32 = weights.iter().zip(hits).filter(|(_, &h)| h).map(|(&w, _)| w).sum();
    let mut c = 0;
    for l in layout {
        for _ in 0..l.channels.len() {
            let col = (0..n).map(|s| (samples[s * w + c], hits[s], weights[s]));
            out[c] = match l.combine {
                Combine::MeanAll => col.map(|(v, _, w)| w * v).sum::<f32>(),
                Combine::MeanHits if hit_weight == 0.0 => 0.0,
                Combine::MeanHits => {
                    col.filter(|&(_, h, _)| h).map(|(v, _, w)| w * v).sum::<f32>() / hit_weight
                }
                Combine::Min => col.map(|(v, _, _)| v).fold(f32::INFINITY, f32::min),
                Combine::Count => n as f32,
            };
            c += 1;
        }
    }
}
