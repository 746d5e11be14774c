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
//! The output is Markdown tables; `-- --write-docs` writes them into
//! docs/benchmarks.md (sections `render` and `render-front-end`, through
//! `common/report.rs`), with the machine and its load average at the start
//! and at the end.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/mod.rs"]
mod common;

use common::process::{best_of, measure, original_parse, Measure};
use common::report::{self as report, Report, Row};
use common::scene::generate;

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
    let mut report = Report::start("render", "the original", "original / ours");
    report
        .mode(if quick {
            "`--quick`: teapot, tetra and mount at 512²"
        } else {
            "full: balls, teapot, tetra, gears, mount and rings at 512² and at 1024² -S 3"
        })
        .statistic(format!(
            "best of {runs} runs by wall time, ours and the original alternating, each a whole process (wall from the parent's clock, CPU = user + system from `wait4`)"
        ));
    let (cpu, cores) = report::cpu_model();
    println!(
        "`cargo bench --bench render{}`: {cpu} ({cores} cores), load average before {}; best of {runs} runs by wall time, ours and the original alternating.",
        if quick { " -- --quick" } else { "" },
        report::load_average(),
    );
    println!();
    let header = "| scene | size | original wall s | CPU s | MiB | ours wall s | CPU s | MiB | wall × | CPU × | ours: load | build | trace | encode | write | rest |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|";
    println!("{header}");
    let mut detail = vec![header.to_string()];
    for cfg in &configs {
        for name in scenes {
            let line = render_scene(
                name,
                cfg,
                runs,
                &Paths {
                    original: &original,
                    ours: &ours,
                    spd: &spd,
                    data: &data,
                },
                &mut report,
            );
            println!("{line}");
            detail.push(line);
        }
    }
    println!();
    let legend = "× = original / ours (higher is better for us). Phases are our wall seconds in the best run (`--phase-times`); rest = wall − phases (exec, linking, thread start, exit).";
    if !scenes.is_empty() {
        detail.push(format!("\n{legend}"));
        report.detail(detail.join("\n"));
        report.finish();
    }
    let mut front = Report::start("render-front-end", "the original", "original / ours");
    front.mode("`check` and `check -u` of the generated 1,000,000-sphere scene against the original's `-u -R 1 1`").statistic(format!(
        "best of {runs} runs by wall time, alternating, each a whole process (CPU = user + system from `wait4`, memory = peak RSS)"
    ));
    let mut info = Report::start("info", "`rayshade check`", "info / check");
    info.mode("`rayshade info` of the generated 1,000,000-sphere scene against `rayshade check` of it").statistic(format!(
        "best of {runs} runs by wall time, alternating with the front-end table's commands, each a whole process (CPU = user + system from `wait4`)"
    ));
    front_end(&original, &ours, &root, runs, [&mut front, &mut info]);
    front.finish();
    info.finish();
    println!();
    println!("Load average after: {}. {legend}", report::load_average());
}

struct Paths<'a> {
    original: &'a Path,
    ours: &'a Path,
    spd: &'a Path,
    data: &'a Path,
}

/// The targets (issue 16): 5× the wall time and 2.5× less CPU
/// time on balls, teapot, tetra, gears and mount at 512², and on teapot at
/// 1024² -S 3.
fn has_target(name: &str, cfg: &Config) -> bool {
    match cfg.samples {
        None => name != "rings",
        Some(_) => name == "teapot",
    }
}

/// Renders `name` at `cfg` with both programs, alternating, `runs` times;
/// adds its rows to `report` and returns the detail table's line.
fn render_scene(name: &str, cfg: &Config, runs: usize, p: &Paths, report: &mut Report) -> String {
    let scene = p.spd.join(format!("{name}.ray"));
    let grid = grid_copy(&scene, p.data);
    let size = cfg.size.to_string();
    let mut best_orig: Option<Measure> = None;
    let mut best_ours: Option<(Measure, String)> = None;
    for _ in 0..runs {
        let mut c = Command::new(p.original);
        c.args(["-u", "-q", "-R", &size, &size]);
        if let Some(s) = cfg.samples {
            c.args(["-S", &s.to_string()]);
        }
        c.arg("-O").arg(p.data.join(format!("{name}.orig.mtv")));
        c.arg(&grid).current_dir(p.data);
        if let Some((m, _)) = measure(c, false) {
            if best_orig.map_or(true, |b| m.wall < b.wall) {
                best_orig = Some(m);
            }
        }
        let mut c = Command::new(p.ours);
        c.args(["render", "-q", "--phase-times", "-R", &size, &size]);
        if let Some(s) = cfg.samples {
            c.args(["-S", &s.to_string()]);
        }
        c.arg("-O").arg(p.data.join(format!("{name}.ours.png")));
        c.arg(&scene);
        if let Some((m, err)) = measure(c, true) {
            if best_ours.as_ref().map_or(true, |b| m.wall < b.0.wall) {
                best_ours = Some((m, err));
            }
        }
    }
    let label = cfg.label();
    let (Some(o), Some((u, err))) = (best_orig, best_ours) else {
        report.row(Row::new(format!("{name} {label}"), "failed"));
        return format!("| {name} | {label} | failed | | | | | | | | | | | | | |");
    };
    let target = has_target(name, cfg);
    let mut wall = Row::new(format!("{name} {label}, wall s"), format!("{:.3}", u.wall))
        .baseline(format!("{:.3}", o.wall))
        .ratio(o.wall / u.wall);
    let mut cpu = Row::new(format!("{name} {label}, CPU s"), format!("{:.3}", u.cpu))
        .baseline(format!("{:.3}", o.cpu))
        .ratio(o.cpu / u.cpu);
    if target {
        wall = wall.target("≥ 5×", o.wall / u.wall >= 5.0);
        cpu = cpu.target("≥ 2.5×", o.cpu / u.cpu >= 2.5);
    }
    report.row(wall).row(cpu);
    let ph = phases(&err);
    let get = |k: &str| ph.iter().find(|p| p.0 == k).map_or(f64::NAN, |p| p.1);
    let inside: f64 = ph.iter().map(|p| p.1).sum();
    format!(
        "| {name} | {label} | {:.3} | {:.3} | {:.1} | {:.3} | {:.3} | {:.1} | **{:.2}** | **{:.2}** | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
        o.wall,
        o.cpu,
        o.mib(),
        u.wall,
        u.cpu,
        u.mib(),
        o.wall / u.wall,
        o.cpu / u.cpu,
        get("load"),
        get("build"),
        get("trace"),
        get("encode"),
        get("write"),
        u.wall - inside,
    )
}

