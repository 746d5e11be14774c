//! Issue 12 §1 and §3: no output destroys data. Every command writes
//! through `rayshade::safe_write` (a regular file through a temporary file
//! and a rename keeping its mode, a link followed, a FIFO or device written
//! as it is, `-` standard output); an image never lands on a scene or an
//! input; `convert` replaces a `.ray` only with `--force`; output paths are
//! checked before the work; interrupts leave nothing behind and say so;
//! render's usage errors exit 2 and the image format follows the extension.
//! Everything happens in folders under `tests/tmp`; the real `/dev` is never
//! written.

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{corpus, fresh_dir, run_in, Run, KILL_AFTER};

/// A scene that renders in milliseconds at its own 8×8.
const SMALL: &str = "screen 8 8\nsphere 1 0 0 0\n";

/// Render options that make SMALL take minutes (on one thread, longer).
const HUGE: [&str; 5] = ["-R", "4000", "4000", "-S", "8"];

/// A fresh folder with `scene.ray` (SMALL) in it.
fn folder(name: &str) -> PathBuf {
    let dir = fresh_dir(&format!("safe-write-{name}"));
    std::fs::write(dir.join("scene.ray"), SMALL).expect("write the scene");
    dir
}

/// Writes a file with the given permissions.
fn file_with_mode(path: &Path, text: &str, mode: u32) {
    std::fs::write(path, text).expect("write");
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).expect("chmod");
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).expect("stat").permissions().mode() & 0o7777
}

fn is_link(path: &Path) -> bool {
    std::fs::symlink_metadata(path)
        .expect("lstat")
        .file_type()
        .is_symlink()
}

/// The names in a folder, sorted (temporary files would show here).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `rayshade ARGS` in `dir` and asserts it failed with usage status 2
/// saying each of `says` on standard error; returns the run.
fn refused(dir: &Path, args: &[&str], says: &[&str]) -> Run {
    let r = run_in(dir, args);
    assert_eq!(r.status, 2, "{args:?}: {}", r.stderr);
    for s in says {
        assert!(
            r.stderr.contains(s),
            "{args:?} should say {s:?}: {}",
            r.stderr
        );
    }
    r
}

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(st.success(), "mkfifo {}", path.display());
}

#[test]
fn an_image_keeps_the_mode_of_the_file_it_replaces() {
    let dir = folder("mode");
    let out = dir.join("out.png");
    file_with_mode(&out, "an old image", 0o640);
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "out.png"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(std::fs::read(&out).expect("read").starts_with(b"\x89PNG"));
    assert_eq!(mode(&out), 0o640, "the mode is kept");
    assert_eq!(names(&dir), ["out.png", "scene.ray"], "no temporary left");
}

#[test]
fn fmt_and_lint_fix_write_through_a_symlink_and_keep_the_mode() {
    let dir = folder("links");
    std::fs::create_dir(dir.join("real")).expect("mkdir");
    // fmt: the link stays a link, its target is formatted, modes kept.
    file_with_mode(&dir.join("real/messy.ray"), "sphere   1 0 0 0\n", 0o600);
    std::os::unix::fs::symlink("real/messy.ray", dir.join("messy.ray")).expect("symlink");
    let r = run_in(&dir, &["fmt", "messy.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        is_link(&dir.join("messy.ray")),
        "fmt turned the link into a file"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("real/messy.ray")).expect("read"),
        "sphere 1 0 0 0\n"
    );
    assert_eq!(mode(&dir.join("real/messy.ray")), 0o600);
    // lint --fix: a grid of one object becomes a list (RS307's safe fix).
    file_with_mode(
        &dir.join("real/grid.ray"),
        "grid 2 2 2\n  sphere 1 0 0 0\nend\n",
        0o751,
    );
    std::os::unix::fs::symlink("real/grid.ray", dir.join("grid.ray")).expect("symlink");
    let r = run_in(&dir, &["lint", "--fix", "grid.ray"]);
    assert!(r.stderr.contains("1 fix applied"), "{}", r.stderr);
    assert!(
        is_link(&dir.join("grid.ray")),
        "lint --fix replaced the link"
    );
    let fixed = std::fs::read_to_string(dir.join("real/grid.ray")).expect("read");
    assert!(fixed.starts_with("list"), "{fixed}");
    assert_eq!(mode(&dir.join("real/grid.ray")), 0o751);
    // render -O through a link to a file that is not there yet.
    std::os::unix::fs::symlink("real/later.png", dir.join("later.png")).expect("symlink");
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "later.png"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(is_link(&dir.join("later.png")));
    assert!(std::fs::read(dir.join("real/later.png"))
        .expect("the link's target was written")
        .starts_with(b"\x89PNG"));
    assert_eq!(
        names(&dir.join("real")),
        ["grid.ray", "later.png", "messy.ray"]
    );
}

