//! The values a live page offers to change in a TOML scene (`glint serve`): each material's and
//! each light's coefficients as the file, with the overrides, gives them, or the defaults it
//! leaves them at, each with the `--set` path that changes it.

use super::overrides;
use crate::scene::error::SceneError;
use serde::Serialize;
use toml::{Table, Value};

/// One entry a page shows: a material or a light.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Control {
    /// `material.glass`, `point_light.0`: `PATH.KEY=VALUE` overrides a key.
    pub path: String,
    /// What the page calls it: the material's name, `point light 0`.
    pub label: String,
    pub keys: Vec<ControlKey>,
}

/// One key of an entry and its value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControlKey {
    pub key: String,
    /// The value in TOML syntax, as `--set` takes it.
    pub value: String,
    /// `rgb`, `coef` (a number or RGB), `number`, `vec3` or `bool`.
    pub kind: &'static str,
    /// The file (or an override) gives it; else the value is the default.
    pub given: bool,
}

/// A key the page offers: its name, its kind and the default the file may leave it at.
type Offered = (&'static str, &'static str, &'static str);

/// A material's keys with their defaults (`ka` defaults to `kd`: filled in below).
const MATERIAL: [Offered; 8] = [
    ("ka", "rgb", ""),
    ("kd", "rgb", "[0.8, 0.8, 0.8]"),
    ("ks", "coef", "0.0"),
    ("n", "number", "32.0"),
    ("kr", "coef", "0.0"),
    ("kt", "coef", "0.0"),
    ("ior", "number", "1.5"),
    ("fresnel", "bool", "false"),
];

/// The lights' arrays, what the page calls each, and the keys it offers.
const LIGHTS: [(&str, &str, &[Offered]); 4] = [
    (
        "point_light",
        "point light",
        &[("intensity", "rgb", ""), ("position", "vec3", ""), ("attenuation", "vec3", "[1.0, 0.0, 0.0]")],
    ),
    ("directional_light", "directional light", &[("intensity", "rgb", ""), ("direction", "vec3", "")]),
    (
        "spot_light",
        "spot light",
        &[
            ("intensity", "rgb", ""),
            ("position", "vec3", ""),
            ("direction", "vec3", ""),
            ("attenuation", "vec3", "[1.0, 0.0, 0.0]"),
        ],
    ),
    ("area_light", "area light", &[("intensity", "rgb", ""), ("attenuation", "vec3", "[1.0, 0.0, 0.0]")]),
];

/// The controls of a TOML scene's text with `sets` applied: its materials and its lights, in
/// file order.
pub fn controls(text: &str, label: &str, sets: &[String]) -> Result<Vec<Control>, SceneError> {
    let mut doc: Table =
        toml::from_str(text).map_err(|e| SceneError::whole(label, format!("cannot read scene file: {e}")))?;
    for s in sets {
        overrides::apply(&mut doc, &overrides::parse(s)?)?;
    }
    let mut out = Vec::new();
    if let Some(Value::Table(materials)) = doc.get("material") {
        for (name, m) in materials {
            let bare =
                !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            let Value::Table(m) = m else { continue };
            // Other names as TOML's quoted keys, as `--set` takes them.
            let path = match (bare, name.contains('"')) {
                (true, _) => format!("material.{name}"),
                (false, false) => format!("material.\"{name}\""),
                (false, true) => continue,
            };
            let kd = m.get("kd").map_or(MATERIAL[1].2.to_string(), Value::to_string);
            let keys = MATERIAL
                .iter()
                .map(|&(key, kind, default)| key_of(m, key, kind, if key == "ka" { &kd } else { default }))
                .collect();
            out.push(Control { path, label: name.clone(), keys });
        }
    }
    for (array, what, keys) in LIGHTS {
        let Some(Value::Array(lights)) = doc.get(array) else { continue };
        for (i, light) in lights.iter().enumerate() {
            let Value::Table(l) = light else { continue };
            let keys = keys.iter().map(|&(key, kind, default)| key_of(l, key, kind, default)).collect();
            out.push(Control { path: format!("{array}.{i}"), label: format!("{what} {i}"), keys });
        }
    }
    Ok(out)
}

fn key_of(table: &Table, key: &str, kind: &'static str, default: &str) -> ControlKey {
    let given = table.get(key);
    ControlKey {
        key: key.to_string(),
        value: given.map_or(default.to_string(), Value::to_string),
        kind,
        given: given.is_some(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_from_the_file_the_overrides_and_the_defaults() {
        let text = "[material.a]\nkd = [0.5, 0.5, 0.5]\n[[point_light]]\nposition = [1.0, 2.0, 3.0]\nintensity = [1.0, 1.0, 1.0]\n";
        let c = controls(text, "t.toml", &["material.a.n=7".into()]).unwrap();
        assert_eq!(c.len(), 2);
        let get = |c: &Control, k: &str| c.keys.iter().find(|x| x.key == k).unwrap().clone();
        assert_eq!((get(&c[0], "ka").value.as_str(), get(&c[0], "ka").given), ("[0.5, 0.5, 0.5]", false));
        assert_eq!((get(&c[0], "n").value.as_str(), get(&c[0], "n").given), ("7", true));
        assert_eq!(get(&c[0], "ior").value, "1.5");
        assert_eq!(c[1].path, "point_light.0");
        assert_eq!(get(&c[1], "attenuation").value, "[1.0, 0.0, 0.0]");
        assert!(controls(text, "t.toml", &["material.b.n=7".into()]).is_err());
    }
}
