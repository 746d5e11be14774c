//! The `rayshade` program: see [`cli`].

mod cli;

fn main() -> std::process::ExitCode {
    rayshade::huge_pages::reuse_freed_memory();
    cli::main()
}
