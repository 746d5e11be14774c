//! `rayshade convert` through the binary: exit codes, files, messages.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::corpus;

fn rayshade(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the binary runs")
}

/// `rayshade convert INPUT OUTPUT OPTIONS…`: its exit status and what it
/// wrote on standard error.
fn convert(input: &Path, output: &Path, options: &[&str]) -> (Option<i32>, String) {
    let mut args = vec!["convert", input.to_str().unwrap(), output.to_str().unwrap()];
    args.extend_from_slice(options);
    let o = rayshade(&args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tmp/cli-convert");
    std::fs::create_dir_all(&d).expect("tests/tmp is writable");
    d.join(name)
}

#[test]
fn converts_and_summarises() {
    let input = corpus().join("rayshade4-examples/csg.ray");
    let out = tmp("csg.gltf");
    let _ = std::fs::remove_file(&out);
    let (status, err) = convert(&input, &out, &["--tolerance", "1%", "--up", "z"]);
    assert_eq!(status, Some(0), "{err}");
    assert!(err.contains("wrote ") && err.contains("csg.bin"), "{err}");
    assert!(err.contains("RS901"), "the planes are reported: {err}");
    let text = std::fs::read_to_string(&out).expect("written");
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    // --up z: the root node has no rotation.
    let root = &json["nodes"][json["scenes"][0]["nodes"][0].as_u64().unwrap() as usize];
    assert!(root.get("rotation").is_none());
    assert!(tmp("csg.bin").exists());
}

#[test]
fn embed_writes_one_file() {
    let input = corpus().join("rayshade4-examples/coin.ray");
    let out = tmp("coin.gltf");
    let (status, err) = convert(&input, &out, &["--embed"]);
    assert_eq!(status, Some(0), "{err}");
    let text = std::fs::read_to_string(&out).expect("written");
    assert!(text.contains("data:application/octet-stream;base64,"));
}

#[test]
fn refusals_exit_2_and_write_nothing() {
    let input = corpus().join("rayshade4-examples/coin.ray");
    let path = tmp("coin.ply");
    let (status, err) = convert(&input, &path, &[]);
    assert_eq!(status, Some(2), "{err}");
    assert!(err.contains("RS900") && err.contains("extension"), "{err}");
    assert!(!path.exists());
    let (status, err) = convert(&input, Path::new("x.glb"), &["--tolerance", "-1"]);
    assert_eq!(status, Some(2), "{err}");
}

#[test]
fn a_scene_with_errors_exits_1_and_writes_nothing() {
    let bad = tmp("bad.ray");
    std::fs::write(&bad, "sphere 1 0 0 0\nheightfield nosuchfile.hf\n").unwrap();
    let out = tmp("bad.glb");
    let _ = std::fs::remove_file(&out);
    let (status, err) = convert(&bad, &out, &[]);
    assert_eq!(status, Some(1), "{err}");
    assert!(err.contains("nothing written"), "{err}");
    assert!(!out.exists());
    // No temporary file is left behind either.
    let leftovers: Vec<_> = std::fs::read_dir(tmp(""))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn the_triangle_cap_is_an_error() {
    let input = corpus().join("rayshade4-examples/coin.ray");
    let out = tmp("capped.glb");
    let (status, err) = convert(
        &input,
        &out,
        &["--tolerance", "0.000001", "--max-triangles", "1000"],
    );
    assert_eq!(status, Some(1), "{err}");
    assert!(err.contains("RS902"), "{err}");
}
