//! PLY meshes, written here in all three encodings (with different numeric types), against the
//! same mesh as OBJ: a bare render and a `[[mesh]]` render of each are the OBJ's, byte for byte.
//! Broken files give errors naming the element and the line or face.

use std::path::Path;
use std::process::Command;

/// A small mesh: a bumpy 4 × 3 grid of quads (as polygons) and one triangle, with normals.
struct Mesh {
    p: Vec<[f32; 3]>,
    n: Vec<[f32; 3]>,
    faces: Vec<Vec<u32>>,
}

fn mesh() -> Mesh {
    let (w, h) = (5u32, 4u32);
    let mut m = Mesh { p: Vec::new(), n: Vec::new(), faces: Vec::new() };
    for j in 0..h {
        for i in 0..w {
            let (x, z) = (i as f32 * 0.5, j as f32 * 0.5);
            let y = 0.15 * ((i * 7 + j * 3) % 5) as f32;
            m.p.push([x, y, z]);
            let n = [0.1 * i as f32 - 0.2, 1.0, 0.05 * j as f32];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            m.n.push([n[0] / l, n[1] / l, n[2] / l]);
        }
    }
    for j in 0..h - 1 {
        for i in 0..w - 1 {
            let a = j * w + i;
            if (i + j) % 3 == 2 {
                m.faces.push(vec![a, a + w, a + 1]);
            } else {
                m.faces.push(vec![a, a + w, a + w + 1, a + 1]);
            }
        }
    }
    m
}

fn obj(m: &Mesh) -> String {
    let mut s = String::new();
    for p in &m.p {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for n in &m.n {
        s += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
    }
    for f in &m.faces {
        let c: Vec<String> = f.iter().map(|i| format!("{}//{}", i + 1, i + 1)).collect();
        s += &format!("f {}\n", c.join(" "));
    }
    s
}

fn header(m: &Mesh, format: &str, coord: &str, list: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment written by glint's tests\nobj_info a grid\nelement vertex {}\nproperty {coord} x\nproperty {coord} y\nproperty {coord} z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nelement face {}\nproperty list {list} vertex_indices\nelement extra 1\nproperty int nothing\nend_header\n",
        m.p.len(),
        m.faces.len()
    )
}

fn ply_ascii(m: &Mesh) -> Vec<u8> {
    let mut s = header(m, "ascii", "float", "uchar int");
    for (p, n) in m.p.iter().zip(&m.n) {
        s += &format!("{} {} {} {} {} {} 200\n", p[0], p[1], p[2], n[0], n[1], n[2]);
    }
    for f in &m.faces {
        let c: Vec<String> = f.iter().map(|i| i.to_string()).collect();
        s += &format!("{} {}\n", f.len(), c.join(" "));
    }
    s += "7\n";
    s.into_bytes()
}

/// Binary: little-endian with double positions and `uchar uint` lists, or big-endian with float
/// positions and `int ushort` lists.
fn ply_binary(m: &Mesh, little: bool) -> Vec<u8> {
    let (format, coord, list) = if little {
        ("binary_little_endian", "double", "uchar uint")
    } else {
        ("binary_big_endian", "float", "int ushort")
    };
    let mut out = header(m, format, coord, list).into_bytes();
    let f32b = |v: f32| if little { v.to_le_bytes() } else { v.to_be_bytes() };
    for (p, n) in m.p.iter().zip(&m.n) {
        for &c in p {
            if little {
                out.extend_from_slice(&(c as f64).to_le_bytes());
            } else {
                out.extend_from_slice(&f32b(c));
            }
        }
        for &c in n {
            out.extend_from_slice(&f32b(c));
        }
        out.push(200);
    }
    for f in &m.faces {
        if little {
            out.push(f.len() as u8);
            for &i in f {
                out.extend_from_slice(&i.to_le_bytes());
            }
        } else {
            out.extend_from_slice(&(f.len() as i32).to_be_bytes());
            for &i in f {
                out.extend_from_slice(&(i as u16).to_be_bytes());
            }
        }
    }
    out.extend_from_slice(&if little { 7i32.to_le_bytes() } else { 7i32.to_be_bytes() });
    out
}

