//! `glint bench`: the SPD's seven standard scenes, built into the binary, rendered under the SPD
//! procedure (the NFF defaults: 512 × 512, corner sampling, depth 5) `--runs` times each with no
//! image written; their ray counts against the SPD's published ones, the medians of each phase,
//! rays per second; with `--peers`, POV-Ray and Tachyon timed as whole processes in turn with
//! glint's. A table on stdout, `--json` and `--plot` files written whole or not at all.

use super::args::{BenchArgs, BENCH_SCENES};
use super::chart::{bench_svg, ChartRow};
use glint::scene::{Format, Input, LoadOptions};
use glint::trace::RayCounts;
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The scenes' NFF text, in `BENCH_SCENES` order: the copies in `scenes/spd`, so that the
/// benchmark is the same wherever the binary runs.
const NFF: [&str; 7] = [
    include_str!("../../scenes/spd/balls_std.nff"),
    include_str!("../../scenes/spd/gears_std.nff"),
    include_str!("../../scenes/spd/mount_std.nff"),
    include_str!("../../scenes/spd/rings_std.nff"),
    include_str!("../../scenes/spd/teapot_12.nff"),
    include_str!("../../scenes/spd/tetra_std.nff"),
    include_str!("../../scenes/spd/tree_std.nff"),
];

/// The SPD's published counts, with their source and procedure (`scenes/spd/published.toml`).
const PUBLISHED: &str = include_str!("../../scenes/spd/published.toml");

/// One scene's published counts; a count the SPD does not give is `None`.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Published {
    primary_hits: Option<u64>,
    reflected: Option<u64>,
    refracted: Option<u64>,
    shadow: Option<u64>,
}

impl Published {
    fn pairs(&self, c: &RayCounts) -> [(&'static str, Option<u64>, u64); 4] {
        [
            ("hits", self.primary_hits, c.primary_hits),
            ("reflected", self.reflected, c.reflected),
            ("refracted", self.refracted, c.refracted),
            ("shadow", self.shadow, c.shadow),
        ]
    }

    /// Whether every count the SPD gives is within 10% of glint's (a published 0 wants 0).
    fn within(&self, c: &RayCounts) -> bool {
        self.pairs(c).iter().all(|&(_, p, g)| p.is_none_or(|p| (g as f64 - p as f64).abs() <= 0.1 * p as f64))
    }
}

/// What one scene measured: the ray counts, the medians of each phase, the peers' medians.
struct Measured {
    name: &'static str,
    primitives: usize,
    counts: RayCounts,
    parse: f64,
    build: f64,
    render: f64,
    total: f64,
    /// Whole-process medians of glint, POV-Ray and Tachyon, with `--peers`.
    whole: Option<[Option<f64>; 3]>,
    /// Tachyon's image came out all white (it does on gears): its time is left out of the ratio.
    tachyon_white: bool,
    /// POV-Ray's own trace time (median) and its rays, shadow ray tests included.
    pov_render: Option<(f64, u64)>,
}

/// One turn of the peers on a scene.
#[derive(Default)]
struct PeerRun {
    whole: [Option<f64>; 3],
    tachyon_white: bool,
    pov_render: Option<(f64, u64)>,
}

impl Measured {
    fn total_rays(&self) -> u64 {
        self.counts.total()
    }

    fn mrays_per_s(&self) -> f64 {
        self.total_rays() as f64 / self.render.max(1e-9) / 1e6
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

pub fn run(args: BenchArgs) -> Result<(), String> {
    let published: BTreeMap<String, Published> =
        toml::from_str(PUBLISHED).map_err(|e| format!("scenes/spd/published.toml: {e}"))?;
    for path in args.json.iter().chain(&args.plot) {
        glint::output::check_writable(path)?;
    }
    if let Some(t) = args.threads {
        glint::render::use_threads(t as usize)?;
    }
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = args.threads.map_or(all, |t| t as usize);
    let names: Vec<&str> = if args.scenes.is_empty() {
        BENCH_SCENES.to_vec()
    } else {
        BENCH_SCENES.iter().copied().filter(|s| args.scenes.iter().any(|a| a == s)).collect()
    };
    let peers = if args.peers { Some(Peers::find(args.quiet)?) } else { None };
    let about = About::now(threads);
    if !args.quiet {
        println!("{}", about.line());
    }
    let progress = !args.quiet && std::io::stderr().is_terminal();
    let mut measured = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let i = BENCH_SCENES.iter().position(|s| s == name).unwrap_or(0);
        if progress {
            eprint!("\rbench: {name} ({}/{}) ...{:20}", k + 1, names.len(), "");
        }
        measured.push(measure(name, NFF[i], args.runs, threads, peers.as_ref())?);
    }
    if progress {
        eprint!("\r{:60}\r", "");
    }
    if !args.quiet {
        print_table(&measured, &published);
    }
    let mut staged = glint::output::Staged::default();
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report(&about, &measured, &published))
            .map_err(|e| e.to_string())?;
        staged.add_bytes(path, format!("{text}\n").as_bytes())?;
    }
    if let Some(path) = &args.plot {
        let rows: Vec<ChartRow> = measured
            .iter()
            .map(|m| ChartRow { name: m.name.to_string(), mrays_per_s: m.mrays_per_s(), whole: m.whole })
            .collect();
        let title = about.line();
        staged.add_bytes(path, bench_svg(&rows, &title)?.as_bytes())?;
    }
    staged.commit()
}

