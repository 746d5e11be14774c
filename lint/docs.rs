//! `docs/rules/`: one page per rule, generated from the rule's doc comment,
//! and an index generated from the rule table.
//!
//! The committed pages must equal [`rule_pages`]; a test fails when they
//! are stale and rewrites them with `RAYSHADE_BLESS=1`.

use super::{Rule, RULES};
use crate::diagnostic::docs::{capitalize, link_docs};

const GENERATED: &str = "<!-- Generated from the rule's doc comment by \
`rayshade::lint::docs`. Do not edit: run `RAYSHADE_BLESS=1 cargo test docs` \
after changing the rule. -->";

/// The group a code belongs to, by its hundred.
pub fn group_of(code: &str) -> &'static str {
    match code.as_bytes().get(2) {
        Some(b'1') => "CSG (RS1xx)",
        Some(b'2') => "Geometry (RS2xx)",
        Some(b'3') => "Names and structure (RS3xx)",
        Some(b'4') => "View, options and the reference's quirks (RS4xx)",
        Some(b'5') => "Files and text (RS5xx)",
        _ => "Other",
    }
}

/// The source file of a rule, for the page's footer.
fn source_path(rule: &Rule) -> String {
    format!("lint/rules/{}.rs", rule.code.name.replace('-', "_"))
}

/// The page of one rule (what `--explain` prints, with a title).
pub fn rule_page(rule: &Rule) -> String {
    let c = &rule.code;
    let mut out = format!("# {} `{}`\n\n{GENERATED}\n\n", c.code, c.name);
    out.push_str(&format!(
        "| default severity | status | fix |\n|---|---|---|\n| {} | {} | {} |\n\n",
        c.severity.as_str(),
        rule.status.as_str(),
        rule.fix.as_str()
    ));
    out.push_str(&format!("{}.\n\n", capitalize(c.summary)));
    if !rule.supersedes.is_empty() {
        let list: Vec<String> = rule
            .supersedes
            .iter()
            .map(|s| format!("`{}` ({})", s.code, s.name))
            .collect();
        out.push_str(&format!(
            "While this rule is enabled, lint output leaves out the front end's {} (this rule \
             reports the same problems and more).\n\n",
            list.join(", ")
        ));
    }
    out.push_str(&rule.doc());
    out.push_str(&format!("\nSource: `{}`.\n", source_path(rule)));
    out
}

/// Every file of `docs/rules/`: `(file name, contents)`. The pages'
/// citations of `docs/*.md` become links relative to `docs/rules/`.
pub fn rule_pages() -> Vec<(String, String)> {
    let mut pages: Vec<(String, String)> = RULES
        .iter()
        .map(|r| {
            let page: Vec<String> = rule_page(r).lines().map(|l| link_docs(l, "../")).collect();
            (format!("{}.md", r.code.code), page.join("\n") + "\n")
        })
        .collect();
    let index: Vec<String> = index().lines().map(|l| link_docs(l, "../")).collect();
    pages.push(("index.md".into(), index.join("\n") + "\n"));
    pages
}

/// The index page: the code table.
pub fn index() -> String {
    let mut out = String::from("# Lint rules\n\n");
    out.push_str(
        "<!-- Generated from the rule table in `lint/mod.rs` by `rayshade::lint::docs`. Do not \
         edit: run `RAYSHADE_BLESS=1 cargo test docs`. -->\n\n",
    );
    out.push_str(INTRO);
    let mut group = "";
    for r in RULES {
        let g = group_of(r.code.code);
        if g != group {
            group = g;
            out.push_str(&format!(
                "\n## {g}\n\n| code | name | severity | status | fix | summary |\n|---|---|---|---|---|---|\n"
            ));
        }
        out.push_str(&format!(
            "| [{}]({}.md) | `{}` | {} | {} | {} | {} |\n",
            r.code.code,
            r.code.code,
            r.code.name,
            r.code.severity.as_str(),
            r.status.as_str(),
            r.fix.as_str(),
            r.code.summary.replace('|', "\\|")
        ));
    }
    out
}

const INTRO: &str = r#"`rayshade lint FILE_OR_DIR...` reports what makes rayshade scenes render
wrong. Its output holds the front end's diagnostics (`RS0xx`, see
[`../diagnostics.md`](../diagnostics.md): syntax, names, values, files) and
the findings of the rules below. Every rule has a code, a kebab-case name
and a default severity:

* **error** — the reference rejects the scene, crashes, or renders garbage;
* **warning** — the image is probably not what was meant;
* **info** — worth knowing, harmless in a plain render;
* **hint** — a suggestion.

Codes are grouped by hundreds: `RS1xx` CSG, `RS2xx` geometry, `RS3xx`
names and structure, `RS4xx` view, options and the reference's quirks
(docs/language.md#guide-versus-program), `RS5xx` files and text. A code never changes meaning.

## Running it

* `--select`, `--extend-select`, `--ignore` take codes, code prefixes
  (`RS1`, `RS10`) or rule names; `ALL` is the default selection.
  `--severity CODE=LEVEL` changes a code's severity. Front-end errors are
  always reported.
* A `rayshade.toml` in the linted file's folder or above sets the same in
  a `[lint]` table (`select`, `extend-select`, `ignore`, `preview`,
  `fail-on`, `max-warnings`, `deep`, `[lint.severity]`); the command line
  wins.
* `--deep` also evaluates every CSG object with the Manifold kernel
  (RS105-RS107): each operand's status, genus and signed volume, and
  slivers in the result. It tessellates the operands, so it is slower.
* Exit status: 0 when nothing at or above `--fail-on` (default
  `warning`) was found and `--max-warnings` is not exceeded, 1 otherwise,
  2 for bad usage or a file that cannot be read.
* `--fix` applies safe fixes, `--unsafe-fixes` also those that change the
  image; `--diff` prints the changes instead of writing them. The files are
  re-linted after each pass until nothing is left to fix.
* `--format human|json|sarif|github`; `--explain CODE` prints a rule's or
  a front-end code's page (`check --explain` too).
* Surface redefinition (`RS024`, a warning in `check`) is info in lint:
  generated scenes redefine on purpose. See [`../lint.md`](../lint.md).
* Inline suppressions: `/* rayshade: allow(RS101) */` before an item,
  `/* rayshade: allow-file(RS302) */` for a whole file (see
  [RS590](RS590.md)).

Tolerances are relative to the scene's size: two surfaces are coincident
within 10⁻⁶ of the diagonal of the World's bounding box, and never less
than the reference's ε = 10⁻⁵.
"#;
