//! STL and 3MF, for 3D printing (issue 17 §3): every closed solid of the
//! fixtures and the corpus, as binary STL, ASCII STL and 3MF, is a solid
//! to trimesh (watertight, volume within 2 % of the analytic value) and
//! manifold3d, and every 3MF reads in lib3mf without a warning, with its
//! build items, unit and colours (through `tests/solids_clients.py`); open
//! surfaces are left out with RS916, a scene of nothing else writes
//! nothing (RS917); binary STL's header and count are exact; `--ascii` and
//! `--unit` are refused for other outputs.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use rayshade::converters::print::Unit;
use rayshade::converters::{convert, ConvertOptions};
use rayshade::diagnostic::{codes, Severity};

use crate::convert::{corpus, corpus_scenes, load_options};
use crate::solids::{
    closed_volume, export_with, fixture, fixtures, has_csg, load, run_clients, tmp,
};

/// The venv's Python with trimesh, manifold3d and lib3mf, or `None` with
/// a message (the client checks are skipped, visibly).
fn venv_python() -> Option<PathBuf> {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/venv/bin/python");
    if !python.exists() {
        eprintln!(
            "SKIPPED: the Python venv with trimesh, manifold3d and lib3mf is not there: run .ci/run (it makes tests/tmp/venv)"
        );
        return None;
    }
    Some(python)
}

fn ascii() -> ConvertOptions {
    ConvertOptions {
        stl_ascii: true,
        ..ConvertOptions::default()
    }
}

/// The checks of one scene written as binary STL, ASCII STL (when `stl`)
/// and 3MF; `extra` is added to the 3MF's check (objects, unit, colours).
fn print_checks(
    input: &Path,
    stem: &str,
    volume: Option<f64>,
    stl: bool,
    extra: serde_json::Value,
) -> Vec<serde_json::Value> {
    let mut checks = Vec::new();
    let mut outputs = vec![(format!("{stem}.3mf"), ConvertOptions::default())];
    if stl {
        outputs.push((format!("{stem}.stl"), ConvertOptions::default()));
        outputs.push((format!("{stem}-ascii.stl"), ascii()));
    }
    for (name, options) in outputs {
        let out = tmp(&name);
        export_with(input, &out, &options);
        let mut check = serde_json::json!({
            "file": out, "volume": volume, "meshes": null,
            // 3MF meshes are indexed: each item is closed as lib3mf reads it.
            "as_loaded": name.ends_with(".3mf"),
        });
        if name.ends_with(".3mf") {
            for (k, v) in extra.as_object().into_iter().flatten() {
                check[k] = v.clone();
            }
        }
        checks.push(check);
    }
    checks
}