/// One scene `runs` times: glint in this process (load, build, render, no image), and with
/// peers, glint, POV-Ray and Tachyon each as a whole process, in turn, run by run.
fn measure(
    name: &'static str,
    nff: &str,
    runs: u32,
    threads: usize,
    peers: Option<&Peers>,
) -> Result<Measured, String> {
    let label = format!("{name}.nff");
    let (mut parse, mut build, mut render, mut total) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut whole: [Vec<f64>; 3] = Default::default();
    let (mut tachyon_white, mut pov_trace, mut pov_rays) = (false, Vec::new(), 0);
    let (mut counts, mut primitives) = (RayCounts::default(), 0);
    for _ in 0..runs {
        let t0 = Instant::now();
        let input = Input::Text { text: nff, label: &label, format: Format::Nff, base: Path::new(".") };
        let (scene, settings, report) =
            glint::scene::load(input, &LoadOptions::default()).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        let settings = glint::scene::RenderSettings { threads: Some(threads), ..settings };
        let (_, c) = glint::render::render(&scene, &settings, None)?;
        render.push(t1.elapsed().as_secs_f64());
        total.push(t0.elapsed().as_secs_f64());
        parse.push(report.times.parse.as_secs_f64());
        build.push(report.times.build.as_secs_f64());
        let (spheres, triangles, cones) = scene.primitive_counts();
        (counts, primitives) = (c, spheres + triangles + cones);
        if let Some(p) = peers {
            let run = p.run(name, nff, threads)?;
            for (k, t) in run.whole.into_iter().enumerate() {
                whole[k].extend(t);
            }
            tachyon_white |= run.tachyon_white;
            if let Some((t, rays)) = run.pov_render {
                pov_trace.push(t);
                pov_rays = rays;
            }
        }
    }
    let med = |v: &Vec<f64>| (!v.is_empty()).then(|| median(v.clone()));
    Ok(Measured {
        name,
        primitives,
        counts,
        parse: median(parse),
        build: median(build),
        render: median(render),
        total: median(total),
        whole: peers.map(|_| [med(&whole[0]), med(&whole[1]), med(&whole[2])]),
        tachyon_white,
        pov_render: med(&pov_trace).map(|t| (t, pov_rays)),
    })
}

/// What the figures depend on.
struct About {
    cpu: String,
    threads: usize,
    version: &'static str,
    commit: Option<&'static str>,
    date: String,
}

impl About {
    fn now(threads: usize) -> About {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| Some(l.strip_prefix("model name")?.split_once(':')?.1.trim().to_string()))
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let days = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs() / 86_400);
        About {
            cpu,
            threads,
            version: env!("CARGO_PKG_VERSION"),
            commit: option_env!("GLINT_COMMIT"),
            date: civil_date(days as i64),
        }
    }

    fn line(&self) -> String {
        let commit = self.commit.map_or(String::new(), |c| format!(" ({c})"));
        format!("glint {}{commit} on {}, {} threads, {}", self.version, self.cpu, self.threads, self.date)
    }
}

/// `YYYY-MM-DD` of a day counted from 1970-01-01 (H. Hinnant's `civil_from_days`).
fn civil_date(days: i64) -> String {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    format!("{:04}-{m:02}-{d:02}", yoe + era * 400 + i64::from(m <= 2))
}

