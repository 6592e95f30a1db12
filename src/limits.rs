//! Resources checked before they are spent: a request that cannot fit is refused at once with a
//! clear error, instead of ending in an out-of-memory kill half way through.
//!
//! The memory a job may use is the smallest of: the memory the kernel reports available
//! (`MemAvailable` in /proc/meminfo), the room left under the cgroup's limit (v2 `memory.max`,
//! v1 `memory.limit_in_bytes`, as containers and Slurm set them), and `GLINT_MAX_MEMORY` (bytes,
//! or with a K, M, G suffix: a cap for shared render services). Where none can be read nothing is
//! refused.

/// The share of the available memory one estimate may claim: the rest is headroom for what the
/// estimate leaves out (the allocator, the program, other processes starting meanwhile).
const SHARE: f64 = 0.9;

/// Largest image side accepted, and largest pixel count: a film of 2^27 pixels already takes 2 GiB.
pub const MAX_IMAGE_SIDE: u32 = 65536;
pub const MAX_PIXELS: u64 = 1 << 27;
/// Largest number of samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 65536;
/// The most points an area light may take per shading point: each is a shadow ray.
pub const MAX_AREA_SAMPLES: u32 = 4096;
/// The most times adaptive sampling splits a pixel: at 8 a pixel may rest on 257 × 257 points
/// (the corner grid's coordinates, `2^8` a pixel, stay exact in f32 up to the largest image).
pub const MAX_ADAPTIVE_DEPTH: u32 = 8;
/// The deepest ray tree traced; a larger `max_depth` is capped, with a warning. POV-Ray caps its
/// `max_trace_level` at the same 256. Deeper trees change nothing visible (each level's weight is
/// a product of `kr`, `kt` ≤ 1), but between two perfect mirrors they cost one ray per level per
/// pixel.
pub const MAX_DEPTH: u32 = 256;
/// The largest texture side accepted (a 16k texture of linear RGB f32 is already 3 GiB).
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most frames an animation may have: a day of film at 24 frames a second is 2.1 million.
pub const MAX_FRAMES: u32 = 10_000_000;
/// The most digits `{frame:0N}` pads a frame number to: a `u32` has at most 10.
pub const MAX_FRAME_DIGITS: usize = 10;
/// The most vertices a polygon may have: ear clipping is quadratic in them.
pub const MAX_POLYGON_VERTICES: usize = 16384;

/// Peak bytes per byte of OBJ text while a mesh is read and its BVH built: 3.9 was measured on a
/// 4M-triangle OBJ of 42 bytes a triangle, and a terse file has about half the bytes.
pub const OBJ_BYTES_PER_TEXT_BYTE: u64 = 8;

/// The same for binary PLY, 19 bytes a triangle in its most compact common layout (float
/// positions, a byte count and three 4-byte indices a face): 9.7 measured at 4M triangles.
pub const PLY_BYTES_PER_FILE_BYTE: u64 = 12;

/// Bytes the film needs per pixel per float of its layers, over the whole job: the corners as
/// traced (corner sampling), the film, and the copy an output writer makes.
pub const FILM_COPIES: u64 = 3;

/// The cap `GLINT_MAX_MEMORY` sets, if it is set; a value that is not a size is an error.
pub fn memory_cap() -> Result<Option<u64>, String> {
    match std::env::var("GLINT_MAX_MEMORY") {
        Err(_) => Ok(None),
        Ok(s) => parse_bytes(&s).map(Some).ok_or_else(|| {
            format!(
                "GLINT_MAX_MEMORY is \"{}\": give a number of bytes, or one with K, M, G or T (512M, 4G)",
                crate::names::quote(&s)
            )
        }),
    }
}