#[test]
fn an_image_goes_into_a_fifo_without_replacing_it() {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let dir = folder("fifo");
    let fifo = dir.join("pipe.mtv");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            std::fs::File::open(&fifo)
                .expect("open the fifo")
                .read_to_end(&mut bytes)
                .expect("read the fifo");
            bytes
        })
    };
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "pipe.mtv"]);
    if !reader.is_finished() {
        // rayshade never opened it: let the reader go (no reader: ENXIO).
        let _ = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&fifo);
    }
    let bytes = reader.join().expect("reader");
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert_eq!(&bytes[..4], b"8 8\n");
    assert_eq!(bytes.len(), 4 + 8 * 8 * 3);
    let meta = std::fs::symlink_metadata(&fifo).expect("lstat");
    assert!(meta.file_type().is_fifo(), "the FIFO was replaced");
    assert_eq!(names(&dir), ["pipe.mtv", "scene.ray"]);
}

#[test]
fn a_character_device_is_written_directly_not_replaced() {
    let dir = folder("device");
    // Our own null device (1:3) in the test folder; needs root. The real
    // /dev is never written.
    let dev = dir.join("null.png");
    let made = Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        eprintln!("note: mknod needs root; the device case is covered by the FIFO one");
        return;
    }
    std::os::unix::fs::symlink("null.png", dir.join("link.png")).expect("symlink");
    for target in ["null.png", "link.png"] {
        let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", target]);
        assert_eq!(r.status, 0, "{target}: {}", r.stderr);
        let meta = std::fs::symlink_metadata(&dev).expect("lstat");
        assert!(meta.file_type().is_char_device(), "{target}: replaced");
    }
    assert!(is_link(&dir.join("link.png")));
    assert_eq!(names(&dir), ["link.png", "null.png", "scene.ray"]);
}

#[test]
fn dash_and_a_link_to_standard_output_write_standard_output() {
    let dir = folder("stdout");
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "-"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(r.stdout.starts_with("8 8\n"));
    // What /dev/stdout is, in a folder of our own: a link to fd 1, which
    // is a pipe here. It is written through, and stays a link.
    std::os::unix::fs::symlink("/proc/self/fd/1", dir.join("out")).expect("symlink");
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "out"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(r.stdout.starts_with("8 8\n"), "mtv without an extension");
    assert!(is_link(&dir.join("out")));
    // Standard output redirected to a file: written through the stream,
    // the file is not replaced by another.
    let captured = std::fs::File::create(dir.join("captured")).expect("create");
    let st = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(["render", "-q", "scene.ray", "-O", "out"])
        .current_dir(&dir)
        .stdout(captured)
        .status()
        .expect("runs");
    assert!(st.success());
    assert!(std::fs::read(dir.join("captured"))
        .expect("read")
        .starts_with(b"8 8\n"));
    assert!(is_link(&dir.join("out")));
    assert_eq!(names(&dir), ["captured", "out", "scene.ray"]);
}

