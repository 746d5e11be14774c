//! Tests of the preprocessor, through its public entry point and the
//! source map (`resolve` + `position`).

use super::*;
use crate::diagnostic::{Diagnostic, Severity};
use crate::span::{FileId, Span};

// ---- helpers

/// Preprocesses `files[0]` with the others available to `#include`.
fn run_with(files: &[(&str, &[u8])], options: &PreprocessOptions) -> (SourceUnit, Diagnostics) {
    let mut loader = MemoryLoader::new();
    for (path, text) in files {
        loader.insert(path, text.to_vec());
    }
    let mut diags = Diagnostics::new();
    let unit = preprocess(Path::new(files[0].0), &loader, options, &mut diags)
        .expect("main file is readable");
    check_map(&unit);
    (unit, diags)
}

fn run(files: &[(&str, &str)]) -> (SourceUnit, Diagnostics) {
    let files: Vec<(&str, &[u8])> = files.iter().map(|(p, t)| (*p, t.as_bytes())).collect();
    run_with(&files, &PreprocessOptions::default())
}

fn pp(text: &str) -> (SourceUnit, Diagnostics) {
    run(&[("main.ray", text)])
}

/// Output text of a single file.
fn out(text: &str) -> String {
    pp(text).0.text.to_string()
}

fn codes(d: &Diagnostics) -> Vec<&'static str> {
    d.iter().map(|d| d.code.code).collect()
}

fn find(d: &Diagnostics, code: &str) -> Diagnostic {
    d.iter()
        .find(|x| x.code.code == code)
        .cloned()
        .unwrap_or_else(|| panic!("no {code} in {:?}", codes(d)))
}

/// Checks the source map invariants: contiguous, sorted segments covering
/// the output, exact segments spelling the output byte for byte.
fn check_map(unit: &SourceUnit) {
    let map = &unit.map;
    assert_eq!(map.output_len as usize, unit.text.len(), "output_len");
    let segs = &map.segments;
    assert!(!segs.is_empty(), "at least one segment");
    assert_eq!(segs[0].out_start, 0);
    for pair in segs.windows(2) {
        assert!(pair[0].out_start < pair[1].out_start, "sorted: {pair:?}");
    }
    if let Some(last) = segs.last() {
        assert!(last.out_start <= map.output_len);
        if map.output_len > 0 {
            assert!(last.out_start < map.output_len, "no empty last segment");
        }
    }
    for (i, s) in segs.iter().enumerate() {
        let end = segs.get(i + 1).map_or(map.output_len, |n| n.out_start);
        let file = map.file(s.file);
        assert!(
            (s.file_start + s.file_len) as usize <= file.text.len(),
            "segment inside its file: {s:?}"
        );
        if s.exact {
            assert_eq!(s.file_len, end - s.out_start, "exact length: {s:?}");
            let a = &unit.text[s.out_start as usize..end as usize];
            let b = &file.text[s.file_start as usize..(s.file_start + s.file_len) as usize];
            assert_eq!(a, b, "exact segment spells its file text: {s:?}");
        }
        if let Some(e) = s.expansion {
            assert!((e.0 as usize) < map.expansions.len());
        }
    }
}

/// Output span of the `nth` occurrence of `needle`.
fn span_of(unit: &SourceUnit, needle: &str, nth: usize) -> Span {
    let mut from = 0;
    for _ in 0..nth {
        from += unit.text[from..].find(needle).expect("needle") + 1;
    }
    let at = from
        + unit.text[from..]
            .find(needle)
            .unwrap_or_else(|| panic!("`{needle}` in output"));
    Span::new(at as u32, (at + needle.len()) as u32)
}

/// `name:line:col` of the output text `needle` (its `nth` occurrence).
fn where_is(unit: &SourceUnit, needle: &str, nth: usize) -> String {
    let r = unit
        .map
        .resolve(span_of(unit, needle, nth))
        .expect("resolves");
    let p = unit.map.position(r.span);
    format!("{}:{}:{}", p.name, p.line, p.column)
}

fn position_of(unit: &SourceUnit, span: crate::span::FileSpan) -> String {
    let p = unit.map.position(span);
    format!("{}:{}:{}", p.name, p.line, p.column)
}

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/corpus/rayshade4-examples")
        .join(name)
}

fn corpus_unit(name: &str, options: &PreprocessOptions) -> (SourceUnit, Diagnostics) {
    let mut diags = Diagnostics::new();
    let unit = preprocess(&corpus(name), &FsLoader, options, &mut diags).expect("corpus file");
    check_map(&unit);
    (unit, diags)
}

// ---- plain files and the fast path

#[test]
fn plain_file_is_shared_not_copied() {
    let (unit, diags) = pp("sphere 1 0 0 0 /* # no */\n// #define\nbox 1 2 3 4 5 6\n");
    assert!(diags.as_slice().is_empty());
    assert!(SharedText::ptr_eq(&unit.text, &unit.map.files[0].text));
    assert_eq!(unit.map.segments.len(), 1);
}

#[test]
fn unchanged_output_is_shared_too() {
    // A quote makes the fast check unsure; nothing changes, so the text is
    // still the file's own.
    let (unit, _) = pp("sphere 1 0 0 0 /* it's */\n");
    assert!(SharedText::ptr_eq(&unit.text, &unit.map.files[0].text));
}

#[test]
fn empty_file() {
    let (unit, diags) = pp("");
    assert_eq!(&*unit.text, "");
    assert!(diags.as_slice().is_empty());
    let (unit, _) = pp("#define X 1\n");
    assert_eq!(&*unit.text, "\n");
}

// ---- object-like and function-like macros

#[test]
fn object_like_macros() {
    assert_eq!(
        out("#define R 0.5\nsphere R 0 0 0\n"),
        "\nsphere 0.5 0 0 0\n"
    );
    assert_eq!(out("#define A B\n#define B 2\nA\n"), "\n\n2\n");
    assert_eq!(out("#define E\na E b\n"), "\na  b\n");
    assert_eq!(out("#define X 1\n#undef X\nX\n"), "\n\nX\n");
    assert_eq!(out("#  define  X  1  /* c */\n X\n"), "\n 1\n");
}

#[test]
fn cpp_tokenization_reaches_inside_rayshade_words() {
    assert_eq!(out("#define map MAP\nplanet.map\n"), "\nplanet.MAP\n");
    assert_eq!(out("#define surf S\nmy-surf\n"), "\nmy-S\n");
    // pp-numbers are single tokens and never macro names.
    assert_eq!(
        out("#define e5 X\n#define d Y\n1e5 3d 0x10e5 .5d\n"),
        "\n\n1e5 3d 0x10e5 .5d\n"
    );
    // Nothing inside comments or string literals.
    assert_eq!(out("#define X 1\n/* X */ \"X\" X\n"), "\n/* X */ \"X\" 1\n");
}

#[test]
fn function_like_macros() {
    assert_eq!(
        out("#define EXPAND(x)\tscale x x x\nEXPAND(0.7)\n"),
        "\nscale 0.7 0.7 0.7\n"
    );
    // GCC keeps a number and a following `+` apart (`1e+5` could form).
    assert_eq!(out("#define F(a, b) a+b\nF( 1 , 2 )\n"), "\n1 +2\n");
    assert_eq!(out("#define F(a, b) a*b\nF( x , 2 )\n"), "\nx*2\n");
    assert_eq!(out("#define F(x) [x]\nF((a,b))\n"), "\n[(a,b)]\n");
    assert_eq!(out("#define F() 7\nF()\n"), "\n7\n");
    // Not followed by `(`: left alone (the white space stays).
    assert_eq!(out("#define F(x) x\nF + F\n"), "\nF + F\n");
    assert_eq!(out("#define F(x) x\nF\n(1)\n"), "\n1\n");
}

#[test]
fn multi_line_invocations() {
    let text = "#define V(x, y, z) x y z\nsphere 1 V(1,\n   2, /* two */\n   3) box\n";
    assert_eq!(out(text), "\nsphere 1 1 2 3 box\n");
    // A directive inside the arguments is processed, as GCC does.
    let text = "#define V(x, y) x y\nV(1,\n#ifdef NOPE\n 9\n#else\n 2\n#endif\n) end\n";
    assert_eq!(out(text), "\n1 2 end\n");
}

