//! The in-process runner of the fuzz targets, for `.ci/run` and for
//! reproducing a finding without AFL++:
//!
//! * `rayshade-fuzz replay [TARGET]`: every seed under `fuzz/corpus/TARGET/`
//!   once (all targets when none is named);
//! * `rayshade-fuzz run TARGET SECONDS [SEED [MAX_EXECS]]`: mutants of the
//!   seeds (`src/mutate.rs`) for that long, or until that many execs;
//! * `rayshade-fuzz one TARGET FILE...`: the files given;
//! * `rayshade-fuzz list`: each target with its seeds and dictionary.
//!
//! Each input runs under `catch_unwind`, a watchdog (an input taking over
//! [`hang_limit`] is a hang) and the 1 GiB memory limit of
//! [`rayshade_fuzz::guard`]. A panic or a hang writes the input to
//! `fuzz/out/findings/` and the exit status is 1.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rayshade_fuzz::mutate::{mutate, parse_dictionary, Rng};
use rayshade_fuzz::{find_target, Target, TARGETS};

#[global_allocator]
static ALLOC: rayshade_fuzz::guard::Counting = rayshade_fuzz::guard::Counting;

/// The largest mutant, in bytes (AFL's default limit is 1 MB; most
/// findings of the first campaign were under 1 KB).
const MAX_INPUT: usize = 64 << 10;

/// Per-input time limit, in CPU time of the whole process (every thread):
/// `RAYSHADE_FUZZ_HANG_MS` or 2 s, the "hang". CPU time, not wall
/// time, because the machines are shared: a starved input would pass 2 s
/// of wall time without doing more work. [`WALL_LIMIT`] catches an input
/// that blocks.
fn hang_limit() -> Duration {
    let ms = std::env::var("RAYSHADE_FUZZ_HANG_MS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_000);
    Duration::from_millis(ms)
}

/// An input still running after this much wall time is a hang too.
const WALL_LIMIT: Duration = Duration::from_secs(30);

/// The CPU time this process has used (user and system, all threads),
/// from `/proc/self/stat`; `None` where there is no such file.
fn process_cpu() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name, which is in parentheses.
    let rest = &stat[stat.rfind(')')? + 2..];
    let mut fields = rest.split(' ');
    // utime and stime are fields 14 and 15 of the line, 12 and 13 here.
    let utime: u64 = fields.nth(11)?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    // Clock ticks: 100 a second on Linux (USER_HZ).
    Some(Duration::from_millis((utime + stime) * 10))
}

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The seed files of a target, sorted by name.
fn seeds(target: &Target) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = fuzz_dir().join("corpus").join(target.corpus);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    paths.retain(|p| p.is_file());
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b)))
        .collect()
}

/// What the watchdog knows of the input running now.
struct Running {
    target: Mutex<&'static str>,
    input: Mutex<Vec<u8>>,
    /// Milliseconds since `epoch` at which the input began; 0 between inputs.
    since: AtomicU64,
    /// The process's CPU time, in milliseconds, when the input began.
    cpu_at_start: AtomicU64,
    epoch: Instant,
}

fn save_finding(target: &str, kind: &str, input: &[u8]) -> PathBuf {
    let dir = fuzz_dir().join("out").join("findings");
    let _ = std::fs::create_dir_all(&dir);
    let hash = input.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    let path = dir.join(format!("{target}-{kind}-{hash:016x}"));
    let _ = std::fs::write(&path, input);
    path
}

/// The one record of the input running, shared with the watchdog and
/// the memory guard's hook.
static RUNNING: std::sync::OnceLock<Arc<Running>> = std::sync::OnceLock::new();

impl Running {
    fn target(&self) -> &'static str {
        self.target.try_lock().map(|t| *t).unwrap_or("unknown")
    }
}

/// Saves the input running when the memory limit is passed.
fn save_current() {
    if let Some(running) = RUNNING.get() {
        if let Ok(input) = running.input.try_lock() {
            let path = save_finding(running.target(), "memory", &input);
            eprintln!("rayshade-fuzz: {}", path.display());
        }
    }
}

fn start_watchdog(running: Arc<Running>) {
    let limit = hang_limit();
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(100));
        let since = running.since.load(Ordering::Relaxed);
        if since == 0 {
            continue;
        }
        let wall = Duration::from_millis(
            (running.epoch.elapsed().as_millis() as u64).saturating_sub(since),
        );
        let cpu = process_cpu().map(|now| {
            now.saturating_sub(Duration::from_millis(
                running.cpu_at_start.load(Ordering::Relaxed),
            ))
        });
        let over = match cpu {
            Some(cpu) => cpu > limit || wall > WALL_LIMIT,
            None => wall > limit,
        };
        // The input may have ended since `since` was read.
        if over && running.since.load(Ordering::Relaxed) == since {
            let input = running.input.lock().map(|i| i.clone()).unwrap_or_default();
            let path = save_finding(running.target(), "hang", &input);
            eprintln!(
                "rayshade-fuzz: {}: an input ran over {} ms of CPU time ({:?}, {} ms wall): {}",
                running.target(),
                limit.as_millis(),
                cpu,
                wall.as_millis(),
                path.display()
            );
            std::process::exit(1);
        }
    });
}