#[test]
fn printed_solids_are_solids_to_trimesh_manifold3d_and_lib3mf() {
    let Some(python) = venv_python() else { return };
    let mut checks = Vec::new();
    let mirrored = 2.0 * (1.0 - PI / 48.0);
    let extra = |name: &str| match name {
        // Two boxes of one mesh: two solids, two objects and items.
        "box" => serde_json::json!({"objects": 2, "unit": "millimeter", "colors": ["#999999"]}),
        // A named object twice: one object of components, two items.
        "instances" | "mirrored" => serde_json::json!({"objects": 2}),
        "two-surfaces" => serde_json::json!({"objects": 1, "colors": ["#FF0000", "#0000FF"]}),
        _ => serde_json::json!({"unit": "millimeter"}),
    };
    let mut scenes = fixtures();
    scenes.push(("mirrored", Some(mirrored)));
    for (name, volume) in scenes {
        let input = fixture(&format!("{name}.ray"));
        checks.extend(print_checks(
            &input,
            &format!("print-{name}"),
            volume,
            true,
            extra(name),
        ));
    }
    // Corpus scenes of closed solids only; STL where it stays small (shells
    // is 5,761 spheres, one shared mesh: one 3MF object).
    for (scene, stl) in [
        ("rayshade4-examples/planet.ray", true),
        ("spd/shells.ray", false),
    ] {
        let input = corpus().join(scene);
        let volume = closed_volume(&load(&input)).expect("only spheres, boxes and tori");
        let stem = format!(
            "print-corpus-{}",
            input.file_stem().unwrap().to_string_lossy()
        );
        checks.extend(print_checks(
            &input,
            &stem,
            Some(volume),
            stl,
            serde_json::json!({}),
        ));
    }
    // Every corpus scene with CSG: its solids, the open surfaces beside
    // them (floors, planes) left out.
    let mut csg_scenes = 0;
    for input in corpus_scenes() {
        if !has_csg(&load(&input)) {
            continue;
        }
        csg_scenes += 1;
        let stem = format!(
            "print-corpus-csg-{}",
            input.file_stem().unwrap().to_string_lossy()
        );
        checks.extend(print_checks(
            &input,
            &stem,
            None,
            false,
            serde_json::json!({}),
        ));
    }
    assert!(csg_scenes >= 5, "the corpus has CSG in {csg_scenes} scenes");
    // The unit as asked.
    let out = tmp("print-sphere-cm.3mf");
    let options = ConvertOptions {
        unit: Unit::Centimeter,
        ..ConvertOptions::default()
    };
    export_with(&fixture("sphere.ray"), &out, &options);
    checks.push(serde_json::json!({
        "file": out, "volume": 4.0 / 3.0 * PI * 1.5f64.powi(3), "meshes": null,
        "as_loaded": true, "unit": "centimeter", "objects": 1,
    }));
    run_clients(&python, &checks, &tmp("print-manifest.json"));
}

/// The triangle count of a binary STL, checked against its size.
fn binary_stl_triangles(path: &Path) -> u32 {
    let bytes = std::fs::read(path).expect("written");
    assert!(
        bytes.len() >= 84,
        "{}: shorter than the header",
        path.display()
    );
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap());
    assert_eq!(
        bytes.len(),
        84 + 50 * count as usize,
        "{}: size",
        path.display()
    );
    let header = String::from_utf8_lossy(&bytes[..80]);
    assert!(
        header.starts_with("binary STL by rayshade")
            && header.contains(&format!("{count} triangles")),
        "{header}"
    );
    count
}

#[test]
fn open_surfaces_are_left_out_with_their_diagnostic() {
    let input = fixture("open-surfaces.ray");
    let text = std::fs::read_to_string(&input).unwrap();
    let line_of = |offset: u32| text[..offset as usize].matches('\n').count() + 1;
    let sphere_alone = tmp("print-sphere-alone.stl");
    std::fs::write(tmp("print-sphere-alone.ray"), "sphere 1 0 0 0\n").unwrap();
    export_with(
        &tmp("print-sphere-alone.ray"),
        &sphere_alone,
        &ConvertOptions::default(),
    );
    for (name, options) in [
        ("print-open.stl", ConvertOptions::default()),
        ("print-open-ascii.stl", ascii()),
        ("print-open.3mf", ConvertOptions::default()),
    ] {
        let out = tmp(name);
        let diags = export_with(&input, &out, &options);
        let mut left_out: Vec<(usize, String)> = diags
            .iter()
            .filter(|d| d.code == codes::OPEN_SURFACE_LEFT_OUT)
            .map(|d| {
                let line = d.labels.first().map_or(0, |l| line_of(l.span.start));
                (line, d.message.clone())
            })
            .collect();
        left_out.sort();
        let lines: Vec<usize> = left_out.iter().map(|l| l.0).collect();
        assert_eq!(lines, [3, 5, 6], "{name}: {left_out:#?}");
        for (kind, (_, message)) in ["plane", "triangle", "cylinder"].iter().zip(&left_out) {
            assert!(
                message.contains(&format!("`{kind}` is an open surface")),
                "{message}"
            );
        }
        if name == "print-open.stl" {
            // The sphere alone, triangle for triangle.
            assert_eq!(
                binary_stl_triangles(&out),
                binary_stl_triangles(&sphere_alone)
            );
        }
    }
    if let Some(python) = venv_python() {
        let checks: Vec<serde_json::Value> =
            ["print-open.stl", "print-open-ascii.stl", "print-open.3mf"]
                .iter()
                .map(|name| {
                    serde_json::json!({
                        "file": tmp(name), "volume": 4.0 / 3.0 * PI, "meshes": null,
                        "as_loaded": name.ends_with(".3mf"),
                    })
                })
                .collect();
        run_clients(&python, &checks, &tmp("print-open-manifest.json"));
    }
}

