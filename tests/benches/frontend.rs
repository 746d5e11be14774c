//! Front-end benchmark: preprocess + parse + lower a generated scene of
//! 1,000,000 spheres (~42 MB), and `spd/gears.ray`.
//!
//! Run with `cargo bench --bench frontend`. Each measurement runs in a child
//! process (this binary re-invoked) so that its peak memory (VmHWM) is its
//! own. Baselines measured in the same run: reading the file, GNU `cpp`
//! on it (the original rayshade pipes its input through cpp by default),
//! and the original's own `-u` parse of it (`../shared/anchor/rayshade -u
//! -R 1 1`: its parse, its grid and one pixel, a whole process).
//!
//! `-- --write-docs` writes the table into docs/benchmarks.md (section
//! `frontend`, through `common/report.rs`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;

use common::process::{self, original_parse, peak_rss_kib, run};
use common::report::{Report, Row};
use common::scene::generate;

/// Child mode: `frontend --child MODE FILE` prints `seconds peak_kib extra`.
fn child(mode: &str, file: &Path) {
    let start = Instant::now();
    let extra = match mode {
        "read" => std::fs::read(file)
            .map(|b| b.len())
            .unwrap_or(0)
            .to_string(),
        "parse" => {
            // Lex and parse only, items dropped: the syntax cost alone.
            struct Null(usize);
            impl rayshade::syntax::parser::Sink for Null {
                fn item(&mut self, _: rayshade::syntax::ast::Item) {
                    self.0 += 1;
                }
                fn begin_aggregate(&mut self, _: rayshade::syntax::ast::AggregateHead) {}
                fn end_aggregate(&mut self, _: rayshade::syntax::ast::AggregateTail) {}
            }
            let text = std::fs::read_to_string(file).unwrap_or_default();
            let unit = rayshade::span::SourceUnit::from_text("bench.ray", &text);
            let mut diags = rayshade::diagnostic::Diagnostics::new();
            let mut sink = Null(0);
            rayshade::syntax::parser::parse(
                &unit,
                rayshade::syntax::lexer::LexOptions { cpp: false },
                &mut sink,
                &mut diags,
            );
            format!("{} items, {} errors", sink.0, diags.error_count())
        }
        "cpp" | "no-cpp" => {
            let mut options = rayshade::load::LoadOptions::default();
            options.preprocess.enabled = mode == "cpp";
            match rayshade::load::load_scene(file, &options) {
                Ok(loaded) => format!(
                    "{} nodes, {} errors",
                    loaded.scene.nodes.len(),
                    loaded.diagnostics.error_count()
                ),
                Err(e) => format!("error: {:?}", e.error),
            }
        }
        _ => String::new(),
    };
    let secs = start.elapsed().as_secs_f64();
    println!("{secs} {} {extra}", peak_rss_kib());
}

/// Instructions (all threads) of a `no-cpp` load of `file` under
/// callgrind: a figure that does not depend on the machine's load. `None`
/// without valgrind.
fn instructions(file: &Path) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let out = Command::new("valgrind")
        .args([
            "--tool=callgrind",
            "--callgrind-out-file=/dev/null",
            "--separate-threads=no",
        ])
        .arg(&exe)
        .args(["--child", "no-cpp"])
        .arg(file)
        .output()
        .ok()?;
    let log = String::from_utf8_lossy(&out.stderr);
    let line = log.lines().find(|l| l.contains("Collected :"))?;
    line.rsplit(':')
        .next()?
        .trim()
        .replace(',', "")
        .parse()
        .ok()
}