fn print_table(measured: &[Measured], published: &BTreeMap<String, Published>) {
    let peers = measured.iter().any(|m| m.whole.is_some());
    print!("| scene | primitives | primary | hits | reflected | refracted | shadow | parse s | build s | render s | total s | Mrays/s | within 10% of the SPD's |");
    println!(
        "{}",
        if peers {
            " glint s | POV-Ray s | Tachyon s | faster peer / glint | render phase, glint / POV-Ray rays per s |"
        } else {
            ""
        }
    );
    println!(
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|{}",
        if peers { "---|---|---|---|---|" } else { "" }
    );
    for m in measured {
        let c = &m.counts;
        let p = published.get(m.name).copied().unwrap_or_default();
        let verdict: Vec<String> = p
            .pairs(c)
            .iter()
            .filter_map(|&(what, p, g)| {
                let p = p?;
                let ok = (g as f64 - p as f64).abs() <= 0.1 * p as f64;
                Some(format!("{what} {}", if ok { "yes" } else { "no" }))
            })
            .collect();
        print!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {} |",
            m.name,
            m.primitives,
            c.primary,
            c.primary_hits,
            c.reflected,
            c.refracted,
            c.shadow,
            m.parse,
            m.build,
            m.render,
            m.total,
            m.mrays_per_s(),
            verdict.join(", ")
        );
        match m.whole {
            Some([g, pov, tac]) => {
                let s = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
                let white = if m.tachyon_white { " (image all white: left out)" } else { "" };
                let tac_counted = tac.filter(|_| !m.tachyon_white);
                let faster = [pov, tac_counted].into_iter().flatten().reduce(f64::min);
                let ratio = g.zip(faster).map_or("-".to_string(), |(g, f)| format!("{:.2}", f / g));
                let phase = m.pov_render.map_or("-".to_string(), |(t, rays)| {
                    format!("{:.2}", m.mrays_per_s() / (rays as f64 / t.max(1e-9) / 1e6))
                });
                println!(" {} | {} | {}{white} | {ratio} | {phase} |", s(g), s(pov), s(tac));
            }
            None => println!(),
        }
    }
}

/// The JSON of `--json` (its schema is a contract: field names are used by checks outside).
fn report(
    about: &About,
    measured: &[Measured],
    published: &BTreeMap<String, Published>,
) -> serde_json::Value {
    let scenes: Vec<serde_json::Value> = measured
        .iter()
        .map(|m| {
            let c = &m.counts;
            let p = published.get(m.name).copied().unwrap_or_default();
            let mut v = json!({
                "name": m.name,
                "primitives": m.primitives,
                "rays": {"primary": c.primary, "primary_hits": c.primary_hits, "reflected": c.reflected,
                         "refracted": c.refracted, "shadow": c.shadow, "total": m.total_rays()},
                "seconds": {"parse": m.parse, "build": m.build, "render": m.render, "total": m.total},
                "mrays_per_s": m.mrays_per_s(),
                "published": {"primary_hits": p.primary_hits, "reflected": p.reflected, "refracted": p.refracted,
                              "shadow": p.shadow, "within_10_percent": p.within(c)},
            });
            if let Some([g, pov, tac]) = m.whole {
                v["peers"] = json!({"povray": pov, "tachyon": tac, "glint": g, "tachyon_image_all_white": m.tachyon_white,
                                    "povray_trace": m.pov_render.map(|p| p.0), "povray_rays": m.pov_render.map(|p| p.1)});
            }
            v
        })
        .collect();
    json!({
        "machine": {"cpu": about.cpu, "threads": about.threads},
        "glint": {"version": about.version, "commit": about.commit},
        "date": about.date,
        "procedure": "SPD: 512 x 512, eye rays through the pixel corners, depth 5, no image written",
        "scenes": scenes,
    })
}

/// The peers found on the PATH, and where their inputs are written.
struct Peers {
    povray: Option<PathBuf>,
    tachyon: Option<PathBuf>,
    /// POV-Ray's versions of the scenes (the SPD's own export), `scenes/spd/pov`.
    pov_dir: PathBuf,
    /// Where the peers' inputs and images go, removed with it.
    dir: tempfile::TempDir,
}