#[test]
fn an_image_is_never_written_onto_the_scene_or_an_input() {
    let dir = folder("inputs");
    std::fs::write(dir.join("inc.ray"), "sphere 0.5 1 0 0\n").expect("write");
    std::fs::write(
        dir.join("main.ray"),
        format!("{SMALL}#include \"inc.ray\"\n"),
    )
    .expect("write");
    // A hard link and a symbolic link with image names to the include.
    std::fs::hard_link(dir.join("inc.ray"), dir.join("hard.png")).expect("link");
    std::os::unix::fs::symlink("inc.ray", dir.join("soft.png")).expect("symlink");
    let before = |name: &str| std::fs::read(dir.join(name)).expect("read");
    let (main, inc) = (before("main.ray"), before("inc.ray"));
    for args in [
        &["render", "main.ray", "-O", "main.ray"][..],
        &["-O", "main.ray", "main.ray"],
        &["verify", "main.ray", "-O", "main.ray"],
        &["render", "main.ray", "-O", "other.ray"],
        &["render", "main.ray", "-O", "hard.png"],
        &["render", "main.ray", "-O", "soft.png"],
        &["-O", "hard.png", "main.ray"],
        &["verify", "main.ray", "-O", "hard.png"],
        &[
            "verify",
            "main.ray",
            "-O",
            "x.png",
            "--analytic",
            "soft.png",
        ],
    ] {
        let r = refused(&dir, args, &["help: "]);
        assert!(
            r.stderr.contains("input of this run") || r.stderr.contains("onto the scene file"),
            "{args:?}: {}",
            r.stderr
        );
        assert_eq!(before("main.ray"), main, "{args:?}");
        assert_eq!(before("inc.ray"), inc, "{args:?}");
    }
    assert!(is_link(&dir.join("soft.png")));
    assert_eq!(
        names(&dir),
        ["hard.png", "inc.ray", "main.ray", "scene.ray", "soft.png"]
    );
    // convert: never onto its input or an included file either.
    for out in ["main.ray", "inc.ray"] {
        refused(
            &dir,
            &["convert", "main.ray", out, "--force"],
            &["input of this run"],
        );
    }
    assert_eq!((before("main.ray"), before("inc.ray")), (main, inc));
}

