//! The AFL++ binary of every target: `rayshade-fuzz-afl TARGET`, built
//! with `cargo afl build --release --features afl` (see docs/fuzzing.md;
//! cargo-afl turns on debug assertions and overflow checks).

#[global_allocator]
static ALLOC: rayshade_fuzz::guard::Counting = rayshade_fuzz::guard::Counting;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_default();
    let Some(target) = rayshade_fuzz::find_target(&name) else {
        let names: Vec<&str> = rayshade_fuzz::TARGETS.iter().map(|t| t.name).collect();
        eprintln!(
            "usage: rayshade-fuzz-afl TARGET (one of {})",
            names.join(", ")
        );
        std::process::exit(2);
    };
    afl::fuzz!(|data: &[u8]| {
        (target.run)(data);
    });
}