fn on_path(program: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")
        .iter()
        .flat_map(std::env::split_paths)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

impl Peers {
    fn find(quiet: bool) -> Result<Peers, String> {
        let pov_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/spd/pov");
        let mut povray = on_path("povray");
        if povray.is_some() && !pov_dir.join("whitted.inc").is_file() {
            if !quiet {
                eprintln!("bench: POV-Ray's scenes are not at {}: POV-Ray skipped", pov_dir.display());
            }
            povray = None;
        }
        let tachyon = on_path("tachyon");
        for (name, found) in [("povray", &povray), ("tachyon", &tachyon)] {
            if found.is_none() && !quiet {
                eprintln!("bench: {name} is not on the PATH: skipped");
            }
        }
        let dir = tempfile::Builder::new()
            .prefix("glint-bench-")
            .tempdir()
            .map_err(|e| format!("cannot make a temporary folder: {e}"))?;
        Ok(Peers { povray, tachyon, pov_dir, dir })
    }

    /// glint, POV-Ray and Tachyon rendering the scene once each, as processes: their wall
    /// seconds, whether Tachyon's image is all white, POV-Ray's own trace time and rays.
    fn run(&self, name: &str, nff: &str, threads: usize) -> Result<PeerRun, String> {
        let dir = self.dir.path();
        let scene = dir.join(format!("{name}.nff"));
        if !scene.exists() {
            std::fs::write(&scene, nff).map_err(|e| format!("{}: {e}", scene.display()))?;
        }
        let t = threads.to_string();
        let exe = std::env::current_exe().map_err(|e| format!("cannot find glint itself: {e}"))?;
        let mut glint = Command::new(exe);
        glint.arg("render").arg(&scene).arg("-o").arg(dir.join("g.png")).args(["--quiet", "--threads", &t]);
        let mut run = PeerRun::default();
        run.whole[0] = Some(wall(glint, "glint")?.0);
        if let Some(p) = &self.povray {
            let mut c = Command::new(p);
            c.arg(format!("+I{}", self.pov_dir.join(format!("{name}.pov")).display()))
                .arg(format!("+O{}", dir.join("p.png").display()))
                .args(["+W512", "+H512", "-A", "+Q8", &format!("+WT{t}"), "-D", "+FN"])
                .arg(format!("+HI{}", self.pov_dir.join("whitted.inc").display()));
            let (s, log) = wall(c, "povray")?;
            run.whole[1] = Some(s);
            run.pov_render = pov_trace(&log);
        }
        if let Some(p) = &self.tachyon {
            let mut c = Command::new(p);
            let tga = dir.join("t.tga");
            c.arg(&scene).arg("-o").arg(&tga).args(["-res", "512", "512", "-numthreads", &t]);
            run.whole[2] = Some(wall(c, "tachyon")?.0);
            // Uncompressed 24-bit TGA: an 18-byte header, then the pixels.
            run.tachyon_white =
                std::fs::read(&tga).is_ok_and(|b| b.len() > 18 && b[18..].iter().all(|&x| x == 0xff));
        }
        Ok(run)
    }
}

/// POV-Ray's trace time and its rays (eye and secondary rays, and shadow ray tests) from its
/// statistics (`Trace Time: ... (S seconds)`, `Rays: N`, `Shadow Ray Tests: N ...`).
fn pov_trace(log: &str) -> Option<(f64, u64)> {
    let lines: Vec<&str> = log.split(['\r', '\n']).collect();
    let seconds = lines
        .iter()
        .rev()
        .filter(|l| l.contains("Trace Time:"))
        .find_map(|l| l.rsplit_once('(')?.1.split_whitespace().next()?.parse::<f64>().ok())?;
    let number = |key: &str, at: usize| {
        lines
            .iter()
            .find_map(|l| l.trim_start().strip_prefix(key)?.split_whitespace().nth(at)?.parse::<u64>().ok())
    };
    Some((seconds, number("Rays:", 0)? + number("Shadow Ray Tests:", 0).unwrap_or(0)))
}

/// Wall seconds of running `c` to its end, and what it wrote to stderr; an error if it fails.
fn wall(mut c: Command, what: &str) -> Result<(f64, String), String> {
    let t = Instant::now();
    let out = c.stdout(Stdio::null()).stderr(Stdio::piped()).output().map_err(|e| format!("{what}: {e}"))?;
    let s = t.elapsed().as_secs_f64();
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        return Err(format!("{what} failed: {}", log.lines().last().unwrap_or("")));
    }
    Ok((s, log))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(20_808), "2026-12-21");
    }

    #[test]
    fn published_counts_compare_within_ten_percent() {
        let p =
            Published { primary_hits: Some(100), reflected: Some(0), refracted: None, shadow: Some(1000) };
        let c = |hits, reflected, shadow| RayCounts {
            primary_hits: hits,
            reflected,
            shadow,
            ..Default::default()
        };
        assert!(p.within(&c(110, 0, 900)));
        assert!(!p.within(&c(111, 0, 1000)));
        assert!(!p.within(&c(100, 1, 1000)));
        assert!(!p.within(&c(100, 0, 899)));
    }
}
