//! Export benchmark: `spd/balls.ray` (7,381 spheres), `spd/gears.ray`
//! (9,345 concave polygons) and `spd/lattice.ray` converted to `.glb` at
//! the default tolerance.
//!
//! Run with `cargo bench --bench export`. Each conversion runs in a child
//! process (this binary re-invoked with `--child SCENE OUT`) so that its
//! peak memory (VmHWM) is its own; the parent prints a table of wall time,
//! peak memory, triangles (expanded and stored) and bytes written.
//! `-- --write-docs` writes it into docs/benchmarks.md (section `export`,
//! through `common/report.rs`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[path = "common/mod.rs"]
mod common;

use common::process::peak_rss_kib;
use common::report::{Report, Row};

use rayshade::converters::{convert, ConvertOptions};
use rayshade::load::LoadOptions;

fn child(scene: &Path, out: &Path) {
    let t = Instant::now();
    let o = convert(
        scene,
        out,
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    let secs = t.elapsed().as_secs_f64();
    let errors = o.diagnostics.error_count();
    let s = o.stats.unwrap_or_default();
    println!(
        "{secs:.3} {} {} {} {} {errors}",
        peak_rss_kib(),
        s.triangles,
        s.stored_triangles,
        s.bytes
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        child(Path::new(&args[i + 1]), Path::new(&args[i + 2]));
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let corpus = root.join("../shared/corpus/spd");
    let out_dir = root.join("tests/tmp/bench");
    if std::fs::create_dir_all(&out_dir).is_err() {
        eprintln!("cannot create {}", out_dir.display());
        std::process::exit(2);
    }
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from(&args[0]));
    let mut report = Report::start("export", "", "");
    report
        .mode("`spd/` balls, gears and lattice → `.glb` at the default tolerance")
        .statistic(
            "one child process per scene (wall from the parent's clock, peak memory its `VmHWM`)",
        );
    let header = "| scene | wall s | peak MiB | triangles drawn | triangles stored | .glb bytes |\n|---|---:|---:|---:|---:|---:|";
    println!("{header}");
    for name in ["balls", "gears", "lattice"] {
        let scene = corpus.join(format!("{name}.ray"));
        let out = out_dir.join(format!("{name}.glb"));
        let t = Instant::now();
        let o = Command::new(&exe)
            .arg("--child")
            .arg(&scene)
            .arg(&out)
            .output();
        let wall = t.elapsed().as_secs_f64();
        let Ok(o) = o else {
            println!("| {name} | failed to start | | | | |");
            continue;
        };
        let text = String::from_utf8_lossy(&o.stdout);
        let f: Vec<&str> = text.split_whitespace().collect();
        if f.len() < 6 || f[5] != "0" {
            println!(
                "| {name} | failed: {text} {} |",
                String::from_utf8_lossy(&o.stderr)
            );
            continue;
        }
        let kib: f64 = f[1].parse().unwrap_or(0.0);
        let line = format!(
            "| {name} | {wall:.2} | {:.0} | {} | {} | {} |",
            kib / 1024.0,
            f[2],
            f[3],
            f[4]
        );
        println!("{line}");
        report.row(Row::new(
            format!("`{name}.ray` → `.glb`"),
            format!(
                "{wall:.2} s, {:.0} MiB, {} triangles drawn ({} stored), {} bytes",
                kib / 1024.0,
                f[2],
                f[3],
                f[4]
            ),
        ));
    }
    report.finish();
}
