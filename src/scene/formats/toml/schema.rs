//! Every key a TOML scene may hold, table by table, so that every unknown key of a file is
//! reported at once, each with the closest valid one (serde's own check stops at the first).
//! `tests` holds these lists to the file model's serde structs, so that they cannot drift.

use crate::names::{closest_name, quote};
use crate::scene::error::{SceneError, Source};
use toml_edit::{ImDocument, Item, TableLike};

/// A table's keys, and the tables below it.
struct Schema {
    keys: &'static [&'static str],
    children: &'static [(&'static str, Child)],
}

/// What a key holds that has keys of its own.
#[derive(Clone, Copy)]
enum Child {
    /// A table (or an inline table).
    Table(&'static Schema),
    /// Named tables, each of the schema (`[material.red]`).
    Named(&'static Schema),
    /// An array of tables (`[[sphere]]`).
    Array(&'static Schema),
}

const fn leaf(keys: &'static [&'static str]) -> Schema {
    Schema { keys, children: &[] }
}

pub(super) const IMAGE: &[&str] = &[
    "width",
    "height",
    "samples",
    "sampling",
    "threshold",
    "adaptive_depth",
    "max_depth",
    "background",
    "aov",
];
pub(super) const CAMERA: &[&str] = &[
    "eye",
    "look_at",
    "up",
    "fov",
    "angle",
    "projection",
    "ortho_height",
    "aperture",
    "focus_distance",
    "hither",
];
pub(super) const AMBIENT: &[&str] = &["intensity"];
pub(super) const MATERIAL: &[&str] = &[
    "ka",
    "kd",
    "ks",
    "n",
    "kr",
    "kt",
    "ior",
    "fresnel",
    "checker",
    "highlight",
    "ka_texture",
    "kd_texture",
    "ks_texture",
    "uv_scale",
];
pub(super) const CHECKER: &[&str] = &["squares", "kd", "ka"];
pub(super) const POINT_LIGHT: &[&str] = &["position", "intensity", "attenuation"];
pub(super) const DIRECTIONAL_LIGHT: &[&str] = &["direction", "intensity"];
pub(super) const SPOT_LIGHT: &[&str] =
    &["position", "direction", "cutoff", "exponent", "intensity", "attenuation"];
pub(super) const AREA_LIGHT: &[&str] =
    &["corner", "edge1", "edge2", "center", "radius", "intensity", "attenuation", "samples"];
pub(super) const SPHERE: &[&str] = &["center", "radius", "inside_only", "material"];
pub(super) const CYLINDER: &[&str] = &["base", "apex", "radius", "inside_only", "material"];
pub(super) const CONE: &[&str] = &["base", "base_radius", "apex", "apex_radius", "inside_only", "material"];
pub(super) const POLYGON: &[&str] = &["vertices", "normals", "material"];
pub(super) const TRIANGLE: &[&str] = &["vertices", "normals", "uv", "material"];
pub(super) const QUAD: &[&str] = &["corner", "edge1", "edge2", "material"];
pub(super) const MESH: &[&str] = &["file", "mtl", "material", "translate", "rotate", "scale"];
pub(super) const GLTF: &[&str] =
    &["file", "translate", "rotate", "scale", "use_camera", "use_lights", "scene_index"];
pub(super) const TOP: &[&str] = &[
    "image",
    "camera",
    "ambient",
    "material",
    "point_light",
    "directional_light",
    "spot_light",
    "area_light",
    "sphere",
    "triangle",
    "quad",
    "mesh",
    "cylinder",
    "cone",
    "polygon",
    "gltf",
    "animation",
];

pub(super) const ANIMATION: &[&str] = &["frames", "key"];
pub(super) const ANIMATION_KEY: &[&str] = &["path", "frame", "value", "interpolation"];
static KEY_S: Schema = leaf(ANIMATION_KEY);
static ANIMATION_S: Schema = Schema { keys: ANIMATION, children: &[("key", Child::Array(&KEY_S))] };
static CHECKER_S: Schema = leaf(CHECKER);
static MATERIAL_S: Schema = Schema { keys: MATERIAL, children: &[("checker", Child::Table(&CHECKER_S))] };
static SCENE: Schema = Schema {
    keys: TOP,
    children: &[
        ("image", Child::Table(&leaf(IMAGE))),
        ("camera", Child::Table(&leaf(CAMERA))),
        ("ambient", Child::Table(&leaf(AMBIENT))),
        ("material", Child::Named(&MATERIAL_S)),
        ("point_light", Child::Array(&leaf(POINT_LIGHT))),
        ("directional_light", Child::Array(&leaf(DIRECTIONAL_LIGHT))),
        ("spot_light", Child::Array(&leaf(SPOT_LIGHT))),
        ("area_light", Child::Array(&leaf(AREA_LIGHT))),
        ("sphere", Child::Array(&leaf(SPHERE))),
        ("triangle", Child::Array(&leaf(TRIANGLE))),
        ("quad", Child::Array(&leaf(QUAD))),
        ("mesh", Child::Array(&leaf(MESH))),
        ("gltf", Child::Array(&leaf(GLTF))),
        ("cylinder", Child::Array(&leaf(CYLINDER))),
        ("cone", Child::Array(&leaf(CONE))),
        ("polygon", Child::Array(&leaf(POLYGON))),
        ("animation", Child::Table(&ANIMATION_S)),
    ],
};

/// Every key of the text that its table does not know, each an error at the key with the closest
/// valid key, with the byte offset of the key; in the order of the file. Empty for a text TOML
/// itself cannot parse (its syntax error is reported elsewhere).
pub(super) fn unknown_keys(src: &Source) -> Vec<(usize, SceneError)> {
    let Ok(doc) = ImDocument::parse(src.text) else { return Vec::new() };
    let mut errors = Vec::new();
    walk(doc.as_table(), &SCENE, "", src, &mut errors);
    errors.sort_by_key(|(at, _)| *at);
    errors
}

fn walk(
    table: &dyn TableLike,
    schema: &Schema,
    path: &str,
    src: &Source,
    out: &mut Vec<(usize, SceneError)>,
) {
    for (name, item) in table.iter() {
        let span = table.get_key_value(name).and_then(|(k, _)| k.span()).unwrap_or(0..0);
        if !schema.keys.contains(&name) {
            let place = if path.is_empty() { "the scene".to_string() } else { format!("[{path}]") };
            let mut msg = format!("unknown key `{}` in {place}", quote(name));
            if let Some(best) = closest_name(name, schema.keys.iter().copied()) {
                msg = format!("unknown key `{}` (did you mean `{best}`?)", quote(name));
            }
            out.push((span.start, src.error(span, msg)));
            continue;
        }
        let Some(&(_, child)) = schema.children.iter().find(|(k, _)| *k == name) else { continue };
        let sub = if path.is_empty() { name.to_string() } else { format!("{path}.{name}") };
        match (child, item) {
            (Child::Table(s), item) => {
                if let Some(t) = item.as_table_like() {
                    walk(t, s, &sub, src, out);
                }
            }
            (Child::Named(s), item) => {
                if let Some(t) = item.as_table_like() {
                    for (n, it) in t.iter() {
                        if let Some(inner) = it.as_table_like() {
                            walk(inner, s, &format!("{sub}.{n}"), src, out);
                        }
                    }
                }
            }
            (Child::Array(s), Item::ArrayOfTables(tables)) => {
                for t in tables.iter() {
                    walk(t, s, &sub, src, out);
                }
            }
            (Child::Array(_), _) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::formats::toml::file::SceneFile;

    /// The keys serde's struct for a table accepts, from its own "expected one of" message for a
    /// key it does not know.
    fn serde_keys(table_header: &str) -> Vec<String> {
        let text = format!("{table_header}\nno_such_key_at_all = 0\n");
        let e = toml::from_str::<SceneFile>(&text).expect_err("an unknown key is an error");
        let msg = e.message().to_string();
        let list = msg.split(", expected ").nth(1).unwrap_or_else(|| panic!("{table_header}: {msg}"));
        let list = list.strip_prefix("one of ").unwrap_or(list);
        // serde writes "`a`", "`a` or `b`", or "one of `a`, `b`, `c`".
        let list = list.replace("` or `", "`, `");
        let mut keys: Vec<String> =
            list.split(", ").map(|k| k.trim().trim_matches('`').to_string()).collect();
        keys.sort();
        keys
    }

    #[test]
    fn every_table_lists_what_serde_accepts() {
        let sorted = |k: &[&str]| {
            let mut v: Vec<String> = k.iter().map(|s| s.to_string()).collect();
            v.sort();
            v
        };
        for (header, keys) in [
            ("", TOP),
            ("[image]", IMAGE),
            ("[camera]", CAMERA),
            ("[ambient]", AMBIENT),
            ("[material.m]", MATERIAL),
            ("[material.m.checker]\nsquares = 1\nkd = [1, 1, 1]", CHECKER),
            ("[[point_light]]", POINT_LIGHT),
            ("[[directional_light]]", DIRECTIONAL_LIGHT),
            ("[[spot_light]]", SPOT_LIGHT),
            ("[[area_light]]\nintensity = [1, 1, 1]", AREA_LIGHT),
            ("[[sphere]]", SPHERE),
            ("[[cylinder]]", CYLINDER),
            ("[[cone]]", CONE),
            ("[[polygon]]", POLYGON),
            ("[[triangle]]", TRIANGLE),
            ("[[quad]]", QUAD),
            ("[[mesh]]", MESH),
            ("[[gltf]]", GLTF),
            ("[animation]\nframes = 1", ANIMATION),
            ("[animation]\nframes = 1\n[[animation.key]]\npath = \"a\"\nframe = 0\nvalue = 1", ANIMATION_KEY),
        ] {
            assert_eq!(serde_keys(header), sorted(keys), "{header}");
        }
    }

    #[test]
    fn every_unknown_key_is_found_in_file_order() {
        let text = "[camera]\nfvo = 40\n[[sphere]]\nraduis = 1\n[material.m]\nkdd = [1, 0, 0]\nchecker = { sqares = 2, kd = [0, 0, 0] }\nbogus = 1\n";
        let src = Source { file: "t.toml", text };
        let errors = unknown_keys(&src);
        let found: Vec<String> =
            errors.iter().map(|(_, e)| e.to_string().lines().next().unwrap().to_string()).collect();
        assert_eq!(found.len(), 5, "{found:#?}");
        assert!(found[0].starts_with("t.toml:2:1: unknown key `fvo` (did you mean `fov`?)"), "{}", found[0]);
        assert!(
            found[1].starts_with("t.toml:4:1: unknown key `raduis` (did you mean `radius`?)"),
            "{}",
            found[1]
        );
        assert!(found[2].starts_with("t.toml:6:1: unknown key `kdd`"), "{}", found[2]);
        assert!(
            found[3].starts_with("t.toml:7:13: unknown key `sqares` (did you mean `squares`?)"),
            "{}",
            found[3]
        );
        assert!(found[4].starts_with("t.toml:8:1: unknown key `bogus`"), "{}", found[4]);
    }
}