/// `check` of 1,000,000 spheres against the original's parse of them.
/// And `info` of them against `check` (issue 17: at most 1.5× its time),
/// into the second report.
fn front_end(
    original: &Path,
    ours: &Path,
    root: &Path,
    runs: usize,
    [report, info_report]: [&mut Report; 2],
) {
    let spheres = root.join("target/bench-data/spheres_1000000_v2.ray");
    generate(&spheres, 1_000_000).expect("generate the 1M-sphere scene");
    let mb = std::fs::metadata(&spheres).map_or(0.0, |m| m.len() as f64 / 1e6);
    let theirs = || original_parse(original, &spheres);
    let check = |extra: &'static [&'static str]| {
        let spheres = &spheres;
        move || {
            let mut c = Command::new(ours);
            c.arg("check").args(extra).arg("-q").arg(spheres);
            c
        }
    };
    let (check_cpp, check_u) = (check(&[]), check(&["-u"]));
    let info = || {
        let mut c = Command::new(ours);
        c.arg("info").arg(&spheres);
        c
    };
    let best = best_of(runs, &[&theirs, &check_cpp, &check_u, &info]);
    info_rows(best[1], best[3], info_report);
    println!("| front end, 1,000,000 spheres ({mb:.0} MB) | wall s | CPU s | MiB | wall × | CPU × | memory × |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let Some(o) = best[0] else {
        println!("| the original `-u -R 1 1` | failed | | | | | |");
        report.row(Row::new("the original `-u -R 1 1`", "failed"));
        return;
    };
    println!(
        "| the original `-u -R 1 1` | {:.3} | {:.3} | {:.1} | | | |",
        o.wall,
        o.cpu,
        o.mib()
    );
    for (label, m) in [
        ("`rayshade check`", best[1]),
        ("`rayshade check -u`", best[2]),
    ] {
        let Some(u) = m else {
            println!("| {label} | failed | | | | | |");
            report.row(Row::new(label, "failed"));
            continue;
        };
        println!(
            "| {label} | {:.3} | {:.3} | {:.1} | **{:.2}** | **{:.2}** | {:.2} |",
            u.wall,
            u.cpu,
            u.mib(),
            o.wall / u.wall,
            o.cpu / u.cpu,
            u.mib() / o.mib(),
        );
        report
            .row(
                Row::new(format!("{label}, wall s"), format!("{:.3}", u.wall))
                    .baseline(format!("{:.3}", o.wall))
                    .ratio(o.wall / u.wall)
                    .target("≥ 10×", o.wall / u.wall >= 10.0),
            )
            .row(
                Row::new(format!("{label}, CPU s"), format!("{:.3}", u.cpu))
                    .baseline(format!("{:.3}", o.cpu))
                    .ratio(o.cpu / u.cpu),
            )
            .row(
                Row::new(format!("{label}, peak MiB"), format!("{:.1}", u.mib()))
                    .baseline(format!("{:.1}", o.mib()))
                    .ratio(o.mib() / u.mib())
                    .target("≥ 1× (no more memory)", u.mib() <= o.mib()),
            );
    }
    println!("\n× = original / ours; memory × = our peak / the original's (at most 1 asked).");
}

/// `info` against `check`, both measured in the same run.
fn info_rows(check: Option<Measure>, info: Option<Measure>, report: &mut Report) {
    let (Some(c), Some(i)) = (check, info) else {
        println!("info or check failed");
        report.row(Row::new("`rayshade info`", "failed"));
        return;
    };
    println!(
        "`rayshade info`: {:.3} s wall, {:.3} s CPU, {:.1} MiB ({:.2}× check's wall, {:.2}× its CPU)",
        i.wall,
        i.cpu,
        i.mib(),
        i.wall / c.wall,
        i.cpu / c.cpu
    );
    report
        .row(
            Row::new("`rayshade info`, wall s", format!("{:.3}", i.wall))
                .baseline(format!("{:.3}", c.wall))
                .ratio(i.wall / c.wall)
                .target("≤ 1.5× `check` (issue 17)", i.wall <= 1.5 * c.wall),
        )
        .row(
            Row::new("`rayshade info`, CPU s", format!("{:.3}", i.cpu))
                .baseline(format!("{:.3}", c.cpu))
                .ratio(i.cpu / c.cpu),
        )
        .row(
            Row::new("`rayshade info`, peak MiB", format!("{:.1}", i.mib()))
                .baseline(format!("{:.1}", c.mib()))
                .ratio(i.mib() / c.mib()),
        );
}
