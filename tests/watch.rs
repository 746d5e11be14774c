//! `--watch` (issue 17 §5): `check`, `lint` and `render` run again when the
//! scene or a file it includes changes, including an editor's atomic
//! rename-replace and an include added while watching; Ctrl-C ends the
//! watch. Every wait has a timeout and the child is killed on drop, so a
//! test cannot hang.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

use crate::common::fresh_dir;

const WAIT: Duration = Duration::from_secs(20);

/// A `rayshade … --watch` child and the lines of its standard error.
struct Watching {
    child: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Watching {
    fn start(dir: &Path, args: &[&str]) -> Watching {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
            .args(args)
            .current_dir(dir)
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run rayshade");
        let err = child.stderr.take().expect("stderr");
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Watching {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits for a line containing `text`; returns it.
    fn wait_for(&mut self, text: &str) -> String {
        let deadline = Instant::now() + WAIT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(text) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "no line with `{text}` within {WAIT:?}; standard error was:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Sends SIGINT (Ctrl-C) and waits for the exit; returns the signal
    /// that ended the process.
    fn interrupt(&mut self) -> Option<i32> {
        use std::os::unix::process::ExitStatusExt;
        let pid = libc::pid_t::try_from(self.child.id()).expect("a pid");
        // SAFETY: kill(2) with a signal number on our own child, which has
        // not been waited for yet (its pid cannot have been reused).
        let sent = unsafe { libc::kill(pid, libc::SIGINT) };
        assert_eq!(sent, 0, "kill(SIGINT) failed");
        let deadline = Instant::now() + WAIT;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return status.signal();
            }
            assert!(Instant::now() < deadline, "still running after Ctrl-C");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Watching {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Writes `text` to `path` through a new file renamed over it, as vim
/// and most editors save.
fn rename_replace(path: &Path, text: &str) {
    let tmp = path.with_extension("swp");
    std::fs::write(&tmp, text).expect("write the new file");
    std::fs::rename(&tmp, path).expect("rename it over the old one");
}

#[test]
fn check_runs_again_on_the_scene_and_its_includes() {
    let dir = fresh_dir("watch_check");
    std::fs::write(dir.join("parts.ray"), "sphere 1 0 0 0\n").expect("write");
    std::fs::write(dir.join("other.ray"), "sphere 1 5 0 0\n").expect("write");
    std::fs::write(dir.join("scene.ray"), "#include \"parts.ray\"\n").expect("write");
    let mut w = Watching::start(&dir, &["check", "--watch", "scene.ray"]);
    let first = w.wait_for("[watch] check run 1:");
    assert!(first.contains("exit 0"), "{first}");
    assert!(first.contains("watching 2 files"), "{first}");

    // The scene itself: an error now.
    std::fs::write(
        dir.join("scene.ray"),
        "#include \"parts.ray\"\nsphere 1 0 0\n",
    )
    .expect("write");
    let second = w.wait_for("[watch] check run 2:");
    assert!(second.contains("exit 1"), "{second}");

    // The scene fixed, then an error in the included file, written in
    // place.
    std::fs::write(dir.join("scene.ray"), "#include \"parts.ray\"\n").expect("write");
    w.wait_for("[watch] check run 3:");
    std::fs::write(dir.join("parts.ray"), "sphere 1 0 0\n").expect("write");
    let fourth = w.wait_for("[watch] check run 4:");
    assert!(fourth.contains("exit 1"), "{fourth}");

    // The include replaced by rename, as an editor saves it.
    rename_replace(&dir.join("parts.ray"), "sphere 1 0 0 0\n");
    let fifth = w.wait_for("[watch] check run 5:");
    assert!(fifth.contains("exit 0"), "{fifth}");

    // A file not included yet is not watched; once included, it is.
    std::fs::write(dir.join("other.ray"), "sphere 2 5 0 0\n").expect("write");
    rename_replace(
        &dir.join("scene.ray"),
        "#include \"parts.ray\"\n#include \"other.ray\"\n",
    );
    let sixth = w.wait_for("[watch] check run 6:");
    assert!(sixth.contains("watching 3 files"), "{sixth}");
    std::fs::write(dir.join("other.ray"), "sphere 5 0\n").expect("write");
    let seventh = w.wait_for("[watch] check run 7:");
    assert!(seventh.contains("exit 1"), "{seventh}");
    // The change to other.ray before it was included ran nothing extra.
    assert!(
        !w.seen.iter().any(|l| l.contains("run 8")),
        "{}",
        w.seen.join("\n")
    );

    assert_eq!(w.interrupt(), Some(libc::SIGINT));
    let stopped = w.lines.recv_timeout(WAIT).unwrap_or_default();
    assert!(stopped.starts_with("stopped watching"), "{stopped}");
}

#[test]
fn lint_runs_again_on_change() {
    let dir = fresh_dir("watch_lint");
    std::fs::write(dir.join("scene.ray"), "sphere 1 0 0 0\n").expect("write");
    let mut w = Watching::start(&dir, &["lint", "--watch", "scene.ray"]);
    w.wait_for("[watch] lint run 1:");
    // An unused surface: a lint finding (RS302).
    rename_replace(
        &dir.join("scene.ray"),
        "surface gold diffuse 1 .8 0\nsphere 1 0 0 0\n",
    );
    w.wait_for("RS302");
    w.wait_for("[watch] lint run 2:");
    assert_eq!(w.interrupt(), Some(libc::SIGINT));
}

#[test]
fn render_rewrites_the_image_on_change() {
    let dir = fresh_dir("watch_render");
    std::fs::write(
        dir.join("scene.ray"),
        "background 0 0 0\nsphere 1 0 0 0\nlight 1 point 0 -10 0\n",
    )
    .expect("write");
    let mut w = Watching::start(
        &dir,
        &[
            "render",
            "--watch",
            "-q",
            "-R",
            "8",
            "8",
            "-O",
            "img.png",
            "scene.ray",
        ],
    );
    let first = w.wait_for("[watch] render run 1:");
    assert!(first.contains("exit 0"), "{first}");
    let before = std::fs::read(dir.join("img.png")).expect("the first image");
    rename_replace(
        &dir.join("scene.ray"),
        "background 1 1 1\nsphere 1 0 0 0\nlight 1 point 0 -10 0\n",
    );
    let second = w.wait_for("[watch] render run 2:");
    assert!(second.contains("exit 0"), "{second}");
    let after = std::fs::read(dir.join("img.png")).expect("the second image");
    assert_ne!(before, after, "the image was not rewritten");
    // No temporary file left beside it.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| n == "img.png" || n.starts_with("scene.")),
        "{names:?}"
    );
    assert_eq!(w.interrupt(), Some(libc::SIGINT));
}

#[test]
fn standard_input_cannot_be_watched() {
    let dir = fresh_dir("watch_stdin");
    let r = crate::common::run_in(&dir, &["check", "--watch", "-"]);
    assert_eq!(r.status, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--watch"), "{}", r.stderr);
    let r = crate::common::run_in(&dir, &["render", "--watch", "-O", "-", "x.ray"]);
    assert_eq!(r.status, 2, "{}", r.stderr);
}