#[test]
fn nested_macros_and_rescanning() {
    assert_eq!(
        out("#define N 0.7\n#define EXPAND(x) scale x x x\nEXPAND(N)\n"),
        "\n\nscale 0.7 0.7 0.7\n"
    );
    assert_eq!(
        out("#define f(x) x*g\n#define g(x) (x)\nf(1)(2)\n"),
        "\n\n1*(2)\n"
    );
    assert_eq!(out("#define f(x) (x)\n#define g f\ng(3)\n"), "\n\n(3)\n");
    assert_eq!(out("#define F(x) <x>\nF(F(1))\n"), "\n< <1> >\n");
    assert_eq!(out("#define F(x) [x]\nF(F(1))\n"), "\n[[1]]\n");
    // Self-reference terminates (painted blue).
    assert_eq!(out("#define foo foo bar\nfoo\n"), "\nfoo bar\n");
    assert_eq!(out("#define a b\n#define b a\na b\n"), "\n\na b\n");
    assert_eq!(out("#define f(x) x f\nf(1)(2)\n"), "\n1 f(2)\n");
    // The C standard's example (6.10.3.5), spaced as GCC prints it.
    let text = "#define x 3\n#define f(a) f(x * (a))\n#undef x\n#define x 2\n#define g f\n#define z z[0]\n#define h g(~\n#define m(a) a(w)\n#define w 0,1\n#define t(a) a\n#define p() int\n#define q(x) x\n#define r(x,y) x ## y\n#define str(x) # x\nf(y+1) + f(f(z)) % t(t(g)(0) + t)(1);\ng(x+(3,4)-w) | h 5) & m\n(f)^m(m);\np() i[q()] = { q(1), r(2,3), r(4,), r(,5), r(,) };\nchar c[2][6] = { str(hello), str() };\n";
    // (Text around the calls is copied as it is, so `r(,5), r(,) }` keeps
    // both blanks where GCC prints one.)
    let o = out(text).replace("  ", " ");
    let o: Vec<&str> = o.lines().filter(|l| !l.is_empty()).collect();
    assert_eq!(
        o[0],
        "f(2 * (y+1)) + f(2 * (f(2 * (z[0])))) % f(2 * (0)) + t(1);"
    );
    assert_eq!(
        o[1],
        "f(2 * (2 +(3,4)-0,1)) | f(2 * (~ 5)) & f(2 * (0,1))^m(0,1);"
    );
    assert_eq!(o[2], "int i[] = { 1, 23, 4, 5, };");
    assert_eq!(o[3], "char c[2][6] = { \"hello\", \"\" };");
}

#[test]
fn stringify_and_paste() {
    assert_eq!(
        out("#define S(x) #x\nS(  a  +  \"b\\n\"  )\n"),
        "\n\"a + \\\"b\\\\n\\\"\"\n"
    );
    assert_eq!(
        out("#define CAT(a, b) a ## b\nCAT(sph, ere) CAT(1, .5) CAT(x, )\n"),
        "\nsphere 1.5 x\n"
    );
    assert_eq!(
        out("#define CAT(a, b) a##b\n#define sphere SPHERE\nCAT(sph, ere)\n"),
        "\n\nSPHERE\n"
    );
    // `##` operands are not macro-expanded first; `#` neither.
    assert_eq!(
        out("#define N 1\n#define CAT(a, b) a ## b\n#define S(x) #x\nCAT(N, 2) S(N)\n"),
        "\n\n\nN2 \"N\"\n"
    );
    // An invalid paste is an error and keeps both tokens.
    let (unit, diags) = pp("#define CAT(a, b) a ## b\nCAT(., map)\n");
    assert_eq!(codes(&diags), ["RS077"]);
    assert_eq!(&*unit.text, "\n. map\n");
}

#[test]
fn variadic_macros() {
    assert_eq!(
        out("#define V(...) [__VA_ARGS__]\nV(1, 2,3)\n"),
        "\n[1, 2,3]\n"
    );
    assert_eq!(
        out("#define V(a, args...) a: args\nV(1, 2, 3)\n"),
        "\n1: 2, 3\n"
    );
    assert_eq!(
        out("#define E(f, ...) f(x , ## __VA_ARGS__)\nE(g) E(g, 1)\n"),
        "\ng(x) g(x , 1)\n"
    );
    assert_eq!(out("#define V(a, ...) a __VA_ARGS__\nV(1)|\n"), "\n1 |\n");
}

#[test]
fn output_spacing_avoids_pastes_like_gcc() {
    assert_eq!(out("#define M -1\n-M\n"), "\n- -1\n");
    assert_eq!(out("#define P +\n+P\n"), "\n+ +\n");
    assert_eq!(out("#define S /\nS*x*/ S/\n"), "\n/ *x*/ / /\n");
    assert_eq!(
        out("#define F(x) x\nF(a)b F(1).5 F(-)- F(a).map\n"),
        "\na b 1 .5 - - a.map\n"
    );
    assert_eq!(out("#define F(x) -x\nF(-1)\n"), "\n- -1\n");
    // A path stays one rayshade word.
    let text =
        "#define IMAGEFILE /usr/u/utah/img/mandrill.rle\ntexture image IMAGEFILE map planar\n";
    assert_eq!(
        out(text),
        "\ntexture image /usr/u/utah/img/mandrill.rle map planar\n"
    );
    assert_eq!(out("#define DIR ../maps\nDIR/x.hf\n"), "\n../maps/x.hf\n");
    // Back to back expansions.
    assert_eq!(
        out("#define A a\n#define F(x) x\nF(A)A F(1)F(2)\n"),
        "\n\na a 1 2\n"
    );
}

/// Where GCC's cpp puts a space between the end of a macro expansion and a
/// directly following token (measured with `cpp -P` on `W(K)b` for every
/// pair): each entry is a first token and the tokens that get a space
/// after it; all other pairs stay joined.
#[test]
fn paste_table() {
    const TOKENS: &[&str] = &[
        "+", "-", "*", "/", "%", "<", ">", "=", "!", "&", "|", "^", "~", "?", ":", ";", ".", ",",
        "(", ")", "[", "]", "{", "}", "#", "->", "++", "--", "<<", ">>", "<=", ">=", "==", "!=",
        "&&", "||", "...", "+=", "-=", "<<=", "a", "1", "\"s\"", "'c'", "@", "`",
    ];
    const SPACED: &[(&str, &str)] = &[
        ("+", "+ = ++ == +="),
        ("-", "- > = -> -- >> >= == -="),
        ("*", "= =="),
        ("/", "* / = =="),
        ("%", "> = : >> >= =="),
        ("<", "% < = : << <= == <<="),
        (">", "> = >> >= =="),
        ("=", "= =="),
        ("!", "= =="),
        ("&", "= & == &&"),
        ("|", "= | == ||"),
        ("^", "= =="),
        (":", "> : >> >="),
        (".", "% . ... 1"),
        ("#", "% #"),
        ("->", "*"),
        ("<<", "= =="),
        (">>", "= =="),
        ("<=", "> >> >="),
        ("a", "a 1 \"s\" 'c'"),
        ("1", "+ - . -> ++ -- ... += -= a 1 'c'"),
    ];
    let mut text = String::from("#define W(x) x\n");
    for (i, a) in TOKENS.iter().enumerate() {
        text.push_str(&format!("#define K{i} {a}\n"));
    }
    let mut expected = Vec::new();
    for (i, a) in TOKENS.iter().enumerate() {
        let spaced: Vec<&str> = SPACED
            .iter()
            .find(|(x, _)| x == a)
            .map_or(vec![], |(_, l)| l.split(' ').collect());
        for b in TOKENS {
            text.push_str(&format!("W(K{i}){b}\n"));
            let sep = if spaced.contains(b) { " " } else { "" };
            expected.push(format!("{a}{sep}{b}"));
        }
    }
    let output = out(&text);
    let got: Vec<&str> = output.lines().filter(|l| !l.is_empty()).collect();
    let wrong: Vec<String> = got
        .iter()
        .zip(&expected)
        .filter(|(g, e)| **g != e.as_str())
        .map(|(g, e)| format!("{g:?} (cpp: {e:?})"))
        .collect();
    assert_eq!(got.len(), expected.len());
    assert!(wrong.is_empty(), "{wrong:?}");
}

// ---- conditionals

