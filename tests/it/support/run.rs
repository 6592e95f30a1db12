//! Running the `glint` binary from a test, as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// `glint ARGS` in `cwd`, its output.
pub fn glint(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glint")).args(args).current_dir(cwd).output().expect("run glint")
}

/// Runs glint and waits at most `limit`; a run still going then is killed and fails the test.
pub fn glint_within(args: &[&str], cwd: &Path, limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_glint"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            child.kill().unwrap();
            panic!("glint {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The repository.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A loaded scene without its report: the scene and the file's render settings.
pub trait Pair {
    fn into_pair(self) -> (glint::Scene, glint::scene::RenderSettings);
}

impl Pair for glint::scene::Loaded {
    fn into_pair(self) -> (glint::Scene, glint::scene::RenderSettings) {
        (self.0, self.1)
    }
}
