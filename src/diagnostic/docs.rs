//! `docs/diagnostics.md`, generated from the code table.
//!
//! The committed file must equal [`diagnostics_markdown`]; a test in
//! `tests/` fails when it is stale and rewrites it with `RAYSHADE_BLESS=1`.

use super::codes;

/// The text of `docs/diagnostics.md`: the table of every code of
/// [`codes::ALL`] with its name, default severity and summary, the output
/// formats, and every code's page ([`page`]).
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
         a missing data file is a warning for `check` and an error for `render`). \
         `rayshade check --explain CODE` (or `lint --explain`) prints a code's \
         page below.\n\n",
    );
    out.push_str(
        "`RS0xx` codes belong to the front end (input, preprocessor, parser, scene \
         model); `RS9xx` to conversion, import and the `.ray` writer. The linter's \
         rules use `RS1xx` to `RS5xx`: see [`rules/index.md`](rules/index.md).\n",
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
            "| [{}](#{}) | `{}` | {} | {} |\n",
            code.code,
            anchor(code),
            code.name,
            code.severity.as_str(),
            code.summary.replace('|', "\\|"),
        ));
    }
    out.push_str(&limits_markdown());
    out.push_str("\n## Pages\n");
    for code in codes::ALL {
        out.push_str(&format!("\n<a id=\"{}\"></a>\n\n", anchor(code)));
        // One level down: the pages are sections of this file.
        let page = page(code);
        for line in page.lines() {
            if line.starts_with('#') {
                out.push_str("##");
            }
            out.push_str(&link_docs(line, ""));
            out.push('\n');
        }
    }
    out
}

/// The "Limits" section: every limit of [`crate::limits::ALL`] with its
/// value, the code it gives and its documentation.
fn limits_markdown() -> String {
    let mut out = String::from(
        "\n## Limits\n\nWhat the toolchain accepts at most, each limit written once \
         (`src/limits.rs`) and reported with its code when an input reaches it. Each \
         is far above what a real scene needs.\n\n\
         | limit | value | code | what it bounds |\n|---|---|---|---|\n",
    );
    for l in crate::limits::ALL {
        let doc = l.doc.split_whitespace().collect::<Vec<_>>().join(" ");
        out.push_str(&format!(
            "| `{}` | {} {} | [{}](#{}) | {} |\n",
            l.name,
            group_digits(l.value),
            l.unit,
            l.code.code,
            anchor(&l.code),
            doc.replace('|', "\\|"),
        ));
    }
    out
}

/// `1234567` as `1 234 567`.
fn group_digits(v: u64) -> String {
    let s = v.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push('\u{202f}');
        }
        out.push(c);
    }
    out
}

/// The anchor of a code's page in `docs/diagnostics.md` (`rs012`).
pub fn anchor(code: &codes::Code) -> String {
    code.code.to_ascii_lowercase()
}

