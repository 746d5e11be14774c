use super::*;
use crate::diagnostic::Severity;

/// Parses with or without the fast lane.
fn parse_lane(text: &str, fast: bool) -> (File, Diagnostics) {
    let unit = SourceUnit::from_text("t.ray", text);
    let mut diags = Diagnostics::new();
    let mut builder = TreeBuilder::default();
    let mut parser = Parser::new(&unit.text, &unit.map, LexOptions::default(), &mut diags);
    parser.fast_lane = fast;
    parser.file(&mut builder);
    let comments = parser.finish();
    (builder.finish(comments), diags)
}

#[test]
fn fast_lane_builds_the_same_items() {
    let cases = [
        "sphere 1 0 0 0\nsphere s 0.5 -1 2.25 3\nbox 0 0 0 1 1 1 end",
        "cone 1 0 0 0 0.5 0 0 1 cylinder s 1 0 0 0 0 0 1 disc 1 0 0 0 0 0 1",
        "plane 0 0 0 0 0 1 torus 2 0.5 0 0 0 0 0 1",
        "triangle 0 0 0 1 0 0 0 1 0\ntriangle 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1",
        "triangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1",
        "polygon s\n0 0 0 1 0 0 1 1 0\n0 1 0\nblob 0.5 1 1 0 0 0 1 1 1 0 0",
        "sphere 1 0 0 0 translate 1 0 0\nsphere 1 0 0 /* c */ 0\nsphere 1 0 0 1e1",
        "sphere 1 0 0\nsphere 1 0 0 0 0\nsphere diffuse 1 0 0 1 0 0 0\nsphere 1 (2) 0 0",
        "sphere - 1 0 0 0 sphere 1.5.3 0 0 0 sphere 1 0 0 0x",
        "list sphere 1 0 0 0 end sphere s 1 0 0 0 texture wood",
    ];
    for text in cases {
        let (fast, fd) = parse_lane(text, true);
        let (slow, sd) = parse_lane(text, false);
        assert_eq!(fast, slow, "{text}");
        let f: Vec<_> = fd
            .iter()
            .map(|d| (d.code.code, d.message.clone()))
            .collect();
        let s: Vec<_> = sd
            .iter()
            .map(|d| (d.code.code, d.message.clone()))
            .collect();
        assert_eq!(f, s, "{text}");
    }
}

#[test]
fn replayed_runs_parse_like_the_parser() {
    let text = "surface s diffuse 1 0 0\nsphere 1 0 0 0\nsphere s 1 2 3 4\nbox 0 0 0 1 1 1\n\
        list\nsphere 1 0 0 0\nsphere 2 0 0 0\nend\nname n\nsphere 1 0 0 0\nfilter box 2\n\
        sphere 1 0 0 0 translate 1 0 0\n/* sphere 1 0 0 0\nsphere 2 0 0 0 */\nsphere 3 0 0 0\n\
        poly 0 0 0 1 0 0 1 1 0\nsphere 1 0 0\nsphere 9 9 9 9\ncone 1 0 0 0 2 0 0 1";
    let unit = SourceUnit::from_text("t.ray", text);
    let mut plain_diags = Diagnostics::new();
    let plain = parse_tree(&unit, LexOptions::default(), &mut plain_diags);
    let describe =
        |d: &Diagnostics| -> Vec<_> { d.iter().map(|d| (d.code.code, d.primary())).collect() };
    let mut replayed = 0;
    for start in 0..=text.len() as u32 {
        let run = read_plain_run(&unit, LexOptions::default(), start);
        let used = std::cell::Cell::new(false);
        let mut read = || {
            used.set(true);
            std::mem::take(&mut PlainRun { ..run_copy(&run) })
        };
        let mut diags = Diagnostics::new();
        let mut builder = TreeBuilder::default();
        let parsed = parse_with_prescan(
            &unit,
            LexOptions::default(),
            &mut builder,
            &mut diags,
            start,
            &mut read,
        );
        let tree = builder.finish(parsed.comments);
        assert_eq!(tree, plain, "split at {start}");
        assert_eq!(describe(&diags), describe(&plain_diags), "split at {start}");
        if used.get() && !run.records.is_empty() {
            replayed += 1;
        }
    }
    assert!(replayed >= 8, "only {replayed} split points replayed a run");
    // The split finder picks a line after a complete item.
    let at = plain_split_point(text, 0, text.len()).unwrap() as usize;
    assert!(
        text[at..].starts_with("sphere 1 0 0 0\nsphere s"),
        "{}",
        &text[at..]
    );
}

