//! Standard input: a scene named `-` for every subcommand (read once,
//! called `<stdin>` in diagnostics, its includes found from the working
//! directory), and the drop-in renderer reading it when no scene is named.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{corpus, fresh_dir, run_in, run_in_with_stdin};

/// A scene with an unknown keyword on line 2, column 1.
const ERRORS: &[u8] = b"sphere 1 0 0 0\nfrobnicate 3\n";

fn examples() -> PathBuf {
    corpus().join("rayshade4-examples")
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn check_reads_stdin_and_names_it_with_line_and_column() {
    let dir = fresh_dir("stdin-check");
    let run = run_in_with_stdin(&dir, &["check", "--color", "never", "-"], ERRORS);
    assert_eq!(run.status, 1, "{}", run.stderr);
    assert!(run.stderr.contains("[<stdin>:2:1]"), "{}", run.stderr);
    assert!(
        run.stderr.contains("checked 1 file: 1 error"),
        "{}",
        run.stderr
    );

    let run = run_in_with_stdin(&dir, &["check", "--format", "json", "-"], ERRORS);
    assert_eq!(run.status, 1);
    let list: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    let first = &list[0];
    assert_eq!(first["code"], "RS011");
    assert_eq!(first["file"], "<stdin>");
    assert_eq!(
        (first["line"].as_u64(), first["column"].as_u64()),
        (Some(2), Some(1))
    );

    // A clean scene: exit 0, and the same dump as from its file.
    let scene = examples().join("balls.ray");
    let from_stdin = run_in_with_stdin(&dir, &["check", "--dump", "-"], &read(&scene));
    assert_eq!(from_stdin.status, 0, "{}", from_stdin.stderr);
    let path = scene.to_str().expect("UTF-8 path");
    let from_file = run_in(&dir, &["check", "--dump", path]);
    assert!(
        from_stdin.stdout == from_file.stdout.replace(path, "<stdin>"),
        "the dump of standard input is the file's, named <stdin>"
    );
}

#[test]
fn includes_of_stdin_are_found_from_the_working_directory() {
    let dir = fresh_dir("stdin-include");
    std::fs::write(dir.join("defs.ray"), "surface red diffuse 1 0 0\n").expect("write");
    let scene = b"#include \"defs.ray\"\nsphere red 1 0 0 0\n";
    let here = run_in_with_stdin(&dir, &["check", "-"], scene);
    assert_eq!(here.status, 0, "{}", here.stderr);
    // Elsewhere the include is not found, and the message says so.
    let elsewhere = fresh_dir("stdin-include-elsewhere");
    let there = run_in_with_stdin(&elsewhere, &["check", "--color", "never", "-"], scene);
    assert_eq!(there.status, 1, "{}", there.stderr);
    assert!(
        there.stderr.contains("RS070") && there.stderr.contains("<stdin>:1:"),
        "{}",
        there.stderr
    );
}

#[test]
fn stdin_is_read_only_once() {
    let dir = fresh_dir("stdin-once");
    for sub in ["check", "lint", "fmt"] {
        let run = run_in_with_stdin(&dir, &[sub, "-", "-"], ERRORS);
        assert_eq!(run.status, 2, "{sub}: {}", run.stderr);
        assert!(
            run.stderr
                .contains("named 2 times; it can be read only once"),
            "{sub}: {}",
            run.stderr
        );
    }
}

#[test]
fn lint_reads_stdin_and_fix_writes_the_fixed_scene_to_stdout() {
    let dir = fresh_dir("stdin-lint");
    let run = run_in_with_stdin(&dir, &["lint", "--color", "never", "-"], ERRORS);
    assert_eq!(run.status, 1);
    assert!(run.stderr.contains("[<stdin>:2:1]"), "{}", run.stderr);

    // The fixture has one safe fix (a reversed triangle): `--fix -` prints
    // what `--fix FILE` writes into the file.
    let fixture = crate::common::root().join("tests/fixtures/lint/guide.ray");
    let original = read(&fixture);
    let copy = dir.join("guide.ray");
    std::fs::write(&copy, &original).expect("copy");
    let in_place = run_in(&dir, &["lint", "--fix", "guide.ray"]);
    assert!(
        in_place.stderr.contains("1 fix applied"),
        "{}",
        in_place.stderr
    );
    let fixed = read(&copy);
    assert_ne!(fixed, original, "the fixture has a safe fix");
    let piped = run_in_with_stdin(&dir, &["lint", "--fix", "-"], &original);
    assert!(piped.stderr.contains("1 fix applied"), "{}", piped.stderr);
    assert_eq!(piped.stdout_bytes, fixed);
    // Nothing to fix: the scene comes out as it went in.
    let clean = b"sphere 1 0 0 0\n";
    let run = run_in_with_stdin(&dir, &["lint", "--fix", "-"], clean);
    assert_eq!(run.stdout_bytes, clean);
    // `--diff` shows the change against `<stdin>`.
    let diff = run_in_with_stdin(&dir, &["lint", "--diff", "-"], &original);
    assert!(diff.stdout.contains("--- <stdin>"), "{}", diff.stdout);
    // JSON and the fixed scene cannot share standard output.
    let json = run_in_with_stdin(&dir, &["lint", "--fix", "--format", "json", "-"], &original);
    assert_eq!(json.status, 2, "{}", json.stderr);
    assert!(json.stdout.is_empty());
}

#[test]
fn render_and_verify_read_stdin_and_need_an_output_name() {
    let dir = fresh_dir("stdin-render");
    let scene = read(&examples().join("balls.ray"));
    let run = run_in_with_stdin(&dir, &["render", "-q", "-R", "8", "6", "-"], &scene);
    assert_eq!(run.status, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("name the image with -O"),
        "{}",
        run.stderr
    );
    assert_eq!(
        std::fs::read_dir(&dir).expect("dir").count(),
        0,
        "nothing written"
    );

    let run = run_in_with_stdin(
        &dir,
        &["render", "-q", "-R", "8", "6", "-O", "out.png", "-"],
        &scene,
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(read(&dir.join("out.png")).starts_with(b"\x89PNG"));
    // The same pixels as from the file.
    let piped = run_in_with_stdin(
        &dir,
        &["render", "-q", "-R", "8", "6", "-O", "-", "-"],
        &scene,
    );
    let file = examples().join("balls.ray");
    let direct = run_in(
        &dir,
        &[
            "render",
            "-q",
            "-R",
            "8",
            "6",
            "-O",
            "-",
            file.to_str().unwrap(),
        ],
    );
    assert_eq!(piped.status, 0, "{}", piped.stderr);
    assert!(piped.stdout_bytes.starts_with(b"8 6\n"));
    assert_eq!(piped.stdout_bytes, direct.stdout_bytes);

    let run = run_in_with_stdin(&dir, &["verify", "-q", "-R", "8", "8", "-"], &scene);
    assert_eq!(run.status, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("name the heat map with -O"),
        "{}",
        run.stderr
    );
    let run = run_in_with_stdin(
        &dir,
        &["verify", "-q", "-R", "8", "8", "-O", "heat.png", "-"],
        &scene,
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(run.stdout.starts_with("PSNR "), "{}", run.stdout);
    assert!(read(&dir.join("heat.png")).starts_with(b"\x89PNG"));
}

/// A unit cube's six faces as OBJ.
const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

#[test]
fn convert_reads_stdin_as_ray_or_as_the_format_from_says() {
    let dir = fresh_dir("stdin-convert");
    let scene = read(&examples().join("balls.ray"));
    let run = run_in_with_stdin(&dir, &["convert", "-q", "-", "balls.glb"], &scene);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(read(&dir.join("balls.glb")).starts_with(b"glTF"));

    // A mesh on standard input needs --from; it gives what its file gives.
    std::fs::write(dir.join("cube.obj"), CUBE_OBJ).expect("write");
    let from_file = run_in(&dir, &["convert", "-q", "cube.obj", "file.glb"]);
    assert_eq!(from_file.status, 0, "{}", from_file.stderr);
    let run = run_in_with_stdin(
        &dir,
        &["convert", "-q", "--from", "obj", "-", "piped.glb"],
        CUBE_OBJ.as_bytes(),
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert_eq!(read(&dir.join("piped.glb")), read(&dir.join("file.glb")));
    // Without it the OBJ is read as a scene, which it is not.
    let run = run_in_with_stdin(
        &dir,
        &["convert", "--color", "never", "-", "wrong.glb"],
        CUBE_OBJ.as_bytes(),
    );
    assert_eq!(run.status, 1, "{}", run.stderr);
    assert!(run.stderr.contains("<stdin>:1:1"), "{}", run.stderr);
    assert!(!dir.join("wrong.glb").exists());
    // --from also overrides an extension.
    std::fs::write(dir.join("cube.txt"), CUBE_OBJ).expect("write");
    let run = run_in(
        &dir,
        &["convert", "-q", "--from", "obj", "cube.txt", "txt.glb"],
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
}

#[test]
fn fmt_formats_stdin_to_stdout() {
    let dir = fresh_dir("stdin-fmt");
    let messy = b"sphere   1  0 0 0\n";
    let run = run_in_with_stdin(&dir, &["fmt", "-"], messy);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert_eq!(run.stdout, "sphere 1 0 0 0\n");
    let run = run_in_with_stdin(&dir, &["fmt", "--check", "-"], messy);
    assert_eq!(run.status, 1);
    assert!(
        run.stdout.contains("would reformat <stdin>"),
        "{}",
        run.stdout
    );
    let run = run_in_with_stdin(&dir, &["fmt", "--check", "-"], b"sphere 1 0 0 0\n");
    assert_eq!(run.status, 0, "{}{}", run.stdout, run.stderr);
}

#[test]
fn the_dropin_reads_stdin_when_no_scene_is_named() {
    let dir = examples();
    let scene = read(&dir.join("balls.ray"));
    let named = run_in(&dir, &["-q", "-R", "8", "6", "balls.ray"]);
    let piped = run_in_with_stdin(&dir, &["-q", "-R", "8", "6"], &scene);
    assert_eq!(piped.status, 0, "{}", piped.stderr);
    assert!(piped.stdout_bytes.starts_with(b"8 6\n"));
    assert_eq!(piped.stdout_bytes, named.stdout_bytes);
    // `-` names it too.
    let dash = run_in_with_stdin(&dir, &["-q", "-R", "8", "6", "-"], &scene);
    assert_eq!(dash.stdout_bytes, named.stdout_bytes);
    // No arguments at all with a scene piped in: the original's default
    // resolution (the scene's `screen` here).
    let bare = run_in_with_stdin(&dir, &[], &scene);
    assert_eq!(bare.status, 0, "{}", bare.stderr);
    assert!(
        bare.stdout_bytes.starts_with(b"256 256\n"),
        "{}",
        bare.stderr
    );
    // No arguments and nothing piped in (standard input is /dev/null): help.
    let help = run_in(&dir, &[]);
    assert_eq!(help.status, 2);
    assert!(help.stderr.contains("Usage: rayshade"), "{}", help.stderr);
}

/// The original program, if it can run here (it reads scenes through the
/// system's `cpp`); the suites that compare with it where it can call
/// this one.
pub(crate) fn anchor() -> Option<PathBuf> {
    let anchor = crate::common::root().join("../shared/anchor/rayshade");
    let cpp = Command::new("cpp").arg("--version").output();
    (anchor.is_file() && cpp.is_ok_and(|o| o.status.success())).then_some(anchor)
}

#[test]
fn the_dropin_on_stdin_writes_the_originals_bytes() {
    let Some(anchor) = anchor() else {
        eprintln!("the original rayshade cannot run here (no ../shared/anchor or no cpp); skipped");
        return;
    };
    // glass.ray includes glass.def.ray: from standard input both programs
    // find it in the working directory.
    let dir = examples();
    for name in ["glass.ray", "balls.ray"] {
        let scene = read(&dir.join(name));
        let ours = run_in_with_stdin(&dir, &["-q", "-R", "32", "32"], &scene);
        assert_eq!(ours.status, 0, "{name}: {}", ours.stderr);
        let original = Command::new(&anchor)
            .args(["-q", "-R", "32", "32"])
            .current_dir(&dir)
            .stdin(std::fs::File::open(dir.join(name)).expect("open"))
            .output()
            .expect("run the original");
        assert!(original.status.success(), "{name}: the original failed");
        assert!(original.stdout.starts_with(b"32 32\n"));
        assert!(
            ours.stdout_bytes == original.stdout,
            "{name}: the mtv images differ"
        );
    }
}

#[test]
fn dash_v_is_the_version_alone_and_the_report_file_otherwise() {
    let dir = fresh_dir("stdin-report");
    let version = run_in(&dir, &["-V"]);
    assert_eq!(version.status, 0);
    assert_eq!(
        version.stdout,
        format!("rayshade {}\n", env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(run_in(&dir, &["--version"]).stdout, version.stdout);

    // The original's `-V FILE`: the verbose report goes to FILE, not to
    // standard error; in the drop-in and in `render` alike.
    let scene = read(&examples().join("balls.ray"));
    let run = run_in_with_stdin(&dir, &["-R", "8", "6", "-V", "report.txt"], &scene);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(run.stdout_bytes.starts_with(b"8 6\n"));
    let report = std::fs::read_to_string(dir.join("report.txt")).expect("report written");
    assert!(report.contains("Eye rays:"), "{report}");
    assert!(!run.stderr.contains("Eye rays:"), "{}", run.stderr);
    let run = run_in_with_stdin(
        &dir,
        &[
            "render",
            "-R",
            "8",
            "6",
            "-O",
            "x.png",
            "-V",
            "render.txt",
            "-",
        ],
        &scene,
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
    let report = std::fs::read_to_string(dir.join("render.txt")).expect("report written");
    assert!(report.contains("Eye rays:"), "{report}");

    // `-V x.ray` would put the report over a scene: refused before the
    // work, in words about the report (not an image), the scene kept.
    std::fs::write(dir.join("x.ray"), &scene).expect("write");
    let run = run_in(&dir, &["-R", "8", "6", "-V", "x.ray", "x.ray"]);
    assert_eq!(run.status, 2, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("not writing the statistics report onto the scene file `x.ray`")
            && run.stderr.contains("-V stats.txt"),
        "{}",
        run.stderr
    );
    assert_eq!(read(&dir.join("x.ray")), scene);
}

#[test]
fn a_terminal_on_stdin_is_told_that_the_scene_is_awaited() {
    // On a terminal the program waits for the user to type a scene: it
    // says so, instead of seeming to hang. (`script` ends the input.)
    let bin = env!("CARGO_BIN_EXE_rayshade");
    let shown = crate::common::on_a_terminal(&format!("'{bin}' check -"), true);
    assert!(
        shown.contains("reading the scene from standard input (Ctrl-D ends it)"),
        "{shown}"
    );
    // Not when it is piped in.
    let dir = fresh_dir("stdin-terminal");
    let run = run_in_with_stdin(&dir, &["check", "-"], b"sphere 1 0 0 0\n");
    assert!(!run.stderr.contains("reading the scene"), "{}", run.stderr);
}
