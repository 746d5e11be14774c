//! Lint benchmark: `rayshade lint` on the generated 1,000,000-sphere scene
//! (`tests/benches/frontend.rs` makes it) against its parse, and on
//! `spd/gears.ray` (9,345 concave polygons).
//!
//! Run with `cargo bench --bench lint`. Each measurement runs in a child
//! process (this binary re-invoked), best of a few runs, so that its time
//! and peak memory (VmHWM) are its own. The baseline is measured in the same
//! run: loading the file (preprocess, parse, lower), which lint does first.
//! Targets (issue 3): lint costs less than 2x the parse of the big file;
//! gears under a second. `-- --write-docs` writes the table into
//! docs/benchmarks.md (section `lint`, through `common/report.rs`).

use std::path::{Path, PathBuf};
use std::time::Instant;

// The scene generator and the child-process runner are the front-end
// benchmark's, so that both measure the same file the same way.
#[path = "common/mod.rs"]
mod common;

use common::process::{peak_rss_kib, run};
use common::report::{Report, Row};
use common::scene::generate;

/// Child mode: `lint --child MODE FILE` prints `seconds peak_kib extra`.
fn child(mode: &str, file: &Path) {
    use rayshade::lint::config::{build_settings, Overrides};
    let start = Instant::now();
    let options = rayshade::load::LoadOptions::default();
    let extra = match rayshade::load::load_scene(file, &options) {
        Err(e) => format!("error: {:?}", e.error),
        Ok(loaded) if mode == "load" => format!(
            "{} nodes, {} diagnostics",
            loaded.scene.nodes.len(),
            loaded.diagnostics.as_slice().len()
        ),
        Ok(loaded) => {
            let o = Overrides {
                deep: mode == "lint-deep",
                ..Overrides::default()
            };
            match build_settings(None, &o) {
                Ok(settings) => {
                    let r = rayshade::lint::lint_loaded(loaded, &settings);
                    let d = &r.diagnostics;
                    format!(
                        "{} errors, {} warnings, {} shown",
                        d.error_count(),
                        d.warning_count(),
                        d.as_slice().len()
                    )
                }
                Err(e) => format!("error: {e:?}"),
            }
        }
    };
    let secs = start.elapsed().as_secs_f64();
    println!("{secs} {} {extra}", peak_rss_kib());
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "met"
    } else {
        "MISSED"
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() >= 4 && args[1] == "--child" {
        child(&args[2], Path::new(&args[3]));
        return;
    }
    let mut report = Report::start("lint", "baseline: the load", "lint / load");
    report
        .mode("1,000,000 generated spheres (41 MB), `spd/gears.ray`, `tests/fixtures/lint/guide.ray` with `--deep`")
        .statistic("best of 3 child processes (gears and guide: 5), each timing its own work (`Instant`) and its peak memory (`VmHWM`)");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let spheres = root.join("target/bench-data/spheres_1000000_v2.ray");
    generate(&spheres, 1_000_000).expect("generate bench scene");
    let mb = std::fs::metadata(&spheres).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
    println!("lint benchmark: {} ({mb:.1} MB)", spheres.display());
    let (load_s, load_kib, load_extra) = run("load", &spheres, 3);
    println!(
        "  baseline load (parse)     {load_s:8.3} s  {:7.1} MiB  [{load_extra}]",
        load_kib as f64 / 1024.0
    );
    let (lint_s, lint_kib, lint_extra) = run("lint", &spheres, 3);
    let ratio = lint_s / load_s;
    println!(
        "  lint                      {lint_s:8.3} s  {:7.1} MiB  {ratio:.2}x the parse  [{lint_extra}]",
        lint_kib as f64 / 1024.0
    );
    println!(
        "    target < 2x the parse: {} ({:.2}x the memory)",
        verdict(ratio < 2.0),
        lint_kib as f64 / load_kib.max(1) as f64
    );
    let mib = |k: u64| k as f64 / 1024.0;
    report
        .row(
            Row::new("1M spheres: lint, s", format!("{lint_s:.3}"))
                .baseline(format!("{load_s:.3}"))
                .ratio(ratio)
                .target("< 2× the load (issue 3)", ratio < 2.0),
        )
        .row(
            Row::new(
                "1M spheres: lint, peak MiB",
                format!("{:.1}", mib(lint_kib)),
            )
            .baseline(format!("{:.1}", mib(load_kib)))
            .ratio(lint_kib as f64 / load_kib.max(1) as f64),
        );
    let gears = root.join("../shared/corpus/spd/gears.ray");
    if gears.exists() {
        let (gl, gl_kib, _) = run("load", &gears, 5);
        let (g, g_kib, extra) = run("lint", &gears, 5);
        println!(
            "  spd/gears.ray load        {gl:8.4} s  {:7.1} MiB",
            gl_kib as f64 / 1024.0
        );
        println!(
            "  spd/gears.ray lint        {g:8.4} s  {:7.1} MiB  {:.2}x its load  [{extra}]",
            g_kib as f64 / 1024.0,
            g / gl
        );
        println!("    target < 1 s: {}", verdict(g < 1.0));
        report.row(
            Row::new("`spd/gears.ray`: lint, s", format!("{g:.4}"))
                .baseline(format!("{gl:.4}"))
                .ratio(g / gl)
                .target("< 1 s (issue 3)", g < 1.0),
        );
    }
    // --deep on the guide's CSG examples: the price of the kernel.
    let guide = root.join("tests/fixtures/lint/guide.ray");
    if guide.exists() {
        let (f, _, _) = run("lint", &guide, 5);
        let (d, d_kib, extra) = run("lint-deep", &guide, 5);
        println!(
            "  guide.ray lint --deep     {d:8.4} s  {:7.1} MiB  {:.1}x without --deep  [{extra}]",
            d_kib as f64 / 1024.0,
            d / f
        );
        report.row(
            Row::new("`guide.ray`: lint `--deep`, s", format!("{d:.4}"))
                .baseline(format!("without `--deep` {f:.4}"))
                .ratio(d / f),
        );
    }
    report.finish();
}
