//! `docs/diagnostics.md`, generated from the code table.
//!
//! The committed file must equal [`diagnostics_markdown`]; a test in
//! `tests/` fails when it is stale and rewrites it with `RAYSHADE_BLESS=1`.

use super::codes;

/// The text of `docs/diagnostics.md`: every code of [`codes::ALL`] with its
/// name, default severity and summary.
pub fn diagnostics_markdown() -> String {
    let mut out = String::new();
    out.push_str("# Diagnostic codes\n\n");
    out.push_str(
        "<!-- Generated from `src/diagnostic/codes.rs` by \
         `rayshade::diagnostic::docs::diagnostics_markdown`. Do not edit: \
         run `RAYSHADE_BLESS=1 cargo test docs` after changing the table. -->\n\n",
    );
    out.push_str(
        "Every diagnostic has a stable code and a kebab-case name; both are shown \
         in human output (`RS012(missing-arguments)`) and in the `code` and `name` \
         fields of `--format json`. A code never changes meaning. The severity is \
         the default: some stages report a code at another severity (for example \
         a missing data file is a warning for `check` and an error for `render`).\n\n",
    );
    out.push_str(
        "`RS0xx` codes belong to the front end (input, preprocessor, parser, scene \
         model); the linter's rules will use `RS1xx` and up.\n",
    );
    out.push_str(JSON_FORMAT);
    let mut group: Option<&str> = None;
    for code in codes::ALL {
        let g = group_of(code.code);
        if group != Some(g) {
            group = Some(g);
            out.push_str(&format!(
                "\n## {g}\n\n| code | name | severity | summary |\n|---|---|---|---|\n"
            ));
        }
        out.push_str(&format!(
            "| {} | `{}` | {} | {} |\n",
            code.code,
            code.name,
            code.severity.as_str(),
            code.summary.replace('|', "\\|"),
        ));
    }
    out
}

/// The section a code is listed under, by its number range.
fn group_of(code: &str) -> &'static str {
    let n: u32 = code
        .trim_start_matches(|c: char| c.is_ascii_alphabetic())
        .parse()
        .unwrap_or(u32::MAX);
    match n {
        0..=9 => "Input and lexing (RS001–RS009)",
        10..=19 => "Syntax (RS010–RS019)",
        20..=39 => "Names and semantics (RS020–RS039)",
        40..=59 => "Geometry, transforms and values (RS040–RS059)",
        60..=69 => "Data files (RS060–RS069)",
        70..=89 => "Preprocessor (RS070–RS089)",
        90..=99 => "Input/output (RS090–RS099)",
        _ => "Other",
    }
}

/// The description of `--format json`, part of the generated page.
const JSON_FORMAT: &str = r#"
## Output

Human output (the default) goes to standard error: miette's report with the
code and name, the file, logical line and column (`#line` markers applied),
the labelled source lines, related notes ("first defined here", "in
expansion of macro `X`, defined here", "included from …") with their own
files, and help. After 20 diagnostics of one code in a file the rest are
collapsed into one line; diagnostics beyond the error cap (`--max-errors`)
are counted and reported as one RS019.

`--format json` writes one JSON array to standard output, one object per
diagnostic, fields in this order:

| field | value |
|---|---|
| `code` | `"RS012"` |
| `name` | `"missing-arguments"` |
| `severity` | `"error"`, `"warning"`, `"info"` or `"hint"` |
| `message` | the message |
| `file` | logical file name of the primary place (for a diagnostic without a place: the file being checked, or `null` for command-line problems) |
| `line`, `column` | start, 1-based; logical lines; columns in characters; `null` without a place |
| `end_line`, `end_column` | end, exclusive (the column just past the last character); `null` without a place |
| `help` | what to do, or `null` |
| `labels` | array of `{file, line, column, end_line, end_column, message, primary}`; the first is the primary one |
| `notes` | array of `{message, file, line, column, end_line, end_column}`; positions `null` when the note has no place |
| `fix` | `null`, or `{title, applicability, edits}` with `applicability` one of `"safe"`, `"unsafe"`, `"display-only"` and each edit `{file, line, column, end_line, end_column, replacement}` |
"#;
