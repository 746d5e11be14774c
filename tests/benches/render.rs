//! The `render` command as users run it, side by side with the original.
//!
//! `cargo bench --bench render [-- --quick] [--front-end] [--runs N] [--ours PATH]` runs our CLI
//! binary (`rayshade render -q -R W H [-S 3] -O out.png SCENE`) and the
//! original rayshade 4.0.6 (`../shared/anchor/rayshade`, given its best
//! case: a copy of the scene with everything from the first `surface` on
//! wrapped in one `grid 22 22 22 … end`, written to `target/bench-data/`,
//! and `-u` since the SPD scenes need no preprocessor) as child processes,
//! one after the other, for `spd/` balls, teapot, tetra, gears, mount and
//! rings at 512² and at 1024² with `-S 3`. Each child's wall time, CPU time
//! (user + system, from `wait4`) and peak memory (`ru_maxrss`) are taken;
//! the best of N runs by wall time is kept, and the ratio original/ours is
//! of figures measured in the same run, alternating the two programs, so
//! the load of the shared machine touches both alike.
//!
//! Our run is split into phases by its hidden `--phase-times` flag: load
//! (read, preprocess, parse, lower), build (the world and its BVHs), trace
//! (tracing and shading every pixel), encode (PNG), write (the safe write:
//! temporary file, fsync, rename); "rest" is the wall time not in a phase
//! (exec, dynamic linking, thread start, exit).
//!
//! Then the front end as users run it: `rayshade check` (and `check -u`)
//! of the generated 1,000,000-sphere scene (`frontend.rs` makes it, 41 MB,
//! in one `grid 100 100 100`) against the original's parse of it (`-u -R 1
//! 1`: its parse, its grid and one pixel), the same way.
//!
//! The output is Markdown tables (the tracer section of
//! docs/benchmarks.md is this output pasted), with the machine and its
//! load average before and after.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

#[allow(dead_code)]
#[path = "frontend.rs"]
mod frontend;

/// One child's figures.
#[derive(Clone, Copy)]
struct Measure {
    wall: f64,
    cpu: f64,
    /// Peak resident memory, KiB.
    maxrss: i64,
}

