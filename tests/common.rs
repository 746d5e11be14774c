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