#[test]
fn conditionals() {
    let text = "#if 1\na\n#else\nb\n#endif\n#ifdef X\nc\n#elif defined(Y) || 2 > 1\nd\n#else\ne\n#endif\n#ifndef X\nf\n#endif\n";
    assert_eq!(out(text), "\na\n\n\nd\n\n\nf\n\n");
    let text = "#define X 3\n#if X * 2 == 6 && !defined Z && (X << 2) == 12 && (-1 >> 1) == -1 && 7 % 4 == 3\nyes\n#endif\n";
    assert!(out(text).contains("yes"));
    assert!(out(
        "#if 0x10 == 16 && 010 == 8 && 'A' == 65 && (1 ? 2 : 3) == 2 && ~0 == -1\nyes\n#endif\n"
    )
    .contains("yes"));
    assert!(out("#if UNKNOWN == 0 && !UNKNOWN\nyes\n#endif\n").contains("yes"));
    assert!(out("#if 0 && 1 / 0\n#else\nyes\n#endif\n").contains("yes"));
    assert!(out("#define D defined(X)\n#define X\n#if D\nyes\n#endif\n").contains("yes"));
}

#[test]
fn nested_conditionals_and_skipped_groups() {
    let text = "#if 0\n#if 1\nno\n#else\nno\n#endif\n#define X /* #endif */\n#bogus\n# don't\n#else\n#if 1\nyes\n#endif\n#endif\n#ifdef X\nno\n#endif\n";
    let (unit, diags) = pp(text);
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert!(unit.text.contains("yes"));
    assert!(!unit.text.contains("no"));
    // Comments hide directives, also in skipped groups.
    let (unit, diags) = pp("#if 0\n/*\n#endif\n*/\n#endif\nok\n");
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(unit.text.trim(), "ok");
    // As in GCC, an unclosed `'` runs to the end of its line, so a `/*`
    // after it starts no comment.
    let (unit, diags) = pp("#if 0\nit's /* x\n#endif\nok */\n");
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(unit.text.trim(), "ok */");
}

#[test]
fn condition_overflow_warnings_match_gcc() {
    for text in [
        "#if 010 << -10u ^ 1\n#endif\n",
        "#if 3 << (0 - 10u)\n#endif\n",
        "#if 1 << 63\n#endif\n",
        "#if 0x7fffffffffffffff + 1\n#endif\n",
        "#if -0x7fffffffffffffff - 2\n#endif\n",
    ] {
        let (_, d) = pp(text);
        assert_eq!(codes(&d), ["RS078"], "{text}");
        assert_eq!(d.as_slice()[0].severity, Severity::Warning);
    }
    for text in [
        "#if 1 << 62\n#endif\n",
        "#if 0xffffffffffffffff + 1\n#endif\n",
        "#if 0 && 1 << 70\n#endif\n",
    ] {
        assert!(pp(text).1.as_slice().is_empty(), "{text}");
    }
}

#[test]
fn condition_errors() {
    let (unit, diags) = pp("#if 1 / 0\nx\n#endif\ny\n");
    assert_eq!(codes(&diags), ["RS078"]);
    assert!(!unit.text.contains('x'));
    let (_, diags) =
        pp("#if\n#endif\n#if (1\n#endif\n#if 1.5\n#endif\n#if defined\n#endif\n#if 1 2\n#endif\n");
    assert_eq!(codes(&diags), ["RS078"; 5]);
    let d = find(&pp("#if 1 +\n#endif\n").1, "RS078");
    assert!(d.message.contains("#if"), "{}", d.message);
}

#[test]
fn unbalanced_conditionals() {
    let (unit, diags) = pp("a\n#ifdef X\nb\n#if 1\nc\n");
    assert_eq!(codes(&diags), ["RS074", "RS074"]);
    let d = find(&diags, "RS074");
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:2:2");
    let (_, diags) = pp("#endif\n#else\n#elif 1\n");
    assert_eq!(codes(&diags), ["RS075"; 3]);
    let (_, diags) = pp("#if 1\n#else\n#else\n#endif\n");
    assert_eq!(codes(&diags), ["RS076"]);
    // A conditional cannot end in another file.
    let (_, diags) = run(&[
        ("main.ray", "#if 1\n#include \"end.ray\"\n"),
        ("end.ray", "#endif\n"),
    ]);
    assert_eq!(codes(&diags), ["RS075", "RS074"]);
}

// ---- other directives

#[test]
fn line_directives_set_logical_positions() {
    let (unit, diags) = pp("a\n#line 100 \"other.ray\"\nb\n# 7 \"gnu.ray\" 1 3\nc\n#line 50\nd\n");
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(where_is(&unit, "a", 0), "main.ray:1:1");
    assert_eq!(where_is(&unit, "b", 0), "other.ray:100:1");
    assert_eq!(where_is(&unit, "c", 0), "gnu.ray:7:1");
    assert_eq!(where_is(&unit, "d", 0), "gnu.ray:50:1");
    let (_, diags) = pp("#line x\n#line 5 name\n#line 99999999999\n");
    assert_eq!(codes(&diags), ["RS076"; 3]);
}

#[test]
fn builtin_macros() {
    let (unit, _) =
        pp("a\n__LINE__ __FILE__\n#line 20 \"x.ray\"\n__LINE__ __FILE__ __COUNTER__ __COUNTER__\n");
    assert_eq!(&*unit.text, "a\n2 \"main.ray\"\n\n20 \"x.ray\" 0 1\n");
    assert!(out("#if __LINE__ == 1\nyes\n#endif\n").contains("yes"));
}

#[test]
fn error_warning_pragma_unknown() {
    let (unit, diags) = pp("#error stop here\n#warning careful  now\n#pragma anything\n#ident \"x\"\n#\n# /* null */\n#frobnicate\n#!x\nok\n");
    assert_eq!(codes(&diags), ["RS079", "RS081", "RS076", "RS076"]);
    assert_eq!(diags.as_slice()[0].message, "#error stop here");
    assert_eq!(diags.as_slice()[1].severity, Severity::Warning);
    assert_eq!(diags.as_slice()[1].message, "#warning careful now");
    assert!(unit.text.ends_with("ok\n"));
}

#[test]
fn directive_continuations_and_crlf() {
    assert_eq!(out("#define LONG 1 \\\n  2 \\\n  3\nLONG\n"), "\n1 2 3\n");
    assert_eq!(
        out("#define X 1\r\n#ifdef X\r\nX\r\n#endif\r\n"),
        "\n\n1\r\n\n"
    );
    assert_eq!(out("#def\\\nine Y 2\nY\n"), "\n2\n");
}

#[test]
fn macro_redefinition() {
    let (_, diags) =
        pp("#define X 1\n#define X 1\n#define X  1 \n#define F(a) a\n#define F(a) a\n");
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    let (unit, diags) = pp("#define X 1\n#define X 2\nX\n");
    assert_eq!(codes(&diags), ["RS080"]);
    assert!(unit.text.ends_with("2\n"));
    let d = find(&diags, "RS080");
    assert_eq!(d.severity, Severity::Warning);
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:2:9");
    let note = &d.notes[0];
    assert_eq!(note.message, "previous definition here");
    assert_eq!(position_of(&unit, note.span.unwrap()), "main.ray:1:9");
}

#[test]
fn malformed_defines() {
    let (_, diags) = pp("#define\n#define 1X\n#define F(a,a) a\n#define G(a #\n#define H(x) #y\n#define J ## x\n#define K x ##\n#define defined\n#undef\n");
    assert_eq!(codes(&diags), ["RS076"; 9]);
}

#[test]
fn macro_argument_errors() {
    let (unit, diags) = pp("#define F(a, b) a b\nF(1) F(1,2,3) ok\n");
    assert_eq!(codes(&diags), ["RS077", "RS077"]);
    assert!(unit.text.contains("ok"));
    let d = &diags.as_slice()[0];
    assert!(
        d.message.contains("requires 2 arguments, but only 1 given"),
        "{}",
        d.message
    );
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:2:1");
    assert_eq!(position_of(&unit, d.notes[0].span.unwrap()), "main.ray:1:9");
    let (unit, diags) = pp("#define F(a) a\nsphere F(1\n");
    assert_eq!(codes(&diags), ["RS077"]);
    assert!(unit.text.contains("sphere F"));
}

// ---- includes