/// Runs `cmd` to the end with its output discarded (standard error kept
/// when `keep_stderr`), and measures it. `None` if it did not exit 0.
fn measure(mut cmd: Command, keep_stderr: bool) -> Option<(Measure, String)> {
    cmd.stdout(Stdio::null()).stdin(Stdio::null());
    cmd.stderr(if keep_stderr {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    let start = Instant::now();
    let mut child = cmd.spawn().ok()?;
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: an all-zero `rusage` is a valid value of this plain C struct.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our own child, not yet waited for (`Child` is
    // dropped without `wait`); `status` and `ru` are valid for writes.
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let wall = start.elapsed().as_secs_f64();
    if got != pid || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        return None;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some((
        Measure {
            wall,
            cpu: secs(ru.ru_utime) + secs(ru.ru_stime),
            maxrss: ru.ru_maxrss,
        },
        err,
    ))
}

/// The scene with everything from the first `surface` on in one grid: the
/// original's best case (../shared/anchor/README.md).
fn grid_copy(scene: &Path, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(scene).expect("scene readable");
    let wrapped = match text.find("\nsurface") {
        Some(i) => format!("{}\ngrid 22 22 22{}\nend\n", &text[..i], &text[i..]),
        None => text,
    };
    let out = dir.join(scene.file_name().expect("scene file name"));
    std::fs::write(&out, wrapped).expect("write the grid copy");
    out
}

/// `phases: load 0.01 build 0.002 …` from our stderr.
fn phases(stderr: &str) -> Vec<(String, f64)> {
    let Some(line) = stderr.lines().find(|l| l.starts_with("phases:")) else {
        return Vec::new();
    };
    let f: Vec<&str> = line["phases:".len()..].split_whitespace().collect();
    f.chunks(2)
        .filter_map(|c| Some((c.first()?.to_string(), c.get(1)?.parse().ok()?)))
        .collect()
}

fn uptime() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

struct Config {
    size: u32,
    samples: Option<u32>,
}

impl Config {
    fn label(&self) -> String {
        match self.samples {
            Some(s) => format!("{}² -S {s}", self.size),
            None => format!("{}²", self.size),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let runs: usize = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(if quick { 2 } else { 3 });
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // `--ours PATH`: another build of ours (e.g. the release binary, or an
    // older one for a same-run comparison).
    let ours = args
        .iter()
        .position(|a| a == "--ours")
        .and_then(|i| args.get(i + 1))
        .map_or_else(
            || PathBuf::from(env!("CARGO_BIN_EXE_rayshade")),
            PathBuf::from,
        );
    let original = root.join("../shared/anchor/rayshade");
    let spd = root.join("../shared/corpus/spd");
    let data = root.join("target/bench-data/render");
    std::fs::create_dir_all(&data).expect("bench data folder");
    // `--front-end`: only the front-end table.
    let front_end_only = args.iter().any(|a| a == "--front-end");
    let scenes: &[&str] = if front_end_only {
        &[]
    } else if quick {
        &["teapot", "tetra", "mount"]
    } else {
        &["balls", "teapot", "tetra", "gears", "mount", "rings"]
    };
    let mut configs = vec![Config {
        size: 512,
        samples: None,
    }];
    if !quick {
        configs.push(Config {
            size: 1024,
            samples: Some(3),
        });
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let load_before = uptime();
    println!(
        "`cargo bench --bench render{}`: {} ({cores} cores), load average before {load_before}; best of {runs} runs by wall time, ours and the original alternating.",
        if quick { " -- --quick" } else { "" },
        cpu_model(),
    );
    println!();
    println!("| scene | size | original wall s | CPU s | MiB | ours wall s | CPU s | MiB | wall × | CPU × | ours: load | build | trace | encode | write | rest |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for cfg in &configs {
        for name in scenes {
            let scene = spd.join(format!("{name}.ray"));
            let grid = grid_copy(&scene, &data);
            let size = cfg.size.to_string();
            let mut best_orig: Option<Measure> = None;
            let mut best_ours: Option<(Measure, String)> = None;
            for _ in 0..runs {
                let mut c = Command::new(&original);
                c.args(["-u", "-q", "-R", &size, &size]);
                if let Some(s) = cfg.samples {
                    c.args(["-S", &s.to_string()]);
                }
                c.arg("-O").arg(data.join(format!("{name}.orig.mtv")));
                c.arg(&grid).current_dir(&data);
                if let Some((m, _)) = measure(c, false) {
                    if best_orig.map_or(true, |b| m.wall < b.wall) {
                        best_orig = Some(m);
                    }
                }
                let mut c = Command::new(&ours);
                c.args(["render", "-q", "--phase-times", "-R", &size, &size]);
                if let Some(s) = cfg.samples {
                    c.args(["-S", &s.to_string()]);
                }
                c.arg("-O").arg(data.join(format!("{name}.ours.png")));
                c.arg(&scene);
                if let Some((m, err)) = measure(c, true) {
                    if best_ours.as_ref().map_or(true, |b| m.wall < b.0.wall) {
                        best_ours = Some((m, err));
                    }
                }
            }
            let (Some(o), Some((u, err))) = (best_orig, best_ours) else {
                println!(
                    "| {name} | {} | failed | | | | | | | | | | | | | |",
                    cfg.label()
                );
                continue;
            };
            let ph = phases(&err);
            let get = |k: &str| ph.iter().find(|p| p.0 == k).map_or(f64::NAN, |p| p.1);
            let inside: f64 = ph.iter().map(|p| p.1).sum();
            println!(
                "| {name} | {} | {:.3} | {:.3} | {:.1} | {:.3} | {:.3} | {:.1} | **{:.2}** | **{:.2}** | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                cfg.label(),
                o.wall,
                o.cpu,
                o.maxrss as f64 / 1024.0,
                u.wall,
                u.cpu,
                u.maxrss as f64 / 1024.0,
                o.wall / u.wall,
                o.cpu / u.cpu,
                get("load"),
                get("build"),
                get("trace"),
                get("encode"),
                get("write"),
                u.wall - inside,
            );
        }
    }
    println!();
    front_end(&original, &ours, &root, runs);
    println!();
    println!(
        "Load average after: {}. × = original / ours (higher is better for us). Phases are our wall seconds in the best run; rest = wall − phases (exec, linking, thread start, exit).",
        uptime()
    );
}

/// The best of `runs` by wall time of each command, alternating them.
fn best_of(runs: usize, commands: &[&dyn Fn() -> Command]) -> Vec<Option<Measure>> {
    let mut best: Vec<Option<Measure>> = vec![None; commands.len()];
    for _ in 0..runs {
        for (slot, make) in best.iter_mut().zip(commands) {
            if let Some((m, _)) = measure(make(), false) {
                if slot.map_or(true, |b| m.wall < b.wall) {
                    *slot = Some(m);
                }
            }
        }
    }
    best
}

/// `check` of 1,000,000 spheres against the original's parse of them.
fn front_end(original: &Path, ours: &Path, root: &Path, runs: usize) {
    let spheres = root.join("target/bench-data/spheres_1000000_v2.ray");
    frontend::generate(&spheres, 1_000_000).expect("generate the 1M-sphere scene");
    let mb = std::fs::metadata(&spheres).map_or(0.0, |m| m.len() as f64 / 1e6);
    let dir = spheres.parent().expect("bench data folder").to_path_buf();
    let theirs = || {
        let mut c = Command::new(original);
        c.args(["-u", "-q", "-R", "1", "1", "-O", "front.orig.mtv"]);
        c.arg(&spheres).current_dir(&dir);
        c
    };
    let check = |extra: &'static [&'static str]| {
        let spheres = &spheres;
        move || {
            let mut c = Command::new(ours);
            c.arg("check").args(extra).arg("-q").arg(spheres);
            c
        }
    };
    let (check_cpp, check_u) = (check(&[]), check(&["-u"]));
    let best = best_of(runs, &[&theirs, &check_cpp, &check_u]);
    println!("| front end, 1,000,000 spheres ({mb:.0} MB) | wall s | CPU s | MiB | wall × | CPU × | memory × |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let Some(o) = best[0] else {
        println!("| the original `-u -R 1 1` | failed | | | | | |");
        return;
    };
    println!(
        "| the original `-u -R 1 1` | {:.3} | {:.3} | {:.1} | | | |",
        o.wall,
        o.cpu,
        o.maxrss as f64 / 1024.0
    );
    for (label, m) in [
        ("`rayshade check`", best[1]),
        ("`rayshade check -u`", best[2]),
    ] {
        match m {
            Some(u) => println!(
                "| {label} | {:.3} | {:.3} | {:.1} | **{:.2}** | **{:.2}** | {:.2} |",
                u.wall,
                u.cpu,
                u.maxrss as f64 / 1024.0,
                o.wall / u.wall,
                o.cpu / u.cpu,
                u.maxrss as f64 / o.maxrss as f64,
            ),
            None => println!("| {label} | failed | | | | | |"),
        }
    }
    println!("\n× = original / ours; memory × = our peak / the original's (at most 1 asked).");
}