fn run_copy(run: &PlainRun) -> PlainRun {
    PlainRun {
        start: run.start,
        end: run.end,
        records: run.records.clone(),
        numbers: run.numbers.clone(),
    }
}

fn parse_str(text: &str) -> (File, Diagnostics) {
    let unit = SourceUnit::from_text("t.ray", text);
    let mut diags = Diagnostics::new();
    let file = parse_tree(&unit, LexOptions::default(), &mut diags);
    (file, diags)
}

fn codes_of(d: &Diagnostics) -> Vec<&'static str> {
    d.iter().map(|d| d.code.code).collect()
}

#[test]
fn corpus_files_without_directives_parse_cleanly() {
    let dirs = [
        "../shared/corpus/rayshade4-examples",
        "../shared/corpus/spd",
    ];
    let mut seen = 0;
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().and_then(|s| s.to_str()) != Some("ray") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            if text.lines().any(|l| l.trim_start().starts_with('#')) {
                continue;
            }
            let (file, d) = parse_str(&text);
            let errors: Vec<_> = d.iter().filter(|d| d.severity == Severity::Error).collect();
            assert!(errors.is_empty(), "{}: {:#?}", p.display(), errors);
            assert!(!file.items.is_empty());
            seen += 1;
        }
    }
    assert!(seen >= 20, "only {seen} corpus files found");
}

#[test]
fn aggregates_nest_and_close() {
    let (file, d) = parse_str("name a list sphere 1 0 0 0 union box 0 0 0 1 1 1 sphere 1 0 0 0 end end scale 2 2 2\nobject a");
    assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
    assert_eq!(file.items.len(), 2);
    let ItemKind::Instance(inst) = &file.items[0].kind else {
        panic!()
    };
    assert!(inst.name.is_some());
    assert_eq!(inst.transforms.len(), 1);
    let Object::Aggregate(agg) = &inst.object else {
        panic!()
    };
    assert_eq!(agg.items.len(), 2);
}

#[test]
fn triangle_forms_and_poly() {
    let (file, d) = parse_str(
        "triangle 0 0 0 1 0 0 0 1 0\ntriangle s 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\ntriangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1\npolygon 0 0 0 1 0 0 1 1 0 0 1 0",
    );
    assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
    assert_eq!(file.items.len(), 4);
    let ItemKind::Instance(i) = &file.items[1].kind else {
        panic!()
    };
    let Object::Primitive(p) = &i.object else {
        panic!()
    };
    assert!(p.surface.is_some());
    let Shape::Triangle(v) = &p.shape else {
        panic!()
    };
    assert!(v[0].normal.is_some());
}

#[test]
fn expressions_follow_reference_precedence() {
    let (file, d) = parse_str("sphere (-2^2) (2^3^2) (8/2/2) (-2*3^2)");
    assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
    let ItemKind::Instance(i) = &file.items[0].kind else {
        panic!()
    };
    let Object::Primitive(p) = &i.object else {
        panic!()
    };
    let Shape::Sphere { radius, .. } = &p.shape else {
        panic!()
    };
    // -2^2 = -(2^2)
    let ExprKind::Paren(inner) = &radius.kind else {
        panic!()
    };
    assert!(matches!(
        inner.kind,
        ExprKind::Unary {
            op: UnaryOp::Neg,
            ..
        }
    ));
}