#[test]
fn convert_replaces_an_existing_ray_only_with_force() {
    let dir = folder("force");
    std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    let mine = "/* written by hand */\nsphere 1 0 0 0\n";
    std::fs::write(dir.join("mine.ray"), mine).expect("write");
    refused(
        &dir,
        &["convert", "tri.obj", "mine.ray"],
        &[
            "not replacing the existing scene `mine.ray`",
            "help: pass --force to replace it",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.ray")).expect("read"),
        mine
    );
    let r = run_in(&dir, &["convert", "tri.obj", "mine.ray", "--force"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    let written = std::fs::read_to_string(dir.join("mine.ray")).expect("read");
    assert!(written.contains("triangle"), "{written}");
    // A new .ray needs nothing; other outputs are replaced as documented.
    let r = run_in(&dir, &["convert", "tri.obj", "new.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    std::fs::write(dir.join("old.glb"), "old").expect("write");
    let r = run_in(&dir, &["convert", "scene.ray", "old.glb"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(std::fs::read(dir.join("old.glb"))
        .expect("read")
        .starts_with(b"glTF"));
    // A mesh never goes onto a scene under another name.
    std::os::unix::fs::symlink("mine.ray", dir.join("mesh.glb")).expect("symlink");
    refused(&dir, &["convert", "scene.ray", "mesh.glb"], &["mesh.glb"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.ray")).expect("read"),
        written
    );
    let help = run_in(&dir, &["convert", "--help"]);
    assert!(help.stdout.contains("--force"), "{}", help.stdout);
    assert!(help.stdout.contains("only with --force"), "{}", help.stdout);
}

#[test]
fn a_bad_output_path_fails_before_any_work() {
    let dir = folder("early");
    std::fs::create_dir(dir.join("out")).expect("mkdir");
    std::fs::create_dir(dir.join("out.glb")).expect("mkdir");
    let lattice = corpus().join("spd/lattice.ray");
    let lattice = lattice.to_str().expect("utf-8 path");
    // Converting lattice takes seconds and reading it gives thousands of
    // RS024 warnings: none of them shows, nothing was read.
    let r = refused(
        &dir,
        &["convert", lattice, "nodir/x.obj"],
        &[
            "cannot write `nodir/x.obj`: there is no folder `nodir`",
            "help: create the folder first",
        ],
    );
    assert!(
        !r.stderr.contains("RS024"),
        "the scene was read: {}",
        r.stderr
    );
    assert!(r.cpu < Duration::from_millis(500), "{:?}", r.cpu);
    for args in [
        &["render", "scene.ray", "-O", "out/"][..],
        &["render", "scene.ray", "-O", "out"],
        &["-O", "out/", "scene.ray"],
        &["verify", "scene.ray", "-O", "out/"],
        &["convert", "scene.ray", "out.glb"],
    ] {
        refused(
            &dir,
            args,
            &["it is a folder", "help: name a file inside it"],
        );
    }
    // A render of a minute is not started for a folder that is not there.
    let r = refused(
        &dir,
        &[&["render", "scene.ray"][..], &HUGE, &["-O", "no/x.png"]].concat(),
        &["there is no folder `no`"],
    );
    assert!(r.cpu < Duration::from_millis(500), "{:?}", r.cpu);
    assert_eq!(names(&dir), ["out", "out.glb", "scene.ray"]);
    assert_eq!(names(&dir.join("out")), Vec::<String>::new());
}

/// User + system CPU time of a running process, from /proc.
fn cpu_of(pid: u32) -> Duration {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let fields: Vec<&str> = stat
        .rfind(')')
        .and_then(|i| stat.get(i + 2..))
        .unwrap_or("")
        .split(' ')
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<u64>().ok())
            .unwrap_or(0)
    };
    Duration::from_millis((ticks(11) + ticks(12)) * 10)
}

/// Starts `rayshade ARGS` in `dir`, waits until it is at work (its handler
/// for `signal` installed and a fifth of a second of CPU used: past loading,
/// inside the work), sends the signal and returns the signal it died of
/// and its standard error.
fn interrupt(dir: &Path, args: &[&str], signal: &str, number: u64) -> (Option<i32>, String) {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rayshade");
    let started = Instant::now();
    let caught = |pid: u32| {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        status
            .lines()
            .find_map(|l| l.strip_prefix("SigCgt:"))
            .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
            .is_some_and(|mask| mask & (1 << (number - 1)) != 0)
    };
    while !(caught(child.id()) && cpu_of(child.id()) >= Duration::from_millis(200)) {
        assert!(
            child.try_wait().expect("poll").is_none(),
            "{args:?} ended before the signal"
        );
        assert!(started.elapsed() < KILL_AFTER, "{args:?} never got to work");
        std::thread::sleep(Duration::from_millis(10));
    }
    let st = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
    let mut err = String::new();
    let mut pipe = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let _ = pipe.read_to_string(&mut err);
        err
    });
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if started.elapsed() > KILL_AFTER {
            let _ = child.kill();
            panic!("{args:?} did not stop on {signal}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    (status.signal(), reader.join().expect("stderr reader"))
}

#[test]
fn an_interrupted_run_leaves_no_file_and_says_so() {
    let dir = folder("interrupt");
    let long = [
        &["render", "scene.ray", "--threads", "1", "-O", "long.png"][..],
        &HUGE,
    ]
    .concat();
    // The process ends by the signal, so shells report 130 and 143.
    for (signal, number) in [("INT", 2), ("TERM", 15)] {
        let (died_of, stderr) = interrupt(&dir, &long, signal, number);
        assert_eq!(died_of, Some(number as i32), "{stderr}");
        assert_eq!(
            stderr.trim_end(),
            "interrupted: rendering scene.ray; no file written",
            "one line"
        );
        assert_eq!(names(&dir), ["scene.ray"], "SIG{signal} left a file");
    }
    let lattice = corpus().join("spd/lattice.ray");
    let lattice = lattice.to_str().expect("utf-8 path");
    let (died_of, stderr) = interrupt(&dir, &["convert", "-q", lattice, "x.obj"], "INT", 2);
    assert_eq!(died_of, Some(2), "{stderr}");
    assert!(
        stderr.ends_with(&format!(
            "interrupted: converting {lattice} to x.obj; no file written\n"
        )),
        "{stderr}"
    );
    assert_eq!(names(&dir), ["scene.ray"]);
}

#[test]
fn render_usage_errors_exit_2_and_scene_errors_exit_1() {
    let dir = folder("usage");
    for (args, says) in [
        (&["-S", "9"][..], "9 is not in 1..=8"),
        (&["-S", "0"], "0 is not in 1..=8"),
        (&["-R", "0", "10"], "a resolution is at least 1 pixel"),
        (&["-W", "0", "20", "0", "4"], "lies outside the 8×8 screen"),
        (
            &["-R", "4", "4", "-W", "0", "7", "0", "7"],
            "outside the 4×4 screen",
        ),
        (&["-G", "0"], "the gamma must be a positive number"),
        (&["-G", "-1"], "the gamma must be a positive number"),
        (&["-l"], "needs an eye separation"),
    ] {
        for dropin in [false, true] {
            let mut full: Vec<&str> = if dropin { vec![] } else { vec!["render"] };
            full.extend(args);
            full.extend(["-O", "x.png", "scene.ray"]);
            refused(&dir, &full, &[says]);
        }
    }
    // The same settings in the scene are the scene's errors.
    for (scene, setting) in [("bad.ray", "sample 9"), ("window.ray", "window 0 20 0 4")] {
        std::fs::write(dir.join(scene), format!("{SMALL}{setting}\n")).expect("write");
        let r = run_in(&dir, &["render", scene, "-O", "x.png"]);
        assert_eq!(r.status, 1, "{scene}: {}", r.stderr);
    }
    assert_eq!(names(&dir), ["bad.ray", "scene.ray", "window.ray"]);
}

#[test]
fn the_image_format_follows_the_extension() {
    let dir = folder("format");
    for (name, magic) in [
        ("a.png", &b"\x89PNG"[..]),
        ("a.PNG", b"\x89PNG"),
        ("a.ppm", b"P6\n8 8\n255\n"),
        ("a.mtv", b"8 8\n"),
        // No extension: the original's format.
        ("a", b"8 8\n"),
    ] {
        let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", name]);
        assert_eq!(r.status, 0, "{name}: {}", r.stderr);
        let bytes = std::fs::read(dir.join(name)).expect("written");
        assert!(bytes.starts_with(magic), "{name}");
        std::fs::remove_file(dir.join(name)).expect("rm");
    }
    // Any other extension: refused before rendering (a render this large
    // would take minutes), in both modes and for verify.
    let render = [&["render", "scene.ray", "-O", "out.jpg"][..], &HUGE].concat();
    let dropin = [&["-O", "out.jpg", "scene.ray"][..], &HUGE].concat();
    for args in [
        &render[..],
        &dropin,
        &["verify", "scene.ray", "-O", "diff.jpg"],
        &["verify", "scene.ray", "--tessellated", "t.tiff"],
    ] {
        let r = refused(
            &dir,
            args,
            &[
                "does not name an image format by its extension",
                "help: use .png, .ppm or .mtv",
            ],
        );
        assert!(r.cpu < Duration::from_millis(500), "{args:?}: {:?}", r.cpu);
    }
    assert_eq!(names(&dir), ["scene.ray"]);
}

#[test]
fn the_summary_says_where_the_image_went() {
    let dir = folder("summary");
    let r = run_in(&dir, &["render", "scene.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "wrote scene.png (8×8 PNG; no -O given: named after the scene, in the current folder)"
        ),
        "{}",
        r.stderr
    );
    assert!(dir.join("scene.png").exists());
    let r = run_in(&dir, &["render", "scene.ray", "-O", "b.ppm"]);
    assert!(r.stderr.contains("wrote b.ppm (8×8 PPM)"), "{}", r.stderr);
    // The scene's outfile names it.
    std::fs::write(dir.join("named.ray"), format!("{SMALL}outfile named.mtv\n")).expect("write");
    let r = run_in(&dir, &["render", "named.ray"]);
    assert!(
        r.stderr
            .contains("wrote named.mtv (8×8 mtv; named by the scene's `outfile`)"),
        "{}",
        r.stderr
    );
    // Frames: the numbered files, written as one group.
    let r = run_in(
        &dir,
        &["render", "scene.ray", "-N", "3", "-A", "2", "-O", "f.png"],
    );
    assert!(
        r.stderr
            .contains("wrote 3 frames, f.0002.png to f.0004.png (8×8 PNG)"),
        "{}",
        r.stderr
    );
    let r = run_in(&dir, &["render", "-q", "scene.ray", "-O", "c.png"]);
    assert_eq!(r.stderr, "", "-q: nothing");
    assert_eq!(
        names(&dir),
        [
            "b.ppm",
            "c.png",
            "f.0002.png",
            "f.0003.png",
            "f.0004.png",
            "named.mtv",
            "named.ray",
            "scene.png",
            "scene.ray"
        ]
    );
}

/// Runs `rayshade ARGS` in `dir`, asserts exit 2 with one JSON report on
/// standard output (and nothing on standard error) whose diagnostics
/// include `code` saying `says`, with a help; returns the report.
fn refused_in_json(dir: &Path, args: &[&str], code: &str, says: &str) -> serde_json::Value {
    let r = run_in(dir, args);
    assert_eq!(r.status, 2, "{args:?}: {}{}", r.stdout, r.stderr);
    assert_eq!(r.stderr, "", "{args:?}: everything is in the report");
    let report: serde_json::Value =
        serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {}", r.stdout));
    assert_eq!(report["exit_code"], 2, "{args:?}: {report}");
    assert!(report["summary"].is_null(), "{args:?}: {report}");
    let diags = report["diagnostics"].as_array().expect("diagnostics");
    assert!(
        diags.iter().any(|d| d["code"] == code
            && d["message"].as_str().is_some_and(|m| m.contains(says))
            && d["help"].as_str().is_some_and(|h| !h.is_empty())),
        "{args:?} should report {code} {says:?} with a help: {report}"
    );
    report
}

#[test]
fn the_json_report_holds_the_refusals_and_where_the_image_went() {
    let dir = folder("json");
    std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    let scene = std::fs::read(dir.join("scene.ray")).expect("read");
    let json = ["--format", "json"];
    for (args, code, says) in [
        (
            &["render", "scene.ray", "-O", "scene.ray"][..],
            "RS090",
            "not writing an image onto the scene file `scene.ray`",
        ),
        (
            &["render", "scene.ray", "-O", "nodir/x.png"],
            "RS090",
            "there is no folder `nodir`",
        ),
        (
            &["render", "scene.ray", "-O", "x.jpg"],
            "RS047",
            "does not name an image format by its extension",
        ),
        (
            &["render", "scene.ray", "-O", "-"],
            "RS090",
            "where the image would go",
        ),
        (
            &["verify", "scene.ray", "-O", "scene.ray"],
            "RS090",
            "onto the scene file",
        ),
        (
            &["verify", "scene.ray", "-O", "-"],
            "RS090",
            "where the image would go",
        ),
        (
            &["convert", "tri.obj", "scene.ray"],
            "RS090",
            "not replacing the existing scene `scene.ray`",
        ),
        (
            &["convert", "scene.ray", "nodir/x.glb"],
            "RS090",
            "there is no folder `nodir`",
        ),
    ] {
        let args = [&args[..1], &json, &args[1..]].concat();
        refused_in_json(&dir, &args, code, says);
    }
    assert_eq!(std::fs::read(dir.join("scene.ray")).expect("read"), scene);
    assert_eq!(names(&dir), ["scene.ray", "tri.obj"]);
    // The facts of the "wrote …" line are in the summary.
    let r = run_in(&dir, &["render", "--format", "json", "scene.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert_eq!(r.stderr, "");
    let report: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let summary = &report["summary"];
    assert_eq!(summary["files"], serde_json::json!(["scene.png"]));
    assert_eq!(summary["named_by"], "scene");
    assert_eq!(summary["image_format"], "PNG");
    assert_eq!(
        (&summary["width"], &summary["height"]),
        (&8.into(), &8.into())
    );
    let r = run_in(
        &dir,
        &[
            "render",
            "--format",
            "json",
            "scene.ray",
            "-N",
            "2",
            "-O",
            "f.ppm",
        ],
    );
    let report: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert_eq!(
        report["summary"]["files"],
        serde_json::json!(["f.0000.ppm", "f.0001.ppm"])
    );
    assert_eq!(report["summary"]["named_by"], "option");
    assert_eq!(report["summary"]["image_format"], "PPM");
}
