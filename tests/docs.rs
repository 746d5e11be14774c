//! Generated documentation is up to date.

use crate::common::{blessing, root};

#[test]
fn diagnostics_md_is_up_to_date() {
    let path = root().join("docs/diagnostics.md");
    let expected = rayshade::diagnostic::docs::diagnostics_markdown();
    if blessing() {
        std::fs::write(&path, &expected).expect("write docs/diagnostics.md");
        return;
    }
    let actual = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        actual == expected,
        "docs/diagnostics.md is stale: run `RAYSHADE_BLESS=1 cargo test docs`"
    );
}

#[test]
fn every_code_is_documented() {
    let text = rayshade::diagnostic::docs::diagnostics_markdown();
    for code in rayshade::diagnostic::codes::ALL {
        assert!(
            text.contains(code.code) && text.contains(code.name),
            "{}",
            code.code
        );
    }
}
