//! Tracer benchmark: `spd/balls`, `teapot`, `tetra` and `gears` at
//! 512×512 (their own resolution), all cores, with a same-run baseline.
//!
//! Run with `cargo bench --bench render`. Each measurement runs in a child
//! process (this binary re-invoked) so that its peak memory (VmHWM) is its
//! own. The baseline, measured in the same run on the same machine load,
//! is our own tracer on one thread. The original rayshade's figures
//! (`shared/corpus/spd/reference/README.md`, each scene wrapped in
//! `grid 22 22 22`, its best case): balls 4.1 s at 512×512 (1.39 M rays,
//! 0.34 Mrays/s, from the issue); at 256×256 gears 0.72 s, teapot 0.19 s,
//! tetra 0.07 s, four times that is used as the 512×512 estimate.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use rayshade::diagnostic::Severity;
use rayshade::load::{load_scene, LoadOptions};
use rayshade::render::{render, NoProgress, RenderOptions};

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// CPU time (user + system, all threads) of this process so far, from
/// `/proc/self/stat` (in clock ticks of 1/100 s, Linux's `USER_HZ`).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command name (which may hold spaces):
            // state is field 3, utime 14, stime 15.
            let rest = &s[s.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            let user: f64 = f.get(11)?.parse().ok()?;
            let sys: f64 = f.get(12)?.parse().ok()?;
            Some((user + sys) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// Child mode: `render --child THREADS FILE` prints
/// `wall_s render_s rays peak_kib cpu_s`.
fn child(threads: usize, file: &Path) {
    let start = Instant::now();
    if threads > 0 {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global();
    }
    let mut lo = LoadOptions::default();
    lo.lower.data_file_severity = Severity::Error;
    let Ok(loaded) = load_scene(file, &lo) else {
        println!("NaN NaN 0 0 NaN");
        return;
    };
    let opts = RenderOptions {
        resolution: Some((512, 512)),
        ..Default::default()
    };
    match render(&loaded.scene, &opts, &NoProgress) {
        Ok(r) => println!(
            "{} {} {} {} {}",
            start.elapsed().as_secs_f64(),
            r.seconds,
            r.stats.total_rays(),
            peak_rss_kib(),
            cpu_seconds()
        ),
        Err(_) => println!("NaN NaN 0 0 NaN"),
    }
}

struct Run {
    wall: f64,
    rays: u64,
    kib: u64,
    cpu: f64,
}

fn run(threads: usize, file: &Path, repeats: usize) -> Run {
    let exe = std::env::current_exe().expect("current exe");
    let mut best = Run {
        wall: f64::INFINITY,
        rays: 0,
        kib: 0,
        cpu: f64::NAN,
    };
    for _ in 0..repeats {
        let out = Command::new(&exe)
            .args(["--child", &threads.to_string()])
            .arg(file)
            .output()
            .expect("run child");
        let text = String::from_utf8_lossy(&out.stdout);
        let v: Vec<&str> = text.split_whitespace().collect();
        let wall: f64 = v.first().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
        if wall < best.wall {
            best = Run {
                wall,
                rays: v.get(2).and_then(|s| s.parse().ok()).unwrap_or(0),
                kib: v.get(3).and_then(|s| s.parse().ok()).unwrap_or(0),
                cpu: v.get(4).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN),
            };
        }
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() >= 4 && args[1] == "--child" {
        child(args[2].parse().unwrap_or(0), Path::new(&args[3]));
        return;
    }
    let spd = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/spd");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("tracer benchmark: 512×512, {cores} cores; best of 3, wall time including loading");
    println!(
        "  {:8} {:>9} {:>7} {:>8} {:>9} {:>8} | {:>9} {:>7} | {:>9} {:>7}",
        "scene",
        "wall s",
        "CPU s",
        "Mrays",
        "Mrays/s",
        "MiB",
        "1 thread",
        "scale",
        "original",
        "faster"
    );
    for (name, original) in [
        ("balls", 4.1),
        ("teapot", 0.19 * 4.0),
        ("tetra", 0.07 * 4.0),
        ("gears", 0.72 * 4.0),
    ] {
        let file = spd.join(format!("{name}.ray"));
        if !file.exists() {
            println!("  {name}: missing ({})", file.display());
            continue;
        }
        let all = run(0, &file, 3);
        let one = run(1, &file, 1);
        println!(
            "  {name:8} {:9.3} {:7.2} {:8.2} {:9.2} {:8.1} | {:9.3} {:6.2}x | {:9.2} {:6.1}x",
            all.wall,
            all.cpu,
            all.rays as f64 / 1e6,
            all.rays as f64 / all.wall / 1e6,
            all.kib as f64 / 1024.0,
            one.wall,
            one.wall / all.wall,
            original,
            original / all.wall
        );
    }
    println!("  (original: rayshade 4.0.6 with the scene in grid 22 22 22; balls measured at 512×512, the others 4× their 256×256 time)");
    println!("  (CPU s: user + system time of the best run, all threads, 10 ms resolution)");
}
