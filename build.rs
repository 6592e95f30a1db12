//! The commit glint is built from, for `glint bench` to report (`GLINT_COMMIT`; unset outside a
//! git checkout or without git).

use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    if let Ok(head) = std::fs::read_to_string(".git/HEAD") {
        if let Some(r) = head.strip_prefix("ref: ") {
            println!("cargo:rerun-if-changed=.git/{}", r.trim());
        }
    }
    let out = Command::new("git").args(["rev-parse", "--short=12", "HEAD"]).output();
    if let Some(o) = out.ok().filter(|o| o.status.success()) {
        println!("cargo:rustc-env=GLINT_COMMIT={}", String::from_utf8_lossy(&o.stdout).trim());
    }
}