/// The bytes this process may still allocate, if anything says.
pub fn available_memory() -> Result<Option<u64>, String> {
    let mut best: Option<u64> = None;
    let mut take = |v: Option<u64>| {
        if let Some(v) = v {
            best = Some(best.map_or(v, |b| b.min(v)));
        }
    };
    take(memory_cap()?);
    take(meminfo_available());
    take(cgroup_room());
    Ok(best)
}

/// A request for memory refused: what asked, how much it needs, and what was available. A
/// caller may tell it from other errors (and offer a smaller image, say).
#[derive(Clone, Debug, PartialEq)]
pub enum MemoryRefusal {
    /// `what` needs `bytes`, more than glint's share of the `available` bytes.
    TooMuch { what: String, bytes: u64, available: u64 },
    /// `GLINT_MAX_MEMORY` is not a size.
    BadCap(String),
}

impl std::fmt::Display for MemoryRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MemoryRefusal::TooMuch { what, bytes, available } => write!(
                f,
                "{what} needs about {}, more than the {} glint allows itself ({:.0}% of the {} of memory \
                 available; see Limits in the README)",
                human(*bytes),
                human((SHARE * *available as f64) as u64),
                SHARE * 100.0,
                human(*available)
            ),
            MemoryRefusal::BadCap(why) => f.write_str(why),
        }
    }
}

impl std::error::Error for MemoryRefusal {}

impl From<MemoryRefusal> for String {
    fn from(r: MemoryRefusal) -> String {
        r.to_string()
    }
}

/// Refuses `bytes` for `what` when they exceed the share of the available memory that glint
/// allows itself.
pub fn check_memory(what: &str, bytes: u64) -> Result<(), MemoryRefusal> {
    let Some(available) = available_memory().map_err(MemoryRefusal::BadCap)? else { return Ok(()) };
    if bytes as f64 > SHARE * available as f64 {
        return Err(MemoryRefusal::TooMuch { what: what.to_string(), bytes, available });
    }
    Ok(())
}

/// `12345678` → "11.8 MiB".
pub fn human(bytes: u64) -> String {
    let units = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < units.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// "4096", "512M", "2G", "100k" → bytes.
pub fn parse_bytes(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, mult) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 1u64 << 10),
        (i, 'm' | 'M') => (&s[..i], 1 << 20),
        (i, 'g' | 'G') => (&s[..i], 1 << 30),
        (i, 't' | 'T') => (&s[..i], 1 << 40),
        _ => (s, 1),
    };
    num.trim().parse::<u64>().ok()?.checked_mul(mult)
}

fn meminfo_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The room under this process's cgroup memory limit, if it has one.
fn cgroup_room() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok().and_then(|s| s.trim().parse::<u64>().ok());
    // cgroup v2: /proc/self/cgroup says "0::/path".
    let cg = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    if let Some(path) = cg.lines().find_map(|l| l.strip_prefix("0::")) {
        let dir = format!("/sys/fs/cgroup{}", path.trim_end_matches('/'));
        if let Some(max) = read(&format!("{dir}/memory.max")) {
            let used = read(&format!("{dir}/memory.current")).unwrap_or(0);
            return Some(max.saturating_sub(used));
        }
    }
    // cgroup v1 (an unlimited group reports a huge number, which never binds).
    let max = read("/sys/fs/cgroup/memory/memory.limit_in_bytes")?;
    let used = read("/sys/fs/cgroup/memory/memory.usage_in_bytes").unwrap_or(0);
    Some(max.saturating_sub(used))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_parse_with_suffixes() {
        assert_eq!(parse_bytes("4096"), Some(4096));
        assert_eq!(parse_bytes("512M"), Some(512 << 20));
        assert_eq!(parse_bytes("2g"), Some(2 << 30));
        assert_eq!(parse_bytes("x"), None);
        assert_eq!(parse_bytes("99999999999999999999G"), None);
    }

    #[test]
    fn human_sizes() {
        assert_eq!(human(100), "100 bytes");
        assert_eq!(human(3 << 20), "3.0 MiB");
    }
}