#[test]
fn includes_are_relative_to_the_including_file() {
    let (unit, diags) = run(&[
        ("scenes/main.ray", "a\n#include \"parts/p.ray\"\nz\n"),
        ("scenes/parts/p.ray", "b\n#include \"q.ray\"\n"),
        ("scenes/parts/q.ray", "c bad\n"),
    ]);
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(&*unit.text, "a\n\nb\n\nc bad\nz\n");
    assert_eq!(where_is(&unit, "bad", 0), "scenes/parts/q.ray:1:3");
    assert_eq!(where_is(&unit, "z", 0), "scenes/main.ray:3:1");
    let q = unit
        .map
        .files
        .iter()
        .find(|f| f.name.ends_with("q.ray"))
        .unwrap();
    let from = q.included_from.unwrap();
    assert_eq!(position_of(&unit, from), "scenes/parts/p.ray:2:10");
    assert_eq!(
        &unit.map.file(from.file).text[from.start as usize..from.end as usize],
        "\"q.ray\""
    );
}

#[test]
fn include_search_path() {
    let options = PreprocessOptions {
        include_dirs: vec![PathBuf::from("inc1"), PathBuf::from("inc2")],
        ..PreprocessOptions::default()
    };
    let files: &[(&str, &[u8])] = &[
        (
            "main.ray",
            b"#include \"a.ray\"\n#include <b.ray>\n#include \"local.ray\"\n",
        ),
        ("inc2/a.ray", b"A\n"),
        ("inc1/b.ray", b"B\n"),
        ("inc2/b.ray", b"wrong\n"),
        ("local.ray", b"L\n"),
    ];
    let (unit, diags) = run_with(files, &options);
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(
        unit.text.split_whitespace().collect::<Vec<_>>(),
        ["A", "B", "L"]
    );
    assert_eq!(where_is(&unit, "B", 0), "inc1/b.ray:1:1");
    // Computed include.
    let (unit, _) = run(&[
        ("main.ray", "#define F \"x.ray\"\n#include F\n"),
        ("x.ray", "X\n"),
    ]);
    assert!(unit.text.contains('X'));
    let (unit, _) = run(&[
        ("main.ray", "#define F <x.ray>\n#include F\n"),
        ("x.ray", "X\n"),
    ]);
    assert!(
        !unit.text.contains('X'),
        "<…> is not searched in the file's directory"
    );
}

#[test]
fn missing_include() {
    let options = PreprocessOptions {
        include_dirs: vec![PathBuf::from("inc")],
        ..PreprocessOptions::default()
    };
    let (unit, diags) = run_with(
        &[("dir/main.ray", b"#include \"nope.ray\"\nafter\n")],
        &options,
    );
    assert_eq!(codes(&diags), ["RS070"]);
    let d = find(&diags, "RS070");
    let help = d.help.clone().unwrap();
    assert!(
        help.contains("dir/nope.ray") && help.contains("inc/nope.ray"),
        "{help}"
    );
    assert_eq!(
        position_of(&unit, d.primary().unwrap()),
        "dir/main.ray:1:10"
    );
    assert!(unit.text.contains("after"));
    let (_, diags) = pp("#include\n#include nothing\n#include \"\"\n");
    assert_eq!(codes(&diags), ["RS076"; 3]);
}

#[test]
fn include_guards_and_pragma_once() {
    let (unit, diags) = run(&[
        (
            "main.ray",
            "#include \"g.ray\"\n#include \"g.ray\"\n#include \"o.ray\"\n#include \"o.ray\"\n",
        ),
        (
            "g.ray",
            "#ifndef G\n#define G\nguarded\n#include \"g.ray\"\n#endif\n",
        ),
        ("o.ray", "#pragma once\nonce\n"),
    ]);
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(unit.text.matches("guarded").count(), 1);
    assert_eq!(unit.text.matches("once").count(), 1);
    // Same text, shared.
    let g: Vec<_> = unit
        .map
        .files
        .iter()
        .filter(|f| f.name.as_ref() == "g.ray")
        .collect();
    assert!(g.len() >= 2 && SharedText::ptr_eq(&g[0].text, &g[1].text));
}

#[test]
fn import_include_next_and_include_level() {
    let (unit, diags) = run(&[
        ("main.ray", "#import \"i.ray\"\n#import \"i.ray\"\n#include_next \"j.ray\"\n__INCLUDE_LEVEL__ __BASE_FILE__\n"),
        ("i.ray", "I __INCLUDE_LEVEL__ __FILE__\n"),
        ("j.ray", "J\n"),
    ]);
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(
        unit.text.split_whitespace().collect::<Vec<_>>(),
        ["I", "1", "\"i.ray\"", "J", "0", "\"main.ray\""]
    );
}

#[test]
fn include_cycle() {
    let (unit, diags) = run(&[
        ("a.ray", "A\n#include \"b.ray\"\n"),
        ("b.ray", "B\n#include \"a.ray\"\n"),
    ]);
    assert_eq!(codes(&diags), ["RS071"]);
    let d = find(&diags, "RS071");
    assert!(
        d.message.contains("a.ray → b.ray → a.ray → b.ray → a.ray"),
        "{}",
        d.message
    );
    assert!(d
        .notes
        .iter()
        .any(|n| n.message.starts_with("included from")));
    assert!(unit.text.len() < 100);
}

#[test]
fn repeated_self_include_is_linear() {
    // n lines of `#include "main.ray"` in main.ray: once the cycle is found,
    // every later include of the file is refused at once, so the work and
    // the errors grow with n, not n² (n = 2000 used to give 4,000,000
    // errors and take 42 s).
    let n = 3000;
    let text = "#include \"main.ray\"\n".repeat(n);
    let (unit, diags) = run(&[("main.ray", text.as_str())]);
    let cycles = diags.error_count();
    assert!(cycles <= 2 * n, "{cycles} cycle errors for {n} includes");
    assert!(cycles >= n, "{cycles} cycle errors for {n} includes");
    assert!(unit.text.len() < 100 * n);
}

#[test]
fn include_depth_limit() {
    // Each file includes the next one: no cycle, just too deep.
    let mut files = Vec::new();
    for i in 0..250 {
        files.push((
            format!("f{i}.ray"),
            format!("#include \"f{}.ray\"\n", i + 1),
        ));
    }
    let files: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(p, t)| (p.as_str(), t.as_bytes()))
        .collect();
    let (_, diags) = run_with(&files, &PreprocessOptions::default());
    assert_eq!(codes(&diags), ["RS072"]);
}

#[test]
fn include_in_macro_arguments_is_refused() {
    let (_, diags) = run(&[
        ("main.ray", "#define F(x) x\nF(1\n#include \"x.ray\"\n)\n"),
        ("x.ray", "X\n"),
    ]);
    assert_eq!(codes(&diags), ["RS076"]);
}

// ---- the corpus idioms, from the real files

#[test]
fn corpus_planet() {
    let (unit, diags) = corpus_unit("planet.ray", &PreprocessOptions::default());
    assert!(diags.as_slice().is_empty());
    let text = &unit.text;
    assert!(
        text.contains("\t\t\t2.\t/* lambda */\n\t\t\t6\t\t/* octaves */\n"),
        "{text}"
    );
    assert!(
        text.ends_with("planet.map \t/* mapname */\n\t\tscale 0.7 0.7 0.7\n"),
        "{text}"
    );
    assert!(!text.contains('#'));
    let name = corpus("planet.ray").display().to_string();
    // `2.` comes from LACUNARITY: reported at the call, spelled in the #define.
    let r = unit.map.resolve(span_of(&unit, "2.", 0)).unwrap();
    assert_eq!(position_of(&unit, r.span), format!("{name}:19:4"));
    assert_eq!(
        position_of(&unit, r.spelling.unwrap()),
        format!("{name}:7:20")
    );
    let e = unit.map.expansion(r.expansions[0]);
    assert_eq!(&*e.macro_name, "LACUNARITY");
    assert_eq!(
        position_of(&unit, e.definition.unwrap()),
        format!("{name}:7:9")
    );
    // `scale` from EXPAND's body, the second `0.7` from its argument.
    let r = unit.map.resolve(span_of(&unit, "scale 0.7", 0)).unwrap();
    assert_eq!(position_of(&unit, r.span), format!("{name}:23:3"));
    assert_eq!(
        position_of(&unit, r.spelling.unwrap()),
        format!("{name}:5:19")
    );
    assert_eq!((r.span.end - r.span.start) as usize, "EXPAND(0.7)".len());
    let r = unit.map.resolve(span_of(&unit, "0.7", 1)).unwrap();
    assert_eq!(
        position_of(&unit, r.spelling.unwrap()),
        format!("{name}:23:10")
    );
    // Plain text maps to itself.
    assert_eq!(where_is(&unit, "planet.map", 0), format!("{name}:22:4"));
}