/// Runs one input; `false` if it panicked (the input is saved).
fn run_one(target: &Target, running: &Running, input: &[u8]) -> bool {
    if let Ok(mut current) = running.input.lock() {
        current.clear();
        current.extend_from_slice(input);
    }
    let cpu = process_cpu().unwrap_or_default().as_millis() as u64;
    running.cpu_at_start.store(cpu, Ordering::Relaxed);
    let start = running.epoch.elapsed().as_millis() as u64;
    running.since.store(start.max(1), Ordering::Relaxed);
    let outcome = std::panic::catch_unwind(|| (target.run)(input));
    running.since.store(0, Ordering::Relaxed);
    if outcome.is_err() {
        let path = save_finding(target.name, "panic", input);
        eprintln!(
            "rayshade-fuzz: {}: a panic: {}",
            target.name,
            path.display()
        );
        return false;
    }
    true
}

/// The shared record, now for `target`.
fn running(target: &'static Target) -> Arc<Running> {
    let running = RUNNING.get_or_init(|| {
        let running = Arc::new(Running {
            target: Mutex::new(target.name),
            input: Mutex::new(Vec::new()),
            since: AtomicU64::new(0),
            cpu_at_start: AtomicU64::new(0),
            epoch: Instant::now(),
        });
        start_watchdog(running.clone());
        rayshade_fuzz::guard::on_limit(save_current);
        running
    });
    if let Ok(mut t) = running.target.lock() {
        *t = target.name;
    }
    running.clone()
}

fn replay(targets: &[&'static Target]) -> bool {
    let mut ok = true;
    for &target in targets {
        let r = running(target);
        let seeds = seeds(target);
        let started = Instant::now();
        let failed = seeds
            .iter()
            .filter(|(_, s)| !run_one(target, &r, s))
            .count();
        println!(
            "replay {:<12} {:>5} inputs, {failed} failed, {:.1} s",
            target.name,
            seeds.len(),
            started.elapsed().as_secs_f64()
        );
        ok &= failed == 0;
    }
    ok
}

fn campaign(target: &'static Target, seconds: f64, seed: u64, max_execs: u64) -> bool {
    let r = running(target);
    let seeds = seeds(target);
    let dict = std::fs::read_to_string(fuzz_dir().join("dict").join(target.dict))
        .map(|t| parse_dictionary(&t))
        .unwrap_or_default();
    let mut rng = Rng::new(seed);
    let started = Instant::now();
    let mut execs = 0u64;
    let mut failed = 0u64;
    let empty = (PathBuf::new(), Vec::new());
    while execs < max_execs && started.elapsed().as_secs_f64() < seconds {
        let base = seeds.get(rng.below(seeds.len())).unwrap_or(&empty);
        let other = seeds.get(rng.below(seeds.len())).unwrap_or(&empty);
        let input = mutate(&mut rng, &base.1, &other.1, &dict, MAX_INPUT);
        if !run_one(target, &r, &input) {
            failed += 1;
        }
        execs += 1;
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "run    {:<12} {execs:>8} execs in {secs:.1} s ({:.0}/s), {failed} failed, {} seeds, {} tokens",
        target.name,
        execs as f64 / secs.max(1e-9),
        seeds.len(),
        dict.len()
    );
    failed == 0
}

fn usage() -> ! {
    let names: Vec<&str> = TARGETS.iter().map(|t| t.name).collect();
    eprintln!(
        "usage: rayshade-fuzz replay [TARGET] | run TARGET|all SECONDS [SEED [MAX_EXECS]] | one TARGET FILE... | list\n\
         targets: {}",
        names.join(", ")
    );
    std::process::exit(2)
}

fn targets_named(name: Option<&String>) -> Vec<&'static Target> {
    match name.map(String::as_str) {
        None | Some("all") => TARGETS.iter().collect(),
        Some(n) => vec![find_target(n).unwrap_or_else(|| usage())],
    }
}

fn main() {
    // Panics are reported by the runner, with the input's file.
    std::panic::set_hook(Box::new(|info| eprintln!("rayshade-fuzz: {info}")));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ok = match args.first().map(String::as_str) {
        Some("replay") => replay(&targets_named(args.get(1))),
        Some("list") => {
            // For fuzz/campaign.sh: each target's seed folder and dictionary.
            for t in TARGETS {
                println!("{} {} {}", t.name, t.corpus, t.dict);
            }
            true
        }
        Some("run") => {
            let seconds: f64 = args
                .get(2)
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| usage());
            let seed = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
            // The long campaign stops a target at its count of execs.
            let max_execs = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(u64::MAX);
            let targets = targets_named(args.get(1));
            let passed = targets
                .iter()
                .filter(|t| campaign(t, seconds, seed, max_execs))
                .count();
            // The plain closing line CI reads, one "test" per target.
            println!("fuzz: {passed} passed, {} failed", targets.len() - passed);
            passed == targets.len()
        }
        Some("one") if args.len() > 2 => {
            let target = targets_named(args.get(1))[0];
            let r = running(target);
            let mut ok = true;
            for file in &args[2..] {
                let input = std::fs::read(file).unwrap_or_else(|e| {
                    eprintln!("rayshade-fuzz: cannot read {file}: {e}");
                    std::process::exit(2)
                });
                let started = Instant::now();
                ok &= run_one(target, &r, &input);
                println!("{file}: {:.3} s", started.elapsed().as_secs_f64());
            }
            ok
        }
        _ => usage(),
    };
    std::process::exit(if ok { 0 } else { 1 });
}