/// Parses twice as lowering does: again with the number of aggregates
/// the first parse left open. The tree of the second parse, as nested
/// keywords, and the diagnostics (`CODE@offset` of the primary label).
fn parse_repaired(text: &str) -> (String, Vec<String>) {
    fn shape(items: &[Item], out: &mut String) {
        for item in items {
            if let ItemKind::Instance(inst) = &item.kind {
                match &inst.object {
                    Object::Aggregate(a) => {
                        out.push_str(match a.head.kind {
                            AggregateKind::List => "list[",
                            AggregateKind::Grid(_) => "grid[",
                            AggregateKind::Union => "union[",
                            AggregateKind::Intersect => "intersect[",
                            AggregateKind::Difference => "difference[",
                        });
                        shape(&a.items, out);
                        out.push_str("] ");
                    }
                    Object::Primitive(p) => out.push_str(&format!("{} ", p.keyword.as_str())),
                    Object::Reference { .. } => out.push_str("object "),
                }
            } else if let ItemKind::Error { .. } = item.kind {
                out.push_str("error ");
            } else {
                out.push_str("option ");
            }
        }
    }
    let unit = SourceUnit::from_text("t.ray", text);
    let mut first = Diagnostics::new();
    let parsed = parse_unit(
        &unit,
        ParseOptions::default(),
        &mut TreeBuilder::default(),
        &mut first,
    );
    let options = ParseOptions {
        missing_ends: parsed.unclosed,
        ..ParseOptions::default()
    };
    let mut diags = Diagnostics::new();
    let mut builder = TreeBuilder::default();
    let again = parse_unit(&unit, options, &mut builder, &mut diags);
    let file = builder.finish(again.comments);
    let mut out = String::new();
    shape(&file.items, &mut out);
    let found = diags
        .iter()
        .map(|d| format!("{}@{}", d.code.code, d.primary().map_or(0, |s| s.start)))
        .collect();
    (out.trim_end().replace(" ]", "]"), found)
}

#[test]
fn missing_ends_are_placed_by_the_layout() {
    // The grid's members end before the line at its column.
    let (tree, d) =
        parse_repaired("list\n  grid 2 2 2\n    sphere 1 0 0 0\n  sphere 1 2 0 0\nend\n");
    assert_eq!(tree, "list[grid[sphere] sphere]");
    assert_eq!(d, ["RS013@7"]);
    // An `end` left of the innermost head closes an outer one.
    let (tree, d) = parse_repaired("list\n  list\n    sphere 1 0 0 0\nend\nsphere 1 0 0 0\n");
    assert_eq!(tree, "list[list[sphere]] sphere");
    assert_eq!(d, ["RS013@7"]);
    // An item only the top level allows closes what is missing.
    let (tree, d) = parse_repaired("list\nsphere 1 0 0 0\neyep 0 0 1\nsphere 1 0 0 0\n");
    assert_eq!(tree, "list[sphere] option sphere");
    assert_eq!(d, ["RS013@0"]);
    // Without indentation to go by: at the end of the file, as before.
    let (tree, d) = parse_repaired("list\nlist\nsphere 1 0 0 0\nend\nsphere 1 0 0 0\n");
    assert_eq!(tree, "list[list[sphere] sphere]");
    assert_eq!(d, ["RS013@0"]);
    // An `end` at the head's column is the head's own; members on the
    // head's line do not decide the indentation.
    let (tree, d) = parse_repaired(
        "list\n  union sphere 1 0 0 0\n    sphere 1 1 0 0\n  end\n  sphere 1 0 0 0\n",
    );
    assert_eq!(tree, "list[union[sphere sphere] sphere]");
    assert_eq!(d, ["RS013@0"]);
    // Two missing: each closed where its members end.
    let (tree, d) = parse_repaired("list\n  grid 2 2 2\n    sphere 1 0 0 0\n  list\n    sphere 1 0 0 0\n  sphere 1 0 0 0\nend\n");
    assert_eq!(tree, "list[grid[sphere] list[sphere] sphere]");
    assert_eq!(d, ["RS013@7", "RS013@39"]);
}

