//! The diagnostic renderers on hand-made diagnostics (no parser needed):
//! logical positions through `#line` markers, notes in other files, floods,
//! the error cap, JSON fields.

use rayshade::diagnostic::render::{json_diagnostics, render_human, HumanOptions};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::span::{FileId, FileSpan, LineDirective, SourceFile, SourceMap, SourceUnit};

use crate::common::assert_snapshot;

const MAIN: &str = "\
/* a scene */
#include \"defs.ray\"
surface red diffuse 1 0 0
sphere red 1 0 0
triangle 0 0 0  1 0 0
#line 100 \"orig.ray\"
box blue 0 0 0 1 1 1
sphere \u{e9}t\u{e9} 1 2 3
";

const DEFS: &str = "\
surface red diffuse .8 0 0
surface blue diffuse 0 0 1
";

/// A unit of two files: `scene.ray` (with a `#line` marker) including
/// `defs.ray` from its line 2.
fn unit() -> (SourceUnit, FileId, FileId) {
    let mut unit = SourceUnit::from_text("scene.ray", MAIN);
    let main = FileId(0);
    unit.map.file_mut(main).line_directives.push(LineDirective {
        next_line: 6,
        logical_line: 100,
        name: Some("orig.ray".into()),
    });
    let mut defs = SourceFile::new("defs.ray".into(), "defs.ray".into(), DEFS.into());
    defs.included_from = Some(span_of(MAIN, main, "#include \"defs.ray\""));
    let defs = unit.map.add_file(defs);
    (unit, main, defs)
}

/// The span of the first occurrence of `needle` in `text`.
fn span_of(text: &str, file: FileId, needle: &str) -> FileSpan {
    let start = text.find(needle).expect("needle in text") as u32;
    FileSpan::new(file, start, start + needle.len() as u32)
}

fn sample(map: &SourceMap, main: FileId, defs: FileId) -> Diagnostics {
    let _ = map;
    let mut d = Diagnostics::new();
    d.push(
        Diagnostic::new(
            codes::MISSING_ARGUMENTS,
            "`triangle` needs 9 numbers, found 6",
        )
        .with_file_label(
            span_of(MAIN, main, "triangle"),
            Some("this triangle".into()),
        )
        .with_file_label(
            span_of(MAIN, main, "1 0 0\n#line"),
            Some("the last number read".into()),
        )
        .with_help("give three points of three numbers each"),
    );
    d.push(
        Diagnostic::new(codes::SURFACE_REDEFINED, "surface `red` is defined again")
            .with_file_label(span_of(MAIN, main, "red"), Some("redefined here".into()))
            .with_note("first defined here", Some(span_of(DEFS, defs, "red")))
            .with_note("the reference warns and uses the new one", None),
    );
    d.push(
        Diagnostic::new(
            codes::UNDEFINED_SURFACE,
            "surface `blue` is not defined yet",
        )
        .with_file_label(span_of(MAIN, main, "blue"), None)
        .with_help("define the surface before the object that uses it"),
    );
    d.push(
        Diagnostic::new(codes::UNKNOWN_KEYWORD, "`\u{e9}t\u{e9}` is not a surface")
            .with_file_label(span_of(MAIN, main, "\u{e9}t\u{e9}"), Some("here".into())),
    );
    d.push(
        Diagnostic::new(
            codes::UNDEFINED_SURFACE,
            "surface `blue` used in an include",
        )
        .with_file_label(span_of(DEFS, defs, "blue"), Some("here".into()))
        .with_note(
            "included from scene.ray",
            Some(span_of(MAIN, main, "#include \"defs.ray\"")),
        ),
    );
    d.push(Diagnostic::new(
        codes::NOTHING_TO_RENDER,
        "the scene has no objects",
    ));
    d.push(
        Diagnostic::new(codes::PRINT, "print: 42")
            .with_severity(Severity::Info)
            .with_file_label(span_of(MAIN, main, "sphere red"), None),
    );
    d
}

#[test]
fn human_snapshot() {
    let (unit, main, defs) = unit();
    let diags = sample(&unit.map, main, defs);
    let text = render_human(&unit.map, &diags, &HumanOptions::plain());
    assert_snapshot("tests/out/diagnostics/sample.txt", &text);
}