#[test]
fn corpus_ashtray_with_include() {
    let (unit, diags) = corpus_unit("ashtray.ray", &PreprocessOptions::default());
    assert!(diags.as_slice().is_empty());
    assert!(unit
        .text
        .contains("\ttexture image /usr/u/utah/img/mandrill.rle map planar\n"));
    let def = corpus("ashtray.def.ray").display().to_string();
    let main = corpus("ashtray.ray").display().to_string();
    assert_eq!(
        where_is(&unit, "name indent_proto", 0),
        format!("{def}:7:1")
    );
    assert_eq!(where_is(&unit, "object rests", 0), format!("{def}:30:2"));
    assert_eq!(where_is(&unit, "surface white", 0), format!("{main}:14:1"));
    let r = unit
        .map
        .resolve(span_of(&unit, "/usr/u/utah/img/mandrill.rle", 0))
        .unwrap();
    assert_eq!(position_of(&unit, r.span), format!("{main}:17:16"));
    assert_eq!(
        position_of(&unit, r.spelling.unwrap()),
        format!("{main}:7:19")
    );
    let inc = unit
        .map
        .files
        .iter()
        .find(|f| f.name.as_ref() == def)
        .unwrap();
    assert_eq!(
        position_of(&unit, inc.included_from.unwrap()),
        format!("{main}:12:10")
    );

    // `rayshade … -P -DIMAGEFILE=x.mtv` overrides the default.
    let mut options = PreprocessOptions::default();
    assert!(options.apply_cpp_args("-DIMAGEFILE=x.mtv").is_empty());
    let (unit, diags) = corpus_unit("ashtray.ray", &options);
    assert!(diags.as_slice().is_empty());
    assert!(unit.text.contains("texture image x.mtv map planar"));
    let r = unit.map.resolve(span_of(&unit, "x.mtv", 0)).unwrap();
    assert_eq!(position_of(&unit, r.span), format!("{main}:17:16"));
    assert_eq!(unit.map.expansion(r.expansions[0]).definition, None);
    assert_eq!(
        &*unit.map.file(r.spelling.unwrap().file).name,
        "<command line>"
    );
}

#[test]
fn corpus_glass_and_stripe() {
    let (unit, diags) = corpus_unit("glass.ray", &PreprocessOptions::default());
    assert!(diags.as_slice().is_empty());
    let def = corpus("glass.def.ray").display().to_string();
    let main = corpus("glass.ray").display().to_string();
    assert!(unit.text.contains("name glass\nunion\n\ttorus 0.95"));
    assert_eq!(where_is(&unit, "torus", 0), format!("{def}:7:2"));
    assert_eq!(where_is(&unit, "surface glass", 0), format!("{main}:7:1"));

    let (unit, diags) = corpus_unit("stripe.ray", &PreprocessOptions::default());
    assert!(diags.as_slice().is_empty());
    assert!(unit.text.contains("\ttexture image\t\t/* and smack on 25 copies of the image */\n\t\t/usr/u/utah/img/mandrill.rle\n\t\ttextsurf white"));
    let main = corpus("stripe.ray").display().to_string();
    assert_eq!(
        where_is(&unit, "/usr/u/utah/img/mandrill.rle", 0),
        format!("{main}:22:3")
    );
    assert_eq!(where_is(&unit, "screen 500 160", 0), format!("{main}:25:1"));
}

#[test]
fn all_corpus_scenes_preprocess_cleanly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    for sub in ["rayshade4-examples", "spd"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "ray") {
                let mut diags = Diagnostics::new();
                let unit =
                    preprocess(&p, &FsLoader, &PreprocessOptions::default(), &mut diags).unwrap();
                check_map(&unit);
                assert!(
                    diags.as_slice().is_empty(),
                    "{}: {:?}",
                    p.display(),
                    codes(&diags)
                );
                assert!(
                    !unit.text.lines().any(|l| l.trim_start().starts_with('#')),
                    "{}",
                    p.display()
                );
            }
        }
    }
}

// ---- the source map for diagnostics

#[test]
fn error_inside_macro_reports_call_site_and_definition() {
    let (unit, _) = run(&[
        ("main.ray", "#include \"defs.ray\"\nsphere\n  BAD 1\n"),
        ("defs.ray", "#define BAD oops\n"),
    ]);
    let r = unit.map.resolve(span_of(&unit, "oops", 0)).unwrap();
    assert_eq!(position_of(&unit, r.span), "main.ray:3:3");
    assert_eq!(position_of(&unit, r.spelling.unwrap()), "defs.ray:1:13");
    let e = unit.map.expansion(r.expansions[0]);
    assert_eq!(position_of(&unit, e.definition.unwrap()), "defs.ray:1:9");
    // Through the Locator the diagnostics use.
    let d = crate::diagnostic::Locator::new(&unit.map).label(
        Diagnostic::new(crate::diagnostic::codes::UNKNOWN_KEYWORD, "x"),
        span_of(&unit, "oops", 0),
        None,
    );
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:3:3");
    assert!(d.notes[0].message.contains("BAD"));
}

#[test]
fn nested_expansion_chain() {
    let (unit, _) = pp("#define INNER q\n#define OUTER(x) x INNER\nOUTER(p)\n");
    assert_eq!(&*unit.text, "\n\np q\n");
    let r = unit.map.resolve(span_of(&unit, "q", 0)).unwrap();
    let names: Vec<&str> = r
        .expansions
        .iter()
        .map(|&e| &*unit.map.expansion(e).macro_name)
        .collect();
    assert_eq!(names, ["INNER", "OUTER"]);
    assert_eq!(position_of(&unit, r.span), "main.ray:3:1");
    assert_eq!((r.span.end - r.span.start) as usize, "OUTER(p)".len());
    let r = unit.map.resolve(span_of(&unit, "p", 0)).unwrap();
    assert_eq!(position_of(&unit, r.spelling.unwrap()), "main.ray:3:7");
}

#[test]
fn diagnostics_in_included_files_say_where_from() {
    let (unit, diags) = run(&[
        ("main.ray", "#include \"x.ray\"\n"),
        ("x.ray", "#if 1\n#error no\n"),
    ]);
    assert_eq!(codes(&diags), ["RS079", "RS074"]);
    let d = &diags.as_slice()[0];
    assert_eq!(position_of(&unit, d.primary().unwrap()), "x.ray:2:2");
    assert_eq!(d.notes[0].message, "included from main.ray");
    assert_eq!(
        position_of(&unit, d.notes[0].span.unwrap()),
        "main.ray:1:10"
    );
}

// ---- command line

#[test]
fn cpp_argument_strings() {
    let mut o = PreprocessOptions::default();
    let rest = o.apply_cpp_args(
        "-DIMAGEFILE=x.mtv -D A -UB -U C -Iinc -I 'my dir' \"-DQ=a b\" -E -traditional -D",
    );
    assert_eq!(rest, ["-E", "-traditional", "-D"]);
    assert_eq!(
        o.macros,
        [
            MacroOption::Define {
                name: "IMAGEFILE".into(),
                value: Some("x.mtv".into())
            },
            MacroOption::Define {
                name: "A".into(),
                value: None
            },
            MacroOption::Undefine("B".into()),
            MacroOption::Undefine("C".into()),
            MacroOption::Define {
                name: "Q".into(),
                value: Some("a b".into())
            },
        ]
    );
    assert_eq!(
        o.include_dirs,
        [PathBuf::from("inc"), PathBuf::from("my dir")]
    );
}