#[test]
fn a_scene_of_open_surfaces_writes_nothing() {
    let input = fixture("only-open.ray");
    for (name, options) in [
        ("print-only-open.stl", ConvertOptions::default()),
        ("print-only-open-ascii.stl", ascii()),
        ("print-only-open.3mf", ConvertOptions::default()),
    ] {
        let out = tmp(name);
        let _ = std::fs::remove_file(&out);
        let o = convert(&input, &out, &options, &load_options(&input));
        assert!(o.stats.is_none(), "{name}: nothing written");
        assert!(!out.exists(), "{name}: no file");
        let errors: Vec<_> = o
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .collect();
        assert_eq!(errors.len(), 1, "{name}: {errors:#?}");
        assert_eq!(errors[0].code, codes::NO_SOLID);
        assert!(
            errors[0].message.contains("no closed solid"),
            "{}",
            errors[0].message
        );
        let left_out = o
            .diagnostics
            .iter()
            .filter(|d| d.code == codes::OPEN_SURFACE_LEFT_OUT)
            .count();
        assert_eq!(left_out, 2, "{name}: the plane and the disc");
    }
}

#[test]
fn ascii_stl_has_a_solid_per_top_level_solid() {
    let out = tmp("print-instances-names.stl");
    export_with(&fixture("instances.ray"), &out, &ascii());
    let text = std::fs::read_to_string(&out).unwrap();
    let solids: Vec<&str> = text.lines().filter(|l| l.starts_with("solid ")).collect();
    let ends = text.lines().filter(|l| l.starts_with("endsolid ")).count();
    assert_eq!(solids, ["solid rounded_1", "solid rounded_2"]);
    assert_eq!(ends, 2);
    let facets = text
        .lines()
        .filter(|l| l.starts_with("facet normal "))
        .count();
    let binary = tmp("print-instances-names-binary.stl");
    export_with(
        &fixture("instances.ray"),
        &binary,
        &ConvertOptions::default(),
    );
    assert_eq!(facets as u32, binary_stl_triangles(&binary));
}

fn rayshade(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the binary runs")
}

#[test]
fn print_options_are_refused_for_other_outputs() {
    let input = fixture("sphere.ray");
    let input = input.to_str().unwrap();
    for (args, out, expect) in [
        (
            vec!["--ascii"],
            "print-refused.glb",
            "--ascii only applies to .stl output",
        ),
        (
            vec!["--ascii"],
            "print-refused.3mf",
            "--ascii only applies to .stl output",
        ),
        (
            vec!["--unit", "cm"],
            "print-refused.stl",
            "--unit only applies to .3mf output",
        ),
        (
            vec!["--unit", "in"],
            "print-refused.obj",
            "--unit only applies to .3mf output",
        ),
    ] {
        let out = tmp(out);
        let _ = std::fs::remove_file(&out);
        let mut all = vec!["convert", input, out.to_str().unwrap()];
        all.extend(args);
        let run = rayshade(&all);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(expect), "{all:?}: {stderr}");
        assert!(!out.exists(), "{all:?}: nothing written");
    }
    let out = tmp("print-allowed.3mf");
    let run = rayshade(&["convert", input, out.to_str().unwrap(), "--unit", "in"]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stl = tmp("print-allowed.stl");
    let run = rayshade(&["convert", input, stl.to_str().unwrap(), "--ascii"]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(std::fs::read_to_string(&stl)
        .unwrap()
        .starts_with("solid sphere_1\n"));
}