#[test]
fn human_quiet_drops_info() {
    let (unit, main, defs) = unit();
    let diags = sample(&unit.map, main, defs);
    let opts = HumanOptions {
        min_severity: Severity::Warning,
        ..HumanOptions::plain()
    };
    let text = render_human(&unit.map, &diags, &opts);
    assert!(!text.contains("print: 42"), "{text}");
    assert!(text.contains("surface `red` is defined again"), "{text}");
}

#[test]
fn logical_lines_in_human_header() {
    let (unit, main, defs) = unit();
    let text = render_human(
        &unit.map,
        &sample(&unit.map, main, defs),
        &HumanOptions::plain(),
    );
    // `box blue` is physical line 7, logical line 100 of orig.ray.
    assert!(text.contains("[orig.ray:100:5]"), "{text}");
    // Columns count characters: `été` starts at character 8 of its line.
    assert!(text.contains("[orig.ray:101:8]"), "{text}");
    assert!(text.contains("[defs.ray:1:9]"), "{text}");
}

#[test]
fn floods_collapse_and_cap_is_reported() {
    let (unit, main, _) = unit();
    let mut diags = Diagnostics::with_cap(3);
    for _ in 0..25 {
        diags.push(
            Diagnostic::new(codes::DEGENERATE_PRIMITIVE, "degenerate sphere dropped")
                .with_file_label(span_of(MAIN, main, "sphere red"), None),
        );
    }
    for _ in 0..5 {
        diags.push(
            Diagnostic::new(codes::UNDEFINED_OBJECT, "object `x` is not defined")
                .with_file_label(span_of(MAIN, main, "box"), None),
        );
    }
    let text = render_human(&unit.map, &diags, &HumanOptions::plain());
    assert_eq!(
        text.matches("degenerate sphere dropped").count(),
        20,
        "{text}"
    );
    assert!(
        text.contains("… and 5 more RS040 (degenerate-primitive) in scene.ray\n"),
        "{text}"
    );
    assert_eq!(
        text.matches("object `x` is not defined").count(),
        3,
        "{text}"
    );
    assert!(text.contains("RS019(too-many-errors)"), "{text}");
    assert!(text.contains("× 2 more errors not shown"), "{text}");
    assert_snapshot("tests/out/diagnostics/flood.txt", &text);
}

/// The error cap (`--max-errors`) keeps errors only: every warning and
/// note is kept whatever the cap (issue 12 §4: with a cap of 100 errors
/// the SPD's lattice lost 5,282 of its 7,282 notes, and its summary and
/// exit status changed with the cap). Only a flood past the guard is
/// counted instead, and then RS019 is an info with the exact count.
#[test]
fn warnings_and_notes_are_kept_whatever_the_error_cap() {
    let (unit, main, _) = unit();
    let redefined = || {
        Diagnostic::new(codes::SURFACE_REDEFINED, "surface `red` is defined again")
            .with_file_label(span_of(MAIN, main, "red"), None)
    };
    let mut diags = Diagnostics::with_cap(1);
    for _ in 0..25 {
        diags.push(redefined());
    }
    diags.push(redefined().with_severity(Severity::Info));
    assert_eq!(diags.as_slice().len(), 26);
    assert_eq!(diags.dropped(), 0);
    assert_eq!(
        (diags.count(Severity::Warning), diags.count(Severity::Info)),
        (25, 1)
    );
    let json = json_diagnostics(&unit.map, &diags, Severity::Hint);
    assert_eq!(json.len(), 26, "no RS019");

    let mut flood = Diagnostics::with_cap(1);
    let total = Diagnostics::KEEP_LIMIT + 5;
    for _ in 0..total {
        flood.push(redefined().with_severity(Severity::Info));
    }
    assert_eq!(flood.as_slice().len(), Diagnostics::KEEP_LIMIT);
    assert_eq!(flood.count(Severity::Info), total);
    let text = render_human(&unit.map, &flood, &HumanOptions::plain());
    assert!(
        text.contains("☞ 5 more warnings and notes not shown"),
        "{}",
        &text[text.len().saturating_sub(600)..]
    );
    let json = json_diagnostics(&unit.map, &flood, Severity::Hint);
    assert_eq!(json.len(), Diagnostics::KEEP_LIMIT + 1);
    let last = json.last().expect("an RS019 object");
    assert_eq!((last.code, last.severity), ("RS019", "info"));
    assert_eq!(last.location.file.as_deref(), Some("scene.ray"));
    assert_eq!(last.location.line, None);
}

