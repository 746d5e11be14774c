//! A child process timed as a whole: its wall time from the parent's
//! clock, its CPU time (user + system, all threads) and its peak memory
//! from `wait4`. The render and front-end benches time the original and
//! our command this way, so that both are measured alike. And the bench
//! binaries' own child runs (`BENCH --child MODE FILE`), which time their
//! work inside the child and report its peak memory (`VmHWM`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// One child's figures.
#[derive(Clone, Copy, Debug)]
pub struct Measure {
    pub wall: f64,
    pub cpu: f64,
    /// Peak resident memory, KiB.
    pub maxrss: i64,
}

impl Measure {
    pub fn mib(&self) -> f64 {
        self.maxrss as f64 / 1024.0
    }
}

/// Runs `cmd` to the end with its output discarded (standard error kept
/// when `keep_stderr`), and measures it. `None` if it did not exit 0.
pub fn measure(mut cmd: Command, keep_stderr: bool) -> Option<(Measure, String)> {
    cmd.stdout(Stdio::null()).stdin(Stdio::null());
    cmd.stderr(if keep_stderr {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    let start = Instant::now();
    let mut child = cmd.spawn().ok()?;
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: an all-zero `rusage` is a valid value of this plain C struct.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our own child, not yet waited for (`Child` is
    // dropped without `wait`); `status` and `ru` are valid for writes.
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let wall = start.elapsed().as_secs_f64();
    if got != pid || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        return None;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some((
        Measure {
            wall,
            cpu: secs(ru.ru_utime) + secs(ru.ru_stime),
            maxrss: ru.ru_maxrss,
        },
        err,
    ))
}

/// The best of `runs` by wall time of each command, alternating them.
pub fn best_of(runs: usize, commands: &[&dyn Fn() -> Command]) -> Vec<Option<Measure>> {
    let mut best: Vec<Option<Measure>> = vec![None; commands.len()];
    for _ in 0..runs {
        for (slot, make) in best.iter_mut().zip(commands) {
            if let Some((m, _)) = measure(make(), false) {
                if slot.map_or(true, |b| m.wall < b.wall) {
                    *slot = Some(m);
                }
            }
        }
    }
    best
}

/// The original's parse of `scene` as a whole process: `-u -q -R 1 1`
/// (no cpp; its parse, its grid and one pixel), the image beside the
/// scene.
pub fn original_parse(original: &Path, scene: &Path) -> Command {
    let mut c = Command::new(original);
    c.args(["-u", "-q", "-R", "1", "1", "-O", "front.orig.mtv"]);
    c.arg(scene);
    if let Some(dir) = scene.parent() {
        c.current_dir(dir);
    }
    c
}

/// This process's peak resident memory (VmHWM), in KiB.
pub fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// Best of `repeats` child runs (`--child MODE FILE`, each printing
/// `seconds peak_kib extra`): (seconds, peak KiB, extra).
pub fn run(mode: &str, file: &Path, repeats: usize) -> (f64, u64, String) {
    let exe = std::env::current_exe().expect("current exe");
    let mut best = (f64::INFINITY, 0, String::new());
    for _ in 0..repeats {
        let out = Command::new(&exe)
            .args(["--child", mode])
            .arg(file)
            .output()
            .expect("run child");
        let text = String::from_utf8_lossy(&out.stdout);
        let mut parts = text.trim().splitn(3, ' ');
        let secs: f64 = parts
            .next()
            .and_then(|s| s.parse().ok())
            .unwrap_or(f64::NAN);
        let kib: u64 = parts.next().and_then(|s| s.parse().ok()).unwrap_or(0);
        let extra = parts.next().unwrap_or("").to_string();
        if secs < best.0 {
            best = (secs, kib, extra);
        }
    }
    best
}