/// The page of a front-end code, as `--explain` prints it: title, default
/// severity, summary and the doc comment of its constant in `codes.rs`
/// (with the test's command lines taken off the example fences).
pub fn page(code: &codes::Code) -> String {
    let mut out = format!(
        "# {} `{}`\n\nDefault severity: {}.\n\n{}.\n\n",
        code.code,
        code.name,
        code.severity.as_str(),
        capitalize(code.summary)
    );
    for line in codes::doc_source(code.code).unwrap_or_default().lines() {
        let line = line.strip_prefix(' ').unwrap_or(line);
        match line.strip_prefix("```") {
            Some(info) if !info.is_empty() => {
                out.push_str("```");
                out.push_str(info.split_whitespace().next().unwrap_or(""));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// Turns the plain citations `docs/NAME.md#anchor` of a page into Markdown
/// links for a generated file; `up` is the way from that file's folder to
/// `docs/` (`""` for `docs/` itself, `"../"` for `docs/rules/`). Text in
/// code spans or fences is left alone.
pub fn link_docs(line: &str, up: &str) -> String {
    if line.starts_with("```") || line.starts_with("    ") {
        return line.to_string();
    }
    let mut out = String::new();
    let mut rest = line;
    let mut in_code = false;
    while let Some(i) = rest.find(['`', 'd']) {
        let (before, after) = rest.split_at(i);
        out.push_str(before);
        if let Some(next) = after.strip_prefix('`') {
            in_code = !in_code;
            out.push('`');
            rest = next;
            continue;
        }
        let word_start = !out.ends_with(|c: char| c.is_ascii_alphanumeric());
        if !in_code && word_start && after.starts_with("docs/") {
            let end = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || "/._-#".contains(c)))
                .unwrap_or(after.len());
            // A sentence's full stop is not part of the link.
            let target = after[..end].trim_end_matches('.');
            if target.contains(".md") {
                let path = &target["docs/".len()..];
                out.push_str(&format!("[{target}]({up}{path})"));
                rest = &after[target.len()..];
                continue;
            }
        }
        out.push('d');
        rest = &after[1..];
    }
    out.push_str(rest);
    out
}

/// `s` with its first letter in upper case.
pub(crate) fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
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
        900..=949 => "Export and conversion (RS900–RS949)",
        950..=969 => "Import of meshes (RS950–RS969)",
        970..=979 => "The `.ray` writer and `rayshade fmt` (RS970–RS979)",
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
collapsed into one line (in human output only). Errors beyond the error cap
(`--max-errors`, 100 by default: a file of garbage has an error per byte)
are counted and reported as one RS019; warnings and notes are all kept
(up to a guard of 100,000 per file against floods). Counts, the summary
line and the exit status cover everything reported, kept or not, and do
not depend on the cap.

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

`check` and `lint` also write `--format sarif` (one SARIF 2.1.0 log; every
code is a rule whose `helpUri` is its page in this repository:
`docs/rules/CODE.md` for lint rules, `docs/diagnostics.md#rs012` for the
others; the tool's `informationUri` is the README) and `--format github`
(GitHub Actions workflow commands, one line per diagnostic:
`::error file=F,line=L,col=C,endLine=…,endColumn=…,title=RS012 (name)::message`).

`convert`, `render` and `verify` take `--format json` too. They write one
JSON object to standard output (nothing else goes there, so an image
cannot: `render -O -`, `verify -O -` and the drop-in mode without `-O` are
refused with exit status 2):

| field | value |
|---|---|
| `command` | `"convert"`, `"render"` or `"verify"` |
| `exit_code` | the process's exit status (0, 1 or 2, as without `--format json`) |
| `diagnostics` | the array of diagnostic objects above, with usage and I/O failures as `RS090`, `RS047` or `RS900` objects without a place (an output refused before the work, such as an image onto a scene, a missing folder or an existing `.ray` without `--force`, is an `RS090` with its `help`) |
| `summary` | `null` when the command stopped before its work was done, else an object |

The `summary` of `convert`: `files` (the files written), `triangles`
(instances expanded), `stored_triangles`, `nodes`, `meshes`, `materials`
(0 for `.ray` output), `bytes`. Of `render`: `files`, `named_by` (who
named the image: `"option"` for `-O`, `"outfile"` for the scene's
`outfile`, `"scene"` for SCENE.png in the current folder),
`image_format` (`"PNG"`, `"16-bit PNG"`, `"PPM"`, `"mtv"`), `frames`, `width`,
`height`, `seconds`, `exact` (the reference's random stream was
reproduced), `eye_rays`, `shadow_rays`, `reflected_rays`,
`refracted_rays`, `supersampled_pixels`. Of `verify`: `psnr` (dB; `null`
when the two renders are identical), `min_psnr`, `pass`, `pixels`,
`differing_pixels`, `max_difference` (0 to 255), `triangles`,
`analytic_planes`, `untextured_objects`, `files` (the heat map first).
`-q` leaves infos and hints out of `diagnostics`, as it does for human
output.
"#;
