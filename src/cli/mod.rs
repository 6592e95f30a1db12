//! The binary's own modules: the command line, one module a subcommand, the progress display
//! (the only indicatif importer) and the statistics a render prints and writes.

pub mod args;
pub mod bench;
pub mod chart;
pub mod check;
pub mod explain;
pub mod frames;
pub mod load;
pub mod merge;
pub mod progress;
pub mod render;
pub mod serve;
pub mod stats;

/// An error as the command prints it: located ones as `FILE:LINE:COL: ...` (or `FILE:LINE: ...`),
/// the rest behind one prefix, `glint: `; control characters escaped, so that what a file or a
/// value holds is shown, never obeyed by the terminal.
pub fn message(msg: &str) -> String {
    let msg = glint::names::shortened(msg);
    let first = msg.lines().next().unwrap_or("");
    if first.starts_with("glint: ") || located(first) {
        msg
    } else {
        format!("glint: {msg}")
    }
}

/// A warning as the command prints it, on stderr: `warning: ` and the warning, its control
/// characters escaped.
pub fn warn(msg: &str) {
    eprintln!("warning: {}", glint::names::shortened(msg));
}

/// Whether a message's first line begins with a place, `FILE:LINE:` or `FILE:LINE:COL:`.
fn located(line: &str) -> bool {
    let Some(i) = line.find(": ") else { return false };
    let mut parts = line[..i].rsplitn(3, ':');
    let num = |p: Option<&str>| p.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    let (last, mid, file) = (parts.next(), parts.next(), parts.next());
    match (num(last), num(mid)) {
        (true, true) => file.is_some_and(|f| !f.is_empty()),
        (true, false) => mid.is_some_and(|f| !f.is_empty()),
        _ => false,
    }
}
