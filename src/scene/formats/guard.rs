//! tobj as glint calls it: the options it reads OBJ files with, and a guard that turns a panic
//! inside it into an error.

/// How glint has tobj read an OBJ: triangulated (a fan, as `obj` triangulates too), one index per
/// corner, points and lines dropped.
pub(crate) fn tobj_options() -> tobj::LoadOptions {
    // Keep `..Default::default()`: some fields exist only with some of tobj's features.
    #[allow(clippy::needless_update)]
    tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    }
}

/// Runs a reader of another crate (tobj, gltf), turning a panic inside it into an error. glint's own checks run first
/// (one-component colours, sizes), so that known panics never happen; this is the net for the
/// ones not known yet. The panic message is kept off stderr: the error says it instead.
pub(crate) fn guarded<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    r.map_err(|e| {
        let msg = e
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        format!("the {what} reader failed on this file: {msg}")
    })
}