/// Little-endian floats with scalars around each face's index list (`uchar flags` before, `float
/// quality` after), and with `texcoords` a second list after it, which takes the crate's
/// element-by-element reader instead of the direct one.
fn ply_face_extras(m: &Mesh, texcoords: bool) -> Vec<u8> {
    let lists = if texcoords { "property list uchar float texcoord\n" } else { "" };
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty uchar flags\nproperty list uchar int vertex_indices\nproperty float quality\n{lists}end_header\n",
        m.p.len(),
        m.faces.len()
    )
    .into_bytes();
    for (p, n) in m.p.iter().zip(&m.n) {
        for &c in p.iter().chain(n) {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    for f in &m.faces {
        out.push(9);
        out.push(f.len() as u8);
        for &i in f {
            out.extend_from_slice(&(i as i32).to_le_bytes());
        }
        out.extend_from_slice(&0.5f32.to_le_bytes());
        if texcoords {
            out.push(2);
            out.extend_from_slice(&[0u8; 8]);
        }
    }
    out
}

fn glint(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(dir).output().unwrap()
}

fn render(dir: &Path, scene: &str) -> Vec<u8> {
    let out = format!("{scene}.png");
    let o = glint(dir, &["render", scene, "-o", &out, "--quiet", "--width", "96", "--height", "64"]);
    assert!(o.status.success(), "{scene}: {}", String::from_utf8_lossy(&o.stderr));
    std::fs::read(dir.join(out)).unwrap()
}

#[test]
fn every_encoding_renders_as_the_obj_twin() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = mesh();
    std::fs::write(d.join("grid.obj"), obj(&m)).unwrap();
    std::fs::write(d.join("ascii.ply"), ply_ascii(&m)).unwrap();
    std::fs::write(d.join("le.ply"), ply_binary(&m, true)).unwrap();
    std::fs::write(d.join("be.ply"), ply_binary(&m, false)).unwrap();
    std::fs::write(d.join("flags.ply"), ply_face_extras(&m, false)).unwrap();
    std::fs::write(d.join("lists.ply"), ply_face_extras(&m, true)).unwrap();
    let twin = render(d, "grid.obj");
    for ply in ["ascii.ply", "le.ply", "be.ply", "flags.ply", "lists.ply"] {
        assert!(render(d, ply) == twin, "{ply}: the bare render differs from the OBJ's");
    }
    // As a [[mesh]] of a TOML scene, placed twice (instances of one mesh).
    let scene = |file: &str| {
        format!(
            "[camera]\neye = [1.0, 3.0, 5.0]\nlook_at = [1.0, 0.0, 0.7]\nfov = 40.0\n[[point_light]]\nposition = [2.0, 5.0, 3.0]\nintensity = [1.0, 1.0, 1.0]\n[[mesh]]\nfile = \"{file}\"\n[[mesh]]\nfile = \"{file}\"\ntranslate = [0.0, 0.0, -2.0]\n"
        )
    };
    std::fs::write(d.join("obj.toml"), scene("grid.obj")).unwrap();
    std::fs::write(d.join("ply.toml"), scene("be.ply")).unwrap();
    assert!(render(d, "ply.toml") == render(d, "obj.toml"));
}

#[test]
fn broken_files_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = mesh();
    let fail = |name: &str, bytes: &[u8]| {
        std::fs::write(d.join(name), bytes).unwrap();
        let o = glint(d, &["render", name, "-o", "x.png", "--quiet"]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        assert!(!d.join("x.png").exists());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // A binary body cut short: one sentence, with the byte offset where it ends.
    let full = ply_binary(&m, true);
    let cut = full.len() - 40;
    let e = fail("cut.ply", &full[..cut]);
    let want = format!("cut.ply: cannot load mesh: the binary body ends at byte {cut}, in record ");
    assert!(e.contains(&want) && e.contains(" of element \"face\", which needs byte "), "{want}\n{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    // A binary face naming a vertex that is not there: the face by its number.
    let mut far = ply_face_extras(&m, false);
    let body = far.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    // Six floats a vertex; the first face's flags and count, then its first index.
    let first_face = body + m.p.len() * 24;
    far[first_face + 2..first_face + 6].copy_from_slice(&77i32.to_le_bytes());
    let e = fail("far.ply", &far);
    assert!(e.contains("far.ply") && e.contains("face 0:") && e.contains("77"), "{e}");
    // A header that promises more vertices than the body holds.
    let lying = String::from_utf8(ply_ascii(&m)).unwrap().replace("element vertex 20", "element vertex 90");
    let e = fail("lying.ply", lying.as_bytes());
    assert!(e.contains("lying.ply") && e.contains("element \"vertex\""), "{e}");
    // A face naming a vertex that is not there: its line (17 header lines, 20 vertices, then the
    // third face).
    let text = String::from_utf8(ply_ascii(&m)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut bad = lines.clone();
    bad[17 + 20 + 2] = "3 0 1 99";
    let e = fail("index.ply", (bad.join("\n") + "\n").as_bytes());
    assert!(e.contains("index.ply") && e.contains("face 2 (line 40)") && e.contains("99"), "{e}");
    assert!(fail("notply.ply", b"hello\n").contains("header"));
}
