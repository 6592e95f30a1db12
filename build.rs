//! The commit glint is built from, for `glint bench` and `glint --version` to report
//! (`GLINT_COMMIT`, unset outside a git checkout or without git; `GLINT_VERSION`, the version with
//! the commit where it is known).

use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    if let Ok(head) = std::fs::read_to_string(".git/HEAD") {
        if let Some(r) = head.strip_prefix("ref: ") {
            println!("cargo:rerun-if-changed=.git/{}", r.trim());
        }
    }
    let out = Command::new("git").args(["rev-parse", "--short=12", "HEAD"]).output();
    let version = env!("CARGO_PKG_VERSION");
    match out.ok().filter(|o| o.status.success()) {
        Some(o) => {
            let commit = String::from_utf8_lossy(&o.stdout).trim().to_string();
            println!("cargo:rustc-env=GLINT_COMMIT={commit}");
            println!("cargo:rustc-env=GLINT_VERSION={version} (commit {commit})");
        }
        None => println!("cargo:rustc-env=GLINT_VERSION={version}"),
    }
}