#[test]
fn command_line_macros() {
    let options = PreprocessOptions {
        macros: vec![
            MacroOption::parse_define("ONE"),
            MacroOption::parse_define("R=0.5"),
            MacroOption::parse_define("GONE=1"),
            MacroOption::Undefine("GONE".into()),
            MacroOption::parse_define("F(x)=[x]"),
            MacroOption::parse_define("1bad=2"),
            MacroOption::Undefine("x y".into()),
        ],
        ..PreprocessOptions::default()
    };
    let (unit, diags) = run_with(
        &[("main.ray", b"ONE R GONE F(2)\n#if ONE\nyes\n#endif\n")],
        &options,
    );
    assert_eq!(&*unit.text, "1 0.5 GONE [2]\n\nyes\n\n");
    assert_eq!(codes(&diags), ["RS082", "RS082"]);
    let d = &diags.as_slice()[0];
    assert_eq!(
        &*unit.map.file(d.primary().unwrap().file).name,
        "<command line>"
    );
    let r = unit.map.resolve(span_of(&unit, "0.5", 0)).unwrap();
    assert_eq!(position_of(&unit, r.span), "main.ray:1:5");
    assert_eq!(unit.map.expansion(r.expansions[0]).definition, None);
    // The command line wins over a file's `#ifndef` default.
    let options = PreprocessOptions {
        macros: vec![MacroOption::parse_define("IMG=mine.rle")],
        ..PreprocessOptions::default()
    };
    let (unit, diags) = run_with(
        &[(
            "s.ray",
            b"#ifndef IMG\n#define IMG default.rle\n#endif\nimage IMG\n",
        )],
        &options,
    );
    assert!(diags.as_slice().is_empty());
    assert!(unit.text.contains("image mine.rle"));
}

// ---- -u mode

fn raw_options() -> PreprocessOptions {
    PreprocessOptions {
        enabled: false,
        ..PreprocessOptions::default()
    }
}

#[test]
fn no_cpp_line_markers() {
    let text = b"# 1 \"scene.ray\"\nsphere\n# 40 \"inc.ray\" 1\nbox\n#line 7\ncone\n#   \nplane\n";
    let (unit, diags) = run_with(&[("pre.ray", text)], &raw_options());
    assert!(diags.as_slice().is_empty(), "{:?}", codes(&diags));
    assert_eq!(&*unit.text, "\nsphere\n\nbox\n\ncone\n\nplane\n");
    assert_eq!(where_is(&unit, "sphere", 0), "scene.ray:1:1");
    assert_eq!(where_is(&unit, "box", 0), "inc.ray:40:1");
    assert_eq!(where_is(&unit, "cone", 0), "inc.ray:7:1");
    assert_eq!(where_is(&unit, "plane", 0), "inc.ray:9:1");
    let (unit, _) = run_with(&[("pre.ray", b"# 3 \"\"\nx\n")], &raw_options());
    assert_eq!(where_is(&unit, "x", 0), "stdin:3:1");
}

#[test]
fn no_cpp_directives_are_errors() {
    let text =
        b"#define X 1\nX\n #define indented\n/*\n#define in comment\n*/\na // b\n#include \"x\"\n";
    let (unit, diags) = run_with(&[("s.ray", text)], &raw_options());
    assert_eq!(codes(&diags), ["RS009", "RS009"]);
    let d = &diags.as_slice()[0];
    assert_eq!(position_of(&unit, d.primary().unwrap()), "s.ray:1:1");
    assert!(d.notes[0].message.contains("unknown '#' control"));
    assert!(d.help.as_deref().unwrap().contains("-u"));
    assert_eq!(
        &*unit.text,
        "\nX\n #define indented\n/*\n#define in comment\n*/\na // b\n\n"
    );
    // No markers: the text is the file's own.
    let (unit, _) = run_with(&[("s.ray", b"a # b\n")], &raw_options());
    assert!(SharedText::ptr_eq(&unit.text, &unit.map.files[0].text));
}

// ---- input problems

/// The output text of each rejected range (`SourceMap::rejected`), and
/// where it starts.
fn rejected(unit: &SourceUnit) -> Vec<(u32, &str)> {
    unit.map
        .rejected
        .iter()
        .map(|r| (r.start, unit.text_of(*r)))
        .collect()
}

#[test]
fn rejected_text_is_marked_for_the_parser() {
    // A call with the wrong arguments keeps its name in the text, marked
    // (the `#define` line stays as an empty line).
    let (unit, diags) = pp("#define B(x, y) x y\nB(1) 2\nB(1, 2, 3)\n");
    assert_eq!(codes(&diags), ["RS077", "RS077"]);
    assert_eq!(&*unit.text, "\nB 2\nB\n");
    assert_eq!(rejected(&unit), [(1, "B"), (5, "B")]);
    // Also inside another macro's expansion.
    let (unit, diags) = pp("#define B(x, y) x y\n#define S a B(1)\nS\n");
    assert_eq!(codes(&diags), ["RS077"]);
    assert_eq!(&*unit.text, "\n\na B\n");
    assert_eq!(rejected(&unit), [(4, "B")]);
    // Arguments never closed: the call is rejected too.
    let (unit, diags) = pp("#define F(a) a\nx F(\n");
    assert_eq!(codes(&diags), ["RS077"]);
    assert_eq!(
        rejected(&unit).iter().map(|r| r.1).collect::<Vec<_>>(),
        ["F"]
    );
    // A comment never closed: an empty range where the file's text stops.
    let (unit, _) = pp("a\n/* x\nb\n");
    assert_eq!(rejected(&unit), [(2, "")]);
    assert_eq!(&*unit.text, "a\n");
    // An expansion stopped at a limit: an empty range where it was.
    let mut text = String::from("#define M0 x x\n");
    for i in 1..30 {
        text.push_str(&format!("#define M{i} M{} M{}\n", i - 1, i - 1));
    }
    text.push_str("a M29 b\n");
    let (unit, diags) = pp(&text);
    assert_eq!(codes(&diags), ["RS073"]);
    let marks = rejected(&unit);
    assert_eq!(marks.len(), 1);
    let (before, after) = unit.text.split_at(marks[0].0 as usize);
    assert_eq!((before.trim(), after.trim(), marks[0].1), ("a", "b", ""));
    // A call that works, and a function-like name without arguments, are
    // not rejected.
    let (unit, diags) = pp("#define F(a) a\nF(1) F\n");
    assert!(diags.as_slice().is_empty() && unit.map.rejected.is_empty());
}

#[test]
fn unterminated_comment() {
    let (unit, diags) = pp("sphere 1 0 0 0\n/* never closed\nbox\n");
    assert_eq!(codes(&diags), ["RS001"]);
    assert_eq!(&*unit.text, "sphere 1 0 0 0\n");
    let d = find(&diags, "RS001");
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:2:1");
    assert!(d.help.as_deref().unwrap().contains("*/"));
    let (_, diags) = pp("#define X 1 /* open\nX\n");
    assert_eq!(codes(&diags), ["RS001"]);
    let (unit, diags) = run(&[
        ("main.ray", "#include \"i.ray\"\nafter\n"),
        ("i.ray", "a /* x\n"),
    ]);
    assert_eq!(codes(&diags), ["RS001"]);
    assert!(unit.text.contains("after"));
}

