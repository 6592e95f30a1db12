//! The pictures the README shows cannot go stale: every PNG under scenes/images is listed in
//! scenes/images/pictures.txt with the command that renders it, and each is rendered again here
//! and compared byte for byte with the committed file (`scenes/images/render.sh` renders them
//! all into place). Pictures of SPD scenes are skipped where the SPD directory is absent.

use crate::run::root;

use std::path::Path;
use std::process::Command;

struct Picture {
    path: String,
    scene: String,
    options: Vec<String>,
}

fn pictures() -> Vec<Picture> {
    let text = std::fs::read_to_string(root().join("scenes/images/pictures.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let mut words = l.split_whitespace().map(str::to_string);
            let path = words.next().unwrap();
            let scene = words.next().unwrap_or_else(|| panic!("{path}: no scene"));
            Picture { path, scene, options: words.collect() }
        })
        .collect()
}

/// Every PNG below `dir`, as paths relative to it.
fn pngs(dir: &Path, prefix: &str, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = format!("{prefix}{}", e.file_name().to_string_lossy());
        if e.file_type().unwrap().is_dir() {
            pngs(&e.path(), &format!("{name}/"), out);
        } else if name.ends_with(".png") {
            out.push(name);
        }
    }
}

#[test]
fn every_picture_has_its_recipe() {
    let mut found = Vec::new();
    pngs(&root().join("scenes/images"), "", &mut found);
    let listed: Vec<String> = pictures().into_iter().map(|p| p.path).collect();
    for f in &found {
        assert!(listed.contains(f), "scenes/images/{f} is not listed in scenes/images/pictures.txt");
    }
    for l in &listed {
        assert!(found.contains(l), "pictures.txt lists {l}, which scenes/images does not hold");
    }
}

#[test]
fn every_picture_is_what_the_code_renders_now() {
    let spd = root().join("scenes/spd");
    let dir = tempfile::tempdir().unwrap();
    let (mut compared, mut skipped) = (0, 0);
    for (i, p) in pictures().iter().enumerate() {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_glint"));
        cmd.current_dir(root()).arg("render");
        match p.scene.as_str() {
            "-" => {}
            s => match s.strip_prefix("spd:") {
                Some(file) if !spd.join(file).exists() => {
                    skipped += 1;
                    continue;
                }
                Some(file) => {
                    cmd.arg(spd.join(file));
                }
                None => {
                    cmd.arg(s);
                }
            },
        }
        let out = dir.path().join(format!("{i}.png"));
        let status = cmd.args(&p.options).arg("-o").arg(&out).arg("--quiet").status().unwrap();
        assert!(status.success(), "{}: the render failed", p.path);
        let now = std::fs::read(&out).unwrap();
        let committed = std::fs::read(root().join("scenes/images").join(&p.path)).unwrap();
        assert!(
            now == committed,
            "scenes/images/{} is not what the code renders now: run scenes/images/render.sh",
            p.path
        );
        compared += 1;
    }
    assert!(compared >= 8, "only {compared} pictures compared");
    if skipped > 0 {
        eprintln!("skipped {skipped} SPD pictures: no SPD directory at {}", spd.display());
    }
}