#[test]
fn rendering_is_deterministic() {
    let (unit, main, defs) = unit();
    let a = render_human(
        &unit.map,
        &sample(&unit.map, main, defs),
        &HumanOptions::plain(),
    );
    let b = render_human(
        &unit.map,
        &sample(&unit.map, main, defs),
        &HumanOptions::plain(),
    );
    assert_eq!(a, b);
    assert!(!a.contains('\u{1b}'), "no escape codes without colour");
    for line in a.lines() {
        assert!(line.chars().count() <= 80, "wider than 80: {line:?}");
    }
}

#[test]
fn bad_spans_do_not_panic() {
    let (unit, main, _) = unit();
    let mut diags = Diagnostics::new();
    diags.push(
        Diagnostic::new(codes::UNEXPECTED_TOKEN, "past the end")
            .with_file_label(FileSpan::new(main, 10_000, 20_000), None)
            .with_note("no such file", Some(FileSpan::new(FileId(99), 0, 1))),
    );
    diags.push(
        Diagnostic::new(codes::UNEXPECTED_TOKEN, "unknown file")
            .with_file_label(FileSpan::new(FileId(42), 0, 3), None),
    );
    diags.push(
        Diagnostic::new(codes::UNEXPECTED_TOKEN, "reversed")
            .with_file_label(FileSpan::new(main, 20, 5), None),
    );
    let text = render_human(&unit.map, &diags, &HumanOptions::plain());
    assert!(
        text.contains("past the end") && text.contains("unknown file"),
        "{text}"
    );
    let json = json_diagnostics(&unit.map, &diags, Severity::Hint);
    assert_eq!(json.len(), 3);
    assert_eq!(json[1].location.line, None);
}

/// Labels far apart on one very long line, or beyond the 65,535 columns
/// miette can pad to, are drawn each in a snippet of its own instead of
/// panicking in miette ("Formatting argument out of range"). The property
/// test `repeated_pieces` found the first case: `sphere` followed by a
/// 65,535-byte word and `image`.
#[test]
fn labels_far_apart_on_long_lines_do_not_panic() {
    let word = "time".repeat(16_382);
    let same_line = format!("sphere {word}texture image \n");
    let second_line = format!("sphere\n{word} image\n");
    for text in [same_line, second_line] {
        let unit = SourceUnit::from_text("long.ray", &text);
        let main = FileId(0);
        let mut diags = Diagnostics::new();
        diags.push(
            Diagnostic::new(codes::MISSING_ARGUMENTS, "`sphere` takes 4 numbers")
                .with_file_label(span_of(&text, main, "sphere"), Some("this sphere".into()))
                .with_file_label(span_of(&text, main, "image"), Some("found `image`".into())),
        );
        let human = render_human(&unit.map, &diags, &HumanOptions::plain());
        assert!(human.contains("this sphere"), "{human}");
        assert!(human.contains("found `image`"), "{human}");
        assert!(
            human.len() < 4_000,
            "a long line is cut: {} bytes",
            human.len()
        );
    }
}