#[test]
fn binary_and_latin1_input() {
    let (unit, diags) = run_with(
        &[("img.ray", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR")],
        &PreprocessOptions::default(),
    );
    assert_eq!(codes(&diags), ["RS007"]);
    assert_eq!(diags.as_slice()[0].severity, Severity::Error);
    assert_eq!(&*unit.text, "");
    let (unit, diags) = run_with(
        &[("l.ray", b"/* caf\xe9 */ sphere 1 0 0 0\n")],
        &PreprocessOptions::default(),
    );
    assert_eq!(codes(&diags), ["RS008"]);
    assert_eq!(&*unit.text, "/* café */ sphere 1 0 0 0\n");
    assert_eq!(where_is(&unit, "sphere", 0), "l.ray:1:12");
    // An included binary file.
    let (_, diags) = run_with(
        &[("m.ray", b"#include \"b.ray\"\n"), ("b.ray", b"\0\0\0")],
        &PreprocessOptions::default(),
    );
    assert_eq!(codes(&diags), ["RS007"]);
    assert_eq!(
        diags.as_slice()[0].notes.last().unwrap().message,
        "included from m.ray"
    );
    // A byte order mark is skipped.
    assert_eq!(out("\u{feff}#define X 1\nX\n"), "\n1\n");
}

#[test]
fn unreadable_main_file_is_an_error() {
    let mut diags = Diagnostics::new();
    let r = preprocess(
        Path::new("missing.ray"),
        &MemoryLoader::new(),
        &PreprocessOptions::default(),
        &mut diags,
    );
    assert!(r.is_err());
}

// ---- limits

#[test]
fn exponential_object_macros_stop_with_rs073() {
    let mut text = String::new();
    for i in 0..30 {
        text.push_str(&format!("#define A{i} A{} A{}\n", i + 1, i + 1));
    }
    text.push_str("sphere A0 end\n");
    let (unit, diags) = pp(&text);
    assert_eq!(codes(&diags), ["RS073"]);
    assert!(unit.text.len() < 1 << 20);
    assert!(unit.text.contains("sphere  end"));
    let d = find(&diags, "RS073");
    assert_eq!(position_of(&unit, d.primary().unwrap()), "main.ray:31:8");
}

#[test]
fn exponential_arguments_stop_with_rs073() {
    let mut call = String::from("x");
    for _ in 0..30 {
        call = format!("F({call})");
    }
    let (_, diags) = pp(&format!("#define F(x) x x\n{call}\n"));
    assert_eq!(codes(&diags), ["RS073"]);
    // Deep nesting of calls in arguments: a limit, not a stack overflow.
    let depth = 5000;
    let call = format!("{}x{}", "F(".repeat(depth), ")".repeat(depth));
    let (_, diags) = pp(&format!("#define F(x) x\n{call}\n"));
    assert_eq!(codes(&diags), ["RS073"]);
}

#[test]
fn many_expansions_are_fine() {
    let mut text = String::from("#define S sphere\n#define P(x) x 0 0 0\n");
    for _ in 0..10_000 {
        text.push_str("S P(1)\n");
    }
    let (unit, diags) = pp(&text);
    assert!(diags.as_slice().is_empty());
    assert_eq!(unit.text.matches("sphere 1 0 0 0\n").count(), 10_000);
}

#[test]
fn deep_condition_nesting_is_limited() {
    let (_, diags) = pp(&format!(
        "#if {}1{}\n#endif\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    ));
    assert_eq!(codes(&diags), ["RS078"]);
    let (_, diags) = pp(&format!("#if {}1\n#endif\n", "-".repeat(100_000)));
    assert_eq!(codes(&diags), ["RS078"]);
}

#[test]
fn memory_loader_normalizes_paths() {
    let l = MemoryLoader::new().with("./a/b.ray", "x");
    assert!(l.load(Path::new("a/./b.ray")).is_ok());
    assert!(l.load(Path::new("a/c/../b.ray")).is_ok());
    assert!(l.load(Path::new("b.ray")).is_err());
}

#[test]
fn file_ids_are_stable() {
    let (unit, _) = run(&[("m.ray", "#include \"i.ray\"\n"), ("i.ray", "x\n")]);
    assert_eq!(unit.map.files[0].name.as_ref(), "m.ray");
    assert_eq!(
        unit.map
            .segments
            .iter()
            .filter(|s| s.file == FileId(1))
            .count(),
        1
    );
}

// ---- property tests

mod props {
    use super::*;
    use proptest::prelude::*;

    fn soup() -> impl Strategy<Value = String> {
        let piece = prop_oneof![
            Just("#define A B B\n".to_string()),
            Just("#define B(x) x ## x #x\n".to_string()),
            Just("#define C(...) __VA_ARGS__ , ## __VA_ARGS__\n".to_string()),
            Just("#if A\n".to_string()),
            Just("#ifdef B\n".to_string()),
            Just("#elif 1/0\n".to_string()),
            Just("#else\n".to_string()),
            Just("#endif\n".to_string()),
            Just("#include \"main.ray\"\n".to_string()),
            Just("#include \"other.ray\"\n".to_string()),
            Just("#line 3 \"x\"\n".to_string()),
            Just("#undef A\n".to_string()),
            Just("# 7\n".to_string()),
            Just("\\\n".to_string()),
            Just("/*".to_string()),
            Just("*/".to_string()),
            Just("//".to_string()),
            Just("'".to_string()),
            Just("\"".to_string()),
            Just("A".to_string()),
            Just("B(".to_string()),
            Just("C(1,".to_string()),
            Just(")".to_string()),
            Just(" ".to_string()),
            Just("\n".to_string()),
            Just("__LINE__".to_string()),
            Just("sphere 1.5e-3 0 0 0".to_string()),
            "[a-z#()/*.\\-+ \n]{1,6}",
        ];
        proptest::collection::vec(piece, 0..40).prop_map(|v| v.concat())
    }

    fn check(bytes: &[u8], enabled: bool) {
        let options = PreprocessOptions {
            enabled,
            ..PreprocessOptions::default()
        };
        let files: &[(&str, &[u8])] = &[
            ("main.ray", bytes),
            ("other.ray", b"#define A 1\nA other\n"),
        ];
        let (unit, _) = run_with(files, &options);
        // Every output span resolves to some file span.
        let len = unit.text.len() as u32;
        for at in [0, len / 3, len / 2, len] {
            let r = unit.map.resolve(Span::new(at, len)).expect("resolves");
            let f = unit.map.file(r.span.file);
            assert!(r.span.start as usize <= f.text.len());
            let _ = unit.map.position(r.span);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_break_it(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            check(&bytes, true);
            check(&bytes, false);
        }

        #[test]
        fn directive_soup_never_breaks_it(text in soup()) {
            check(text.as_bytes(), true);
            check(text.as_bytes(), false);
        }
    }
}

// ---- differential check against the system's GNU cpp

/// Compares the output with `cpp -P` on random macro programs. Skipped,
/// with a line on stderr, when no `cpp` is installed, except under CI
/// (`CI` set), where that fails. Both outputs are compared with comments replaced by a space
/// and white space runs collapsed, so a missing or extra space between two
/// tokens still shows.
mod differential {
    use super::*;
    use std::process::Command;

    /// Whether this runs under CI (`CI` set to anything but `0`/`false`,
    /// as CI services and .ci/run's caller set it).
    fn in_ci() -> bool {
        std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
    }

    /// A small deterministic generator (xorshift64*).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
        fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
            items[self.below(items.len())]
        }
    }

    const OBJECTS: &[&str] = &["A", "B", "C", "D"];
    const FUNCTIONS: &[(&str, &str)] = &[("F", "x"), ("G", "x, y"), ("H", "x, ..."), ("J", "")];
    const PLAIN: &[&str] = &[
        "a",
        "b",
        "map",
        "x",
        "y",
        "1",
        "2.5",
        "1e5",
        "0x1f",
        ".5",
        "+",
        "-",
        "*",
        "/",
        ".",
        ",",
        "<",
        ">",
        "=",
        "!",
        "&",
        "|",
        "%",
        "\"s\"",
        "'c'",
        "planet.map",
        "my-surf",
        "../d/f.hf",
    ];

    fn body_token(r: &mut Rng, params: &[&str], variadic: bool) -> String {
        match r.below(10) {
            0..=2 if !params.is_empty() => r.pick(params).to_string(),
            3 if !params.is_empty() => format!("#{}", r.pick(params)),
            4 if variadic => "__VA_ARGS__".to_string(),
            5 => r.pick(OBJECTS).to_string(),
            6 => {
                let (f, _) = FUNCTIONS[r.below(FUNCTIONS.len())];
                f.to_string()
            }
            _ => r.pick(PLAIN).to_string(),
        }
    }

    fn sep(r: &mut Rng) -> &'static str {
        match r.below(6) {
            0 | 1 => "",
            2 => "\n",
            3 => "/**/",
            _ => " ",
        }
    }

    fn body(r: &mut Rng, params: &[&str], variadic: bool) -> String {
        let mut s = String::new();
        let n = r.below(6);
        for k in 0..n {
            let t = body_token(r, params, variadic);
            if k > 0 {
                if k + 1 < n && r.below(6) == 0 {
                    s.push_str(" ## ");
                } else {
                    s.push_str(if r.below(2) == 0 { " " } else { "" });
                }
            }
            s.push_str(&t);
        }
        s
    }

    fn call(r: &mut Rng, depth: usize) -> String {
        let (f, params) = FUNCTIONS[r.below(FUNCTIONS.len())];
        let nargs = match params {
            "" => 0,
            "x" => 1,
            "x, y" => 2,
            _ => 1 + r.below(3),
        };
        let mut s = format!("{f}{}(", if r.below(4) == 0 { " " } else { "" });
        for i in 0..nargs {
            if i > 0 {
                s.push(',');
            }
            for _ in 0..r.below(3) {
                s.push_str(sep(r));
                if depth < 3 && r.below(4) == 0 {
                    s.push_str(&call(r, depth + 1));
                } else if r.below(5) == 0 {
                    s.push_str(&format!("({})", r.pick(PLAIN)));
                } else {
                    let pool = if r.below(3) == 0 { OBJECTS } else { PLAIN };
                    s.push_str(r.pick(pool));
                }
            }
        }
        s.push(')');
        s
    }

    fn expr(r: &mut Rng, depth: usize) -> String {
        const ATOMS: &[&str] = &[
            "0",
            "1",
            "2",
            "-1",
            "0x10",
            "010",
            "'a'",
            "N1",
            "N2",
            "A",
            "B",
            "UNDEFINED",
            "defined A",
            "defined(N1)",
            "defined UNDEFINED",
            "10u",
            "__LINE__",
        ];
        const BINARY: &[&str] = &[
            "+", "-", "*", "/", "%", "<<", ">>", "<", ">", "<=", ">=", "==", "!=", "&", "^", "|",
            "&&", "||", ",",
        ];
        if depth > 3 || r.below(3) == 0 {
            return r.pick(ATOMS).to_string();
        }
        match r.below(5) {
            0 => format!("{}{}", r.pick(&["!", "-", "~", "+"]), expr(r, depth + 1)),
            1 => format!("({})", expr(r, depth + 1)),
            2 => format!(
                "{} ? {} : {}",
                expr(r, depth + 1),
                expr(r, depth + 1),
                expr(r, depth + 1)
            ),
            _ => format!(
                "{} {} {}",
                expr(r, depth + 1),
                r.pick(BINARY),
                expr(r, depth + 1)
            ),
        }
    }

    fn conditional(r: &mut Rng, n: usize) -> String {
        let mut s = String::new();
        match r.below(3) {
            0 => s.push_str(&format!("#if {}\n", expr(r, 0))),
            1 => s.push_str(&format!(
                "#ifdef {}\n",
                r.pick(&["A", "N1", "UNDEFINED", "F"])
            )),
            _ => s.push_str(&format!("#ifndef {}\n", r.pick(&["B", "N2", "UNDEFINED"]))),
        }
        s.push_str(&format!("branch{n}a\n"));
        for k in 0..r.below(3) {
            s.push_str(&format!("#elif {}\nbranch{n}e{k}\n", expr(r, 0)));
        }
        if r.below(2) == 0 {
            s.push_str(&format!("#else\nbranch{n}z\n"));
        }
        s.push_str("#endif\n");
        s
    }

    fn program(r: &mut Rng) -> String {
        let mut s = String::from("#define N1 3\n#define N2 (N1 + 1)\n");
        for name in OBJECTS {
            if r.below(4) != 0 {
                s.push_str(&format!("#define {name} {}\n", body(r, &[], false)));
            }
        }
        for (f, params) in FUNCTIONS {
            let names: Vec<&str> = params
                .split(", ")
                .filter(|p| !p.is_empty() && *p != "...")
                .collect();
            let variadic = params.ends_with("...");
            s.push_str(&format!(
                "#define {f}({params}) {}\n",
                body(r, &names, variadic)
            ));
        }
        for line in 0..4 {
            if r.below(3) == 0 {
                s.push_str(&conditional(r, line));
            }
            for _ in 0..r.below(8) {
                s.push_str(sep(r));
                match r.below(5) {
                    0 => s.push_str(&call(r, 0)),
                    1 => s.push_str(r.pick(OBJECTS)),
                    _ => s.push_str(r.pick(PLAIN)),
                }
            }
            s.push('\n');
        }
        s
    }

    /// Comments to a space, white space runs to one space.
    fn normalize(text: &str) -> String {
        let b = text.as_bytes();
        let mut out = String::new();
        let mut i = 0;
        while i < b.len() {
            match b[i] {
                b'"' | b'\'' => {
                    let (end, _) = super::super::lex::literal_end(b, i);
                    out.push_str(&text[i..end]);
                    i = end;
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    let end = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
                    out.push(' ');
                    i = end;
                }
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    i = text[i..].find('\n').map_or(b.len(), |k| i + k);
                    out.push(' ');
                }
                c => {
                    out.push(c as char);
                    i += 1;
                }
            }
        }
        out.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    /// `cpp -P` output, or its messages when it complains.
    fn system_cpp(text: &str) -> Option<Result<String, String>> {
        let dir = std::env::temp_dir().join(format!("rayshade-pp-diff-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok()?;
        let path = dir.join("t.c");
        std::fs::write(&path, text).ok()?;
        let out = Command::new("cpp").arg("-P").arg(&path).output().ok()?;
        if !out.status.success() || !out.stderr.is_empty() {
            return Some(Err(String::from_utf8_lossy(&out.stderr).into_owned()));
        }
        String::from_utf8(out.stdout).ok().map(Ok)
    }

    /// Compares with GNU `cpp -P` (installed with build-essential, which CI
    /// has) on random programs; `PP_DIFF_CASES` raises the count.
    #[test]
    fn differential_against_gnu_cpp() {
        if Command::new("cpp").arg("--version").output().is_err() {
            // CI installs cpp (build-essential): there a missing one is a
            // broken set-up, not a reason to pass.
            assert!(
                !in_ci(),
                "no `cpp` on PATH under CI: install build-essential (.ci/run does)"
            );
            // Written to stderr itself, not through `eprintln!`, which the
            // test harness captures and hides for a passing test.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED differential_against_gnu_cpp: no `cpp` on PATH (CI fails here)"
            );
            return;
        }
        let cases: usize = std::env::var("PP_DIFF_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(150);
        let mut r = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut compared, mut failures) = (0, Vec::new());
        for _ in 0..cases {
            let text = program(&mut r);
            let Some(expected) = system_cpp(&text) else {
                continue;
            };
            let (unit, diags) = pp(&text);
            let expected = match expected {
                Ok(e) => e,
                Err(messages) => {
                    // cpp complained: we must say something too.
                    if diags.as_slice().is_empty() {
                        failures.push(format!("cpp says {messages}\nwe say nothing:\n{text}"));
                    }
                    continue;
                }
            };
            if diags.has_errors() {
                failures.push(format!(
                    "errors {:?} where cpp had none:\n{text}",
                    codes(&diags)
                ));
                continue;
            }
            compared += 1;
            let (a, b) = (normalize(&unit.text), normalize(&expected));
            if a != b {
                failures.push(format!("input:\n{text}\nours: {a}\ncpp:  {b}\n"));
            }
        }
        eprintln!("compared {compared} programs, {} differ", failures.len());
        // Not vacuous: most random programs are ones cpp accepts.
        assert!(
            compared >= cases / 4,
            "only {compared} of {cases} programs compared: is `cpp -P` working?"
        );
        for f in &failures {
            eprintln!("  {}", f.lines().next().unwrap_or(""));
        }
        assert!(
            failures.is_empty(),
            "{}",
            failures[..failures.len().min(5)].join("\n-----\n")
        );
    }
}

// ---- through the whole front end

#[test]
fn front_end_errors_point_into_includes_and_macros() {
    let loader = MemoryLoader::new()
        .with(
            "scene.ray",
            "#include \"objs.ray\"\n#define BAD sphere 1 0 0\nBAD\nsphere 1 0 0 0\n",
        )
        .with("objs.ray", "sphere 1 2 3 4\nbox 1 2 3 end\n");
    let loaded = crate::load::load_scene_with(
        Path::new("scene.ray"),
        &loader,
        &crate::load::LoadOptions::default(),
    )
    .expect("readable");
    let unit = &loaded.unit;
    let errors: Vec<_> = loaded
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .collect();
    assert!(
        errors.len() >= 2,
        "{:?}",
        errors.iter().map(|d| &d.message).collect::<Vec<_>>()
    );
    let places: Vec<String> = errors
        .iter()
        .filter_map(|d| d.primary())
        .map(|s| position_of(unit, s))
        .collect();
    // `box 1 2 3 end` is in the included file; `BAD` is the macro call.
    assert!(
        places.iter().any(|p| p.starts_with("objs.ray:2:")),
        "{places:?}"
    );
    assert!(places.iter().any(|p| p == "scene.ray:3:1"), "{places:?}");
    let from_macro = errors.iter().find(|d| {
        d.primary()
            .is_some_and(|s| position_of(unit, s) == "scene.ray:3:1")
    });
    let note = &from_macro.expect("the macro call's error").notes[0];
    assert!(note.message.contains("`BAD`"));
    assert_eq!(
        position_of(unit, note.span.expect("spelling")),
        "scene.ray:2:13"
    );
}