fn time_cpp(file: &Path) -> Option<f64> {
    let start = Instant::now();
    let status = Command::new("cpp")
        .arg(file)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .ok()?;
    status.success().then(|| start.elapsed().as_secs_f64())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() >= 4 && args[1] == "--child" {
        child(&args[2], Path::new(&args[3]));
        return;
    }
    let mut report = Report::start("frontend", "baseline", "see each row");
    report
        .mode("1,000,000 generated spheres (41 MB) and `spd/gears.ray`; callgrind on 100,000 spheres")
        .statistic("best of 3 child processes (gears: 5), each timing its own work (`Instant`) and its peak memory (`VmHWM`); the original is best of 3 whole processes (wall from the parent, `ru_maxrss`)");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = root.join("target/bench-data");
    let spheres = target.join("spheres_1000000_v2.ray");
    generate(&spheres, 1_000_000).expect("generate bench scene");
    let bytes = std::fs::metadata(&spheres).map(|m| m.len()).unwrap_or(0);
    let mb = bytes as f64 / 1e6;
    println!("front-end benchmark: {} ({:.1} MB)", spheres.display(), mb);
    let (read_s, read_kib, _) = run("read", &spheres, 3);
    println!(
        "  baseline read file        {read_s:8.3} s  {:7.1} MiB",
        read_kib as f64 / 1024.0
    );
    report.row(Row::new(
        "read the file (baseline)",
        format!("{read_s:.3} s, {:.1} MiB", read_kib as f64 / 1024.0),
    ));
    if let Some(cpp_s) = time_cpp(&spheres) {
        println!("  baseline GNU cpp          {cpp_s:8.3} s");
        report.row(Row::new(
            "GNU `cpp` on the file (one run)",
            format!("{cpp_s:.3} s"),
        ));
    }
    let original = root.join("../shared/anchor/rayshade");
    let theirs = best_of_original(&original, &spheres);
    if let Some(o) = theirs {
        println!(
            "  the original -u -R 1 1    {:8.3} s  {:7.1} MiB  (whole process)",
            o.wall,
            o.mib()
        );
    }
    let (s, kib, extra) = run("parse", &spheres, 3);
    println!(
        "  lex+parse only            {s:8.3} s  {:7.1} MiB  {:6.0} MB/s  [{extra}]",
        kib as f64 / 1024.0,
        mb / s
    );
    report.row(
        Row::new(
            "lex + parse only (items dropped); ratio: ours / the read",
            format!("{s:.3} s, {:.1} MiB", kib as f64 / 1024.0),
        )
        .baseline(format!("read {read_s:.3} s"))
        .ratio(s / read_s),
    );
    for mode in ["no-cpp", "cpp"] {
        let (s, kib, extra) = run(mode, &spheres, 3);
        let mib = kib as f64 / 1024.0;
        println!(
            "  load ({mode:6})             {s:8.3} s  {mib:7.1} MiB  {:6.0} MB/s  {:.1}x the read  [{extra}]",
            mb / s,
            s / read_s
        );
        let what = if mode == "cpp" {
            "load, built-in cpp"
        } else {
            "load `-u` (no cpp)"
        };
        report.row(
            Row::new(
                format!("{what}; ratio: ours / the read"),
                format!("{s:.3} s, {mib:.1} MiB"),
            )
            .baseline(format!("read {read_s:.3} s"))
            .ratio(s / read_s),
        );
        if let Some(o) = theirs {
            println!(
                "    vs the original rayshade -u ({:.3} s, {:.1} MiB, this run): {:.1}x faster, {:.2}x the memory",
                o.wall,
                o.mib(),
                o.wall / s,
                mib / o.mib()
            );
            report.row(
                Row::new(
                    format!("{what}; ratio: the original's whole process / our load"),
                    format!("{s:.3} s, {mib:.1} MiB"),
                )
                .baseline(format!("{:.3} s, {:.1} MiB", o.wall, o.mib()))
                .ratio(o.wall / s)
                .target(
                    "≥ 10× in time, ≤ its memory (issue 16; whole processes: `render-front-end`)",
                    o.wall / s >= 10.0 && mib <= o.mib(),
                ),
            );
        }
    }
    // The instruction count of a smaller file of the same kind (callgrind
    // is slow): per sphere, it is the load-independent figure to compare.
    let small = target.join("spheres_100000_v2.ray");
    generate(&small, 100_000).expect("generate small bench scene");
    match instructions(&small) {
        Some(n) => {
            println!(
                "  instructions (callgrind, 100,000 spheres, -u): {n}, {:.0} per sphere",
                n as f64 / 100_000.0
            );
            report.row(Row::new(
                "instructions per sphere (callgrind, 100,000 spheres, `-u`, all threads)",
                format!("{:.0}", n as f64 / 100_000.0),
            ));
        }
        None => println!("  instructions: valgrind not found, not measured"),
    }
    let gears = root.join("../shared/corpus/spd/gears.ray");
    if gears.exists() {
        let gbytes = std::fs::metadata(&gears).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
        let (s, kib, extra) = run("cpp", &gears, 5);
        println!(
            "  spd/gears.ray ({gbytes:.2} MB)    {s:8.4} s  {:7.1} MiB  {:6.0} MB/s  [{extra}]",
            kib as f64 / 1024.0,
            gbytes / s
        );
        report.row(Row::new(
            format!("`spd/gears.ray` ({gbytes:.2} MB), load with cpp"),
            format!(
                "{s:.4} s, {:.1} MiB, {:.0} MB/s",
                kib as f64 / 1024.0,
                gbytes / s
            ),
        ));
    }
    report.finish();
}

/// The original's `-u` parse of `scene`, best of 3 whole processes; `None`
/// without the original.
fn best_of_original(original: &Path, scene: &Path) -> Option<process::Measure> {
    if !original.exists() {
        println!(
            "  the original: {} not found, not measured",
            original.display()
        );
        return None;
    }
    process::best_of(3, &[&|| original_parse(original, scene)])[0]
}