#[test]
fn json_fields_and_positions() {
    let (unit, main, defs) = unit();
    let diags = sample(&unit.map, main, defs);
    let list = json_diagnostics(&unit.map, &diags, Severity::Hint);
    let value = serde_json::to_value(&list).expect("serializes");
    let first = &value[0];
    // Field order is part of the format: check it on the text, since
    // `serde_json::Value` sorts keys.
    let text = serde_json::to_string(&list[0]).expect("serializes");
    let fields = crate::common::JSON_DIAGNOSTIC_FIELDS;
    let at: Vec<usize> = fields
        .iter()
        .map(|f| text.find(&format!("\"{f}\":")).expect("field present"))
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
    assert_eq!(first["code"], "RS012");
    assert_eq!(first["name"], "missing-arguments");
    assert_eq!(first["severity"], "error");
    assert_eq!(first["file"], "scene.ray");
    assert_eq!(
        (first["line"].as_u64(), first["column"].as_u64()),
        (Some(5), Some(1))
    );
    assert_eq!(
        (first["end_line"].as_u64(), first["end_column"].as_u64()),
        (Some(5), Some(9))
    );
    assert_eq!(first["labels"][1]["message"], "the last number read");
    assert_eq!(first["labels"][1]["primary"], false);
    // A multi-line label ends on the marker line, before the column `#`.
    assert_eq!(first["labels"][1]["end_line"], 6);
    let note = &value[1]["notes"][0];
    assert_eq!(note["message"], "first defined here");
    assert_eq!(
        (note["file"].as_str(), note["line"].as_u64()),
        (Some("defs.ray"), Some(1))
    );
    assert!(value[1]["notes"][1]["line"].is_null());
    // After the marker: logical name and line, columns in characters.
    assert_eq!(value[2]["file"], "orig.ray");
    assert_eq!(value[2]["line"], 100);
    assert_eq!(value[3]["column"], 8);
    assert_eq!(value[3]["end_column"], 11);
    // No place: null positions, the unit's file.
    assert_eq!(value[5]["file"], "scene.ray");
    assert!(value[5]["line"].is_null() && value[5]["end_column"].is_null());
}

#[test]
fn long_lines_are_cut_around_the_span() {
    // A 3 MB scene on one line, with a problem in the middle.
    let mut text = "sphere 1 0 0 0 ".repeat(100_000);
    let at = text.len();
    text.push_str("bogus 1 2 3 ");
    text.push_str(&"sphere 1 0 0 0 ".repeat(100_000));
    text.push('\n');
    let unit = SourceUnit::from_text("long.ray", &text);
    let mut diags = Diagnostics::new();
    diags.push(
        Diagnostic::new(codes::UNKNOWN_KEYWORD, "unknown keyword `bogus`").with_file_label(
            FileSpan::new(FileId(0), at as u32, at as u32 + 5),
            Some("here".into()),
        ),
    );
    let out = render_human(&unit.map, &diags, &HumanOptions::plain());
    assert!(out.len() < 2_000, "{} bytes", out.len());
    assert!(out.contains("bogus 1 2 3"), "{out}");
    assert!(out.contains(&format!("[long.ray:1:{}]", at + 1)), "{out}");
    assert!(out.contains("╰── here"), "{out}");
}

#[test]
fn extend_applies_the_destination_cap() {
    let error = || Diagnostic::new(codes::UNDEFINED_OBJECT, "undefined");
    let mut a = Diagnostics::with_cap(2);
    a.push(error());
    let mut b = Diagnostics::with_cap(100);
    for _ in 0..5 {
        b.push(error());
    }
    a.extend(b);
    assert_eq!(a.error_count(), 6);
    assert_eq!(a.as_slice().len(), 2);
    assert_eq!(a.dropped(), 4);
}

#[test]
fn extend_keeps_what_fits() {
    let error = || Diagnostic::new(codes::UNDEFINED_OBJECT, "undefined");
    let mut a = Diagnostics::with_cap(3);
    let mut b = Diagnostics::with_cap(3);
    for _ in 0..25 {
        b.push(error());
    }
    a.extend(b);
    assert_eq!(
        (a.error_count(), a.as_slice().len(), a.dropped()),
        (25, 3, 22)
    );
}

#[test]
fn labels_over_many_lines_are_shortened() {
    let text = format!("list\n{}end\n", "  sphere 1 0 0 0\n".repeat(1000));
    let unit = SourceUnit::from_text("big.ray", &text);
    let mut diags = Diagnostics::new();
    diags.push(
        Diagnostic::new(codes::NOT_ALLOWED_HERE, "a whole aggregate").with_file_label(
            FileSpan::new(FileId(0), 0, text.len() as u32 - 1),
            Some("this".into()),
        ),
    );
    let out = render_human(&unit.map, &diags, &HumanOptions::plain());
    assert!(out.lines().count() < 20, "{out}");
    assert!(out.contains("[big.ray:1:1]"), "{out}");
    // JSON keeps the real extent.
    let json = json_diagnostics(&unit.map, &diags, Severity::Hint);
    assert_eq!(json[0].location.end_line, Some(1002));
}
