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
    /// Standard output as written (images are not text).
    pub stdout_bytes: Vec<u8>,
    pub stderr: String,
    /// Wall time from spawning to exit.
    pub elapsed: std::time::Duration,
    /// CPU time (user + system) the child used: unlike wall time it does not
    /// grow when the shared machine is busy, so limits are set on it.
    pub cpu: std::time::Duration,
}

/// A run that has not finished after this long is killed and fails the
/// test: a hang must not hang the suite.
pub const KILL_AFTER: std::time::Duration = std::time::Duration::from_secs(20);

/// Runs `rayshade ARGS` in `dir`, colour variables cleared, standard input
/// `/dev/null`, with a watchdog ([`KILL_AFTER`]) and its wall time measured.
pub fn run_in(dir: &std::path::Path, args: &[&str]) -> Run {
    run_with(dir, args, None)
}

/// [`run_in`] with `input` on standard input, through a pipe.
pub fn run_in_with_stdin(dir: &std::path::Path, args: &[&str], input: &[u8]) -> Run {
    run_with(dir, args, Some(input))
}

fn run_with(dir: &std::path::Path, args: &[&str], input: Option<&[u8]>) -> Run {
    use std::io::{Read, Write};
    use std::process::{Command, Stdio};
    use std::time::Instant;

    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayshade"))
        .args(args)
        .current_dir(dir)
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .stdin(if input.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rayshade");
    // Written on its own thread: a child that reads none of it, or reads
    // it late, cannot block the test; closing the pipe ends its input.
    let feeder = input.map(|bytes| {
        let bytes = bytes.to_vec();
        let mut pipe = child.stdin.take().expect("stdin pipe");
        std::thread::spawn(move || {
            // A child that exits without reading it all closes the pipe.
            let _ = pipe.write_all(&bytes);
        })
    });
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
    let stat_path = format!("/proc/{}/stat", child.id());
    let (status, cpu) = loop {
        // The child's CPU time is read from /proc once it is a zombie
        // (exited, not yet reaped: only this loop reaps it), the one moment
        // the figure is final and still there.
        match zombie_cpu_time(&stat_path) {
            Some(cpu) => break (child.wait().expect("wait for rayshade"), cpu),
            // No stat file: not a Linux /proc; time is not measured.
            None if !std::path::Path::new(&stat_path).exists() => {
                if let Some(status) = child.try_wait().expect("wait for rayshade") {
                    break (status, std::time::Duration::ZERO);
                }
            }
            None => {}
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
    if let Some(feeder) = feeder {
        feeder.join().expect("stdin writer");
    }
    let stdout_bytes = out.join().expect("stdout reader");
    let stdout = String::from_utf8_lossy(&stdout_bytes).into_owned();
    let stderr = String::from_utf8_lossy(&err.join().expect("stderr reader")).into_owned();
    Run {
        status: status
            .code()
            .expect("rayshade exited with a status, not a signal"),
        stdout,
        stdout_bytes,
        stderr,
        elapsed,
        cpu,
    }
}

/// User + system time of a process that has exited but is not reaped yet
/// (state `Z` in `/proc/PID/stat`, which then sums all its threads).
fn zombie_cpu_time(stat_path: &str) -> Option<std::time::Duration> {
    let stat = std::fs::read_to_string(stat_path).ok()?;
    // Fields after the command name, which is in parentheses and may hold
    // spaces: state is the first, utime and stime the 12th and 13th.
    let fields: Vec<&str> = stat.get(stat.rfind(')')? + 2..)?.split(' ').collect();
    if fields.first() != Some(&"Z") {
        return None;
    }
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    // Linux reports these in USER_HZ, which is 100 on every architecture.
    Some(std::time::Duration::from_millis(ticks * 10))
}

/// Runs the shell `command` under a pseudo-terminal (util-linux `script`,
/// part of every Debian system) in the crate root, with `NO_COLOR` set
/// when `no_color`, and returns what it printed (standard output and
/// error together, as a terminal shows them).
pub fn on_a_terminal(command: &str, no_color: bool) -> String {
    let mut cmd = std::process::Command::new("script");
    cmd.args(["-qec", command, "/dev/null"])
        .current_dir(root())
        .env_remove("CLICOLOR_FORCE");
    if no_color {
        cmd.env("NO_COLOR", "1");
    } else {
        cmd.env_remove("NO_COLOR");
    }
    let o = cmd.output().expect("run `script` (util-linux)");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh, empty folder `tests/tmp/NAME` (removed first if it exists).
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = root().join("tests/tmp").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp folder");
    dir
}

/// The fields of a `--format json` diagnostic, in the documented order
/// (docs/diagnostics.md, "Output").
pub const JSON_DIAGNOSTIC_FIELDS: [&str; 13] = [
    "code",
    "name",
    "severity",
    "message",
    "file",
    "line",
    "column",
    "end_line",
    "end_column",
    "help",
    "labels",
    "notes",
    "fix",
];
