//! `glint serve`: the scene set up as `glint render` with the same options would render it, on
//! a local page (the library's `serve`), loaded again with the page's overrides on each change.

use super::super::args::ServeArgs;
use super::super::render::{load_for, outputs};
use super::live::Attempt;
use super::server::{self, Config};
use glint::scene::Files;
use std::net::SocketAddr;
use std::path::Path;

pub fn run(args: ServeArgs) -> Result<(), String> {
    let mut render = args.render;
    for (given, flag) in [
        (!render.outputs.is_empty(), "-o/--output"),
        (render.stats_json.is_some(), "--stats-json"),
        (render.no_overwrite, "--no-overwrite"),
        (render.frames.is_some(), "--frames"),
    ] {
        if given {
            return Err(format!("glint: {flag} is for glint render; serve writes no files"));
        }
    }
    let out = outputs(&render)?;
    if let Some(p) = &render.scene {
        if !p.is_file() {
            return Err(format!("glint: {}: no such scene file", p.display()));
        }
    }
    // Referenced files stay inside the scene's folder: the page reaches what the scene reads.
    render.restrict_paths = true;
    let threads = render.threads.take().map(|t| t as usize);
    if let Some(t) = threads {
        glint::render::use_threads(t).map_err(|e| format!("glint: {e}"))?;
    }
    let sets = std::mem::take(&mut render.sets);
    let folder = render
        .scene
        .as_deref()
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let (png, aov) = (out.png.clone(), out.aov);
    let base = render.clone();
    let load = move |sets: &[String]| -> Attempt {
        let args = super::super::args::RenderArgs { sets: sets.to_vec(), ..base.clone() };
        let files = match Files::restricted(&folder) {
            Ok(f) => f,
            Err(e) => return Attempt { scene: Err(format!("glint: {e}")), files: Vec::new() },
        };
        // The page's images are PNGs: adaptive sampling compares what they show.
        let scene = load_for(&args, png.display, aov, Some(files.clone()), None)
            .map(|(s, settings, _)| (s, settings));
        Attempt { scene, files: files.asked() }
    };
    server::run(Config {
        addr: SocketAddr::new(args.bind, args.port),
        scene: render.scene.clone(),
        sets,
        threads,
        png: out.png,
        alpha: render.alpha,
        quiet: render.quiet,
        load: Box::new(load),
    })
}
