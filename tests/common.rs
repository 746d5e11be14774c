//! Helpers shared by the suites.

use std::path::PathBuf;

/// The crate root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `RAYSHADE_BLESS=1`: rewrite snapshots and generated files instead of
/// failing when they differ.
pub fn blessing() -> bool {
    std::env::var_os("RAYSHADE_BLESS").is_some_and(|v| v == "1")
}

/// Compares `actual` with the committed file at `path` (relative to the
/// crate root); with `RAYSHADE_BLESS=1` writes it instead.
pub fn assert_snapshot(path: &str, actual: &str) {
    let full = root().join(path);
    if blessing() {
        if let Some(dir) = full.parent() {
            std::fs::create_dir_all(dir).expect("create snapshot folder");
        }
        std::fs::write(&full, actual).expect("write snapshot");
        return;
    }
    let expected = std::fs::read_to_string(&full).unwrap_or_else(|e| {
        panic!(
            "cannot read snapshot {}: {e}; run with RAYSHADE_BLESS=1 to create it",
            full.display()
        )
    });
    if expected != actual {
        panic!(
            "snapshot {} is stale; diff it, then run with RAYSHADE_BLESS=1 to update\n\
             --- expected\n{expected}\n--- actual\n{actual}",
            full.display()
        );
    }
}

/// The shared corpus beside the repository (`../shared/corpus`).
pub fn corpus() -> PathBuf {
    root().join("../shared/corpus")
}

/// One run of the `rayshade` binary.
pub struct Run {
    pub status: i32,
    pub stdout: String,
    pub stderr: String,
    /// Wall time from spawning to exit.
    pub elapsed: std::time::Duration,
}

/// A run that has not finished after this long is killed and fails the
/// test: a hang must not hang the suite.
pub const KILL_AFTER: std::time::Duration = std::time::Duration::from_secs(20);

/// Runs `rayshade ARGS` in `dir`, colour variables cleared, with a
/// watchdog ([`KILL_AFTER`]) and its wall time measured.
pub fn run_in(dir: &std::path::Path, args: &[&str]) -> Run {
    use std::io::Read;
    use std::process::{Command, Stdio};
    use std::time::Instant;

    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .current_dir(dir)
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rayshade");
    // Read both pipes on their own threads so a large output cannot block
    // the child while we wait for it.
    let mut out = child.stdout.take().expect("stdout pipe");
    let mut err = child.stderr.take().expect("stderr pipe");
    let out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.read_to_end(&mut v);
        v
    });
    let err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = err.read_to_end(&mut v);
        v
    });
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for rayshade") {
            break status;
        }
        if started.elapsed() > KILL_AFTER {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "rayshade {args:?} in {} hangs: killed after {KILL_AFTER:?}",
                dir.display()
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let elapsed = started.elapsed();
    let stdout = String::from_utf8_lossy(&out.join().expect("stdout reader")).into_owned();
    let stderr = String::from_utf8_lossy(&err.join().expect("stderr reader")).into_owned();
    Run {
        status: status
            .code()
            .expect("rayshade exited with a status, not a signal"),
        stdout,
        stderr,
        elapsed,
    }
}

/// A fresh, empty folder `tests/tmp/NAME` (removed first if it exists).
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = root().join("tests/tmp").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp folder");
    dir
}