#[test]
fn rejected_text_is_passed_over_quietly() {
    let text = "sphere 1 0 0 BAD\nBAD translate 1 0 0\nlist\n  sphere 1 0 0 0\n  BAD\nend\nsphere (1 + BAD) 0 0 0\n";
    let mut unit = SourceUnit::from_text("t.ray", text);
    unit.map.rejected = text
        .match_indices("BAD")
        .map(|(i, _)| Span::new(i as u32, i as u32 + 3))
        .collect();
    let mut diags = Diagnostics::new();
    let file = parse_tree(&unit, LexOptions::default(), &mut diags);
    assert_eq!(codes_of(&diags), Vec::<&str>::new(), "{diags:#?}");
    let kinds: Vec<bool> = file
        .items
        .iter()
        .map(|i| matches!(i.kind, ItemKind::Error { .. }))
        .collect();
    // The first sphere (with the line after it, skipped as the rest of
    // it) is an error; the list keeps its sphere and gets an error member
    // (so that it is not "empty"); the last sphere has an error for its
    // radius (which lowering leaves out quietly).
    assert_eq!(kinds, [true, false, false]);
    let ItemKind::Instance(Instance {
        object: Object::Aggregate(list),
        ..
    }) = &file.items[1].kind
    else {
        panic!("{:?}", file.items[1]);
    };
    assert!(matches!(list.items[1].kind, ItemKind::Error { .. }));
    // Without the marks, the same text has its ordinary errors.
    let (_, d) = parse_str(text);
    assert!(d.error_count() >= 3, "{d:#?}");
    // A file ending in a comment never closed: the list's `end` may be
    // in it, so it is not reported as unclosed.
    let (_, d) = parse_str("list\n  sphere 1 0 0 0\n  /* never closed\nend\n");
    assert_eq!(codes_of(&d), ["RS001"]);
}

#[test]
fn errors_are_all_reported_and_parsing_goes_on() {
    let (file, d) = parse_str(
        "sphere 1 0 0\nsamples 4\nsphere 1 0 0 0\nbox 0 0 0 1 1 1 1\nend\nlist sphere 1 0 0 0",
    );
    let c = codes_of(&d);
    assert_eq!(
        c,
        vec!["RS012", "RS011", "RS012", "RS014", "RS013"],
        "{:#?}",
        d
    );
    // The good sphere and the list survive.
    assert!(
        file.items
            .iter()
            .filter(|i| matches!(i.kind, ItemKind::Instance(_)))
            .count()
            >= 2
    );
}

#[test]
fn invalid_characters_are_skipped() {
    let (file, d) = parse_str("sphere 1 0 0 0; { sphere 2 0 0 0 }");
    assert_eq!(codes_of(&d), vec!["RS002", "RS002", "RS002"]);
    assert_eq!(file.items.len(), 2);
}

#[test]
fn deep_nesting_does_not_recurse() {
    let n = 20_000;
    let text = format!("{}sphere 1 0 0 0 {}", "list ".repeat(n), "end ".repeat(n));
    let (file, d) = parse_str(&text);
    assert!(d.as_slice().is_empty());
    assert_eq!(file.items.len(), 1);
    // Unclosed: one diagnostic per open aggregate, capped.
    let text = "list ".repeat(n);
    let (_, d) = parse_str(&text);
    assert!(d.error_count() >= 1 && d.error_count() <= 3);
}

#[test]
fn deep_expressions_are_bounded() {
    let text = format!("sphere {}1{} 0 0 0", "(".repeat(5000), ")".repeat(5000));
    let (_, d) = parse_str(&text);
    assert!(codes_of(&d).contains(&"RS015"));
}

#[test]
fn object_and_heightfield_surface_lookahead() {
    let (file, d) =
        parse_str("object s1 csg\nobject csg\nheightfield txt001 hf000.tga\nheightfield hf000.tga");
    assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
    let surf = |i: usize| match &file.items[i].kind {
        ItemKind::Instance(Instance {
            object: Object::Reference { surface, .. },
            ..
        }) => surface.is_some(),
        ItemKind::Instance(Instance {
            object: Object::Primitive(p),
            ..
        }) => p.surface.is_some(),
        _ => panic!(),
    };
    assert!(surf(0) && !surf(1) && surf(2) && !surf(3));
}

#[test]
fn inline_components_take_only_their_numbers() {
    let (file, d) = parse_str(
        "sphere diffuse 0 1 0  1 0 0 0\nplane ambient .1 .1 .1 diffuse .7 .7 .7 0 0 0  0 0 1\nsphere translu 1 1 1 1 5 2 0 0 0",
    );
    assert!(d.as_slice().is_empty(), "{:?}", codes_of(&d));
    assert_eq!(file.items.len(), 3);
}

#[test]
fn options_in_aggregates_are_rejected() {
    let (_, d) = parse_str("list light 1 point 0 0 0 sphere 1 0 0 0 end");
    assert_eq!(codes_of(&d), vec!["RS016"]);
}

#[test]
fn path_in_expression() {
    let (_, d) = parse_str("sphere (a/b) 0 0 0");
    assert_eq!(codes_of(&d), vec!["RS018"]);
}
