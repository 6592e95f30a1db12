//! `glint explain`: the scene read and set up as `glint render` would, one pixel explained, the
//! explanation printed as an indented tree or as JSON.

use super::args::ExplainArgs;
use super::render::{display_for, load_for, outputs};
use glint::explain::{explain, HitNode, LightEntry, LightTerm, PixelExplanation, RayNode};
use std::fmt::Write;

pub fn run(args: ExplainArgs) -> Result<(), String> {
    if args.render.frames.is_some() {
        return Err("glint: --frames is for glint render; explain one frame with --frame K".into());
    }
    for (given, flag) in [
        (!args.render.outputs.is_empty(), "-o/--output"),
        (args.render.stats_json.is_some(), "--stats-json"),
        (args.render.no_overwrite, "--no-overwrite"),
    ] {
        if given {
            return Err(format!("glint: {flag} is for glint render; explain writes no files"));
        }
    }
    let out = outputs(&args.render)?;
    let (scene, settings, _) =
        load_for(&args.render, display_for(&out.targets, &out.png), out.aov, None, None)?;
    let [x, y] = args.pixel;
    let e = explain(&scene, &settings, x, y).map_err(|e| format!("glint: --pixel {x},{y}: {e}"))?;
    if args.json {
        // Plain numbers and strings: serialising cannot fail.
        println!("{}", serde_json::to_string_pretty(&e).unwrap_or_default());
    } else {
        print!("{}", text(&e));
    }
    Ok(())
}

fn v3(v: [f32; 3]) -> String {
    format!("[{:.6}, {:.6}, {:.6}]", v[0], v[1], v[2])
}

/// The explanation as an indented tree, each term with its formula's name.
fn text(e: &PixelExplanation) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "pixel ({}, {}): {}", e.pixel[0], e.pixel[1], v3(e.color));
    let n = e.samples.len();
    for (k, sample) in e.samples.iter().enumerate() {
        let [px, py] = sample.position;
        let _ = writeln!(
            s,
            "sample {} of {n} at ({px}, {py}), weight {}: {}",
            k + 1,
            sample.weight,
            v3(sample.color)
        );
        ray(&mut s, &sample.ray, 1);
    }
    s
}

fn ray(s: &mut String, r: &RayNode, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        s,
        "{pad}{} ray, depth {}, from {} along {}, weight {}: returns {}",
        r.kind,
        r.depth,
        v3(r.origin),
        v3(r.direction),
        v3(r.weight),
        v3(r.color)
    );
    match &r.hit {
        None => {
            let _ = writeln!(s, "{pad}  missed: the background");
        }
        Some(h) => hit(s, h, indent + 1),
    }
}

fn hit(s: &mut String, h: &HitNode, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        s,
        "{pad}hit {} ({}) at t = {}, point {}, normal N = {}, material \"{}\"",
        h.shape,
        h.source,
        h.t,
        v3(h.point),
        v3(h.normal),
        h.material
    );
    let _ = writeln!(s, "{pad}ambient ka·Ia = {}", v3(h.ambient));
    for entry in &h.lights {
        match entry {
            LightEntry::Point(l) => light_lines(s, &pad, &format!("light {}", l.light), l),
            LightEntry::Area(a) => {
                let _ = writeln!(
                    s,
                    "{pad}light {}: area light ({}), {} points of Ip/{} each, Ip = {}, mean S = {}, local = {} (the sum of its points)",
                    a.light,
                    a.area,
                    a.samples,
                    a.samples,
                    v3(a.intensity),
                    v3(a.shadow),
                    v3(a.local)
                );
                let inner = format!("{pad}  ");
                for (j, l) in a.points.iter().enumerate() {
                    light_lines(s, &inner, &format!("point {}", j + 1), l);
                }
            }
        }
    }
    let fresnel = h.fresnel.map_or(String::new(), |f| format!(" (Fresnel F = {f})"));
    let _ = writeln!(s, "{pad}kr_eff = {}, kt_eff = {}{fresnel}", v3(h.kr), v3(h.kt));
    for child in [&h.reflected, &h.refracted].into_iter().flatten() {
        ray(s, child, indent + 1);
    }
}

/// A light's (or an area light's point's) two lines: where it is, its shadow, then its terms.
fn light_lines(s: &mut String, pad: &str, label: &str, l: &LightTerm) {
    let d = l.distance.map_or("at infinity".to_string(), |d| format!("d = {d}"));
    let shadow = match l.shadow {
        None => "no shadow ray (N·L <= 0 or no light arrives)".to_string(),
        Some(sv) if l.blockers.is_empty() => format!("S = {} (nothing in the way)", v3(sv)),
        Some(sv) => {
            let b: Vec<String> = l.blockers.iter().map(|b| format!("{} kt {}", b.source, v3(b.kt))).collect();
            format!("S = {} (crossing {})", v3(sv), b.join(", "))
        }
    };
    let _ = writeln!(
        s,
        "{pad}{label}: L = {}, {d}, Ip = {}, d' = {}, N·L = {}, {shadow}",
        v3(l.l),
        v3(l.intensity),
        l.attenuation,
        l.n_dot_l
    );
    let _ = writeln!(
        s,
        "{pad}  diffuse kd (N·L) = {}, specular ks (R·V)^n = {} (R·V = {}), local S·Ip/d'·(diffuse + specular) = {}",
        v3(l.diffuse),
        v3(l.specular),
        l.r_dot_v,
        v3(l.local)
    );
}
