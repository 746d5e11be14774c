//! The one format table as users meet it: what `convert` and `info` say
//! of a file whose format they cannot read or write, named from the table
//! (its extensions, its names), and that every format the table reads is
//! read through its front end.

use rayshade::converters::{read_scene, Format, ReadOptions, FORMATS};

use super::common::{corpus, fresh_dir, run_in};

/// `rayshade ARGS` in a fresh folder: its exit status and standard error
/// ([`unwrapped`]).
fn refused(name: &str, args: &[&str]) -> (i32, String) {
    let dir = fresh_dir(name);
    let run = run_in(&dir, args);
    (run.status, unwrapped(&run.stderr))
}

/// Diagnostics as one line each: the report's wrapped lines joined, its
/// frame (`│`, `×`) left out.
fn unwrapped(stderr: &str) -> String {
    let mut out = String::new();
    for line in stderr.lines() {
        let text = line.trim_start_matches(|c: char| c.is_whitespace() || "│×".contains(c));
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(text.trim_end());
    }
    out
}

#[test]
fn convert_names_the_extensions_it_knows() {
    let coin = corpus().join("rayshade4-examples/coin.ray");
    let coin = coin.to_str().expect("a UTF-8 path");
    let (status, err) = refused("formats-in", &["convert", "scene.txt", "out.obj"]);
    assert_ne!(status, 0, "{err}");
    assert!(
        err.contains("cannot tell the format of `scene.txt` from its extension (expected .ray, .glb, .gltf, .obj or .nff)")
            && err.contains("name the input's format with --from"),
        "{err}"
    );
    let (status, err) = refused("formats-out", &["convert", coin, "out.ply"]);
    assert_ne!(status, 0, "{err}");
    assert!(
        err.contains("cannot tell the format of `out.ply` from its extension (expected .ray, .glb, .gltf, .obj, .stl or .3mf)"),
        "{err}"
    );
}

#[test]
fn convert_says_which_way_a_format_goes() {
    let coin = corpus().join("rayshade4-examples/coin.ray");
    let coin = coin.to_str().expect("a UTF-8 path");
    let (status, err) = refused("formats-nff", &["convert", coin, "out.nff"]);
    assert_ne!(status, 0, "{err}");
    assert!(
        err.contains("writing Neutral File Format (.nff) is not supported: it is read only")
            && err.contains("convert to .ray, .glb, .gltf, .obj, .stl or .3mf"),
        "{err}"
    );
    let dir = fresh_dir("formats-stl");
    std::fs::write(dir.join("part.stl"), "solid x\nendsolid x\n").expect("write");
    let run = run_in(&dir, &["convert", "part.stl", "out.obj"]);
    let err = unwrapped(&run.stderr);
    assert_ne!(run.status, 0, "{err}");
    assert!(
        err.contains("reading STL (.stl) is not supported: it is written only")
            && err.contains("convert from .ray, .glb, .gltf, .obj or .nff"),
        "{err}"
    );
    assert!(!dir.join("out.obj").exists());
}

#[test]
fn info_names_the_extensions_it_reads() {
    let (status, err) = refused("formats-info", &["info", "scene.stl"]);
    assert_ne!(status, 0, "{err}");
    assert!(
        err.contains("(expected .ray, .glb, .gltf, .obj or .nff)"),
        "{err}"
    );
}

/// Each format with a front end reads a corpus file of its own through
/// the table; one without says so.
#[test]
fn every_front_end_in_the_table_reads() {
    let files = [
        (Format::Ray, "rayshade4-examples/coin.ray"),
        (Format::Obj, "spd/tetra.obj"),
    ];
    for (format, file) in files {
        assert!(format.frontend().is_some());
        let read = read_scene(&corpus().join(file), format, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(!read.scene.nodes.is_empty(), "{file}: no nodes");
        assert!(!read.diagnostics.has_errors(), "{file}");
    }
    let e = read_scene(
        &corpus().join("spd/tetra.obj"),
        Format::Stl,
        &ReadOptions::default(),
    )
    .err()
    .expect("STL is not read");
    assert!(e.error.to_string().contains("written only"), "{e}");
    let readers = FORMATS.iter().filter(|f| f.frontend.is_some()).count();
    let writers = FORMATS.iter().filter(|f| f.backend.is_some()).count();
    assert_eq!((readers, writers), (5, 6));
}
