//! The cpp-mode driver: the preprocessor's state ([`Pp`]), the main loop
//! over the stack of open files, the conditional stack, diagnostics with
//! "included from" and macro notes, command-line macros, and verbatim
//! output. The scanners are in `scan`, the directives in `directive`, the
//! expansion in `expand` and `print`.

use std::collections::{HashMap, HashSet};
use std::path::{Component, Path, PathBuf};

use super::decode::DecodeProblem;
use super::lex::{class, ident_end, Texts, Tok, IDENT};
use super::macros::{Builtin, Macro, MacroKind, MacroTable};
use super::output::Output;
use super::scan::Event;
use super::state::{Cond, Frame, Pp, Run};
use super::{FileLoader, MacroOption, PreprocessOptions};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use crate::limits::{
    EXPANDED_PER_BYTE, MAX_FILE_LEN, MAX_TOTAL_EXPANDED, MAX_UNIT_TEXT, MAX_UNIT_WORK,
    UNIT_WORK_PER_BYTE,
};
use crate::span::{FileId, FileSpan, Segment, SharedText, SourceFile, SourceMap, Span};

/// Lexically normalized path: `.` removed, `a/..` folded.
pub(super) fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

impl<'a> Pp<'a> {
    pub fn new(
        loader: &'a dyn FileLoader,
        options: &'a PreprocessOptions,
        diags: &'a mut Diagnostics,
        map: SourceMap,
        main: FileId,
    ) -> Pp<'a> {
        let texts = Texts::new(map.files.iter().map(|f| f.text.clone()).collect());
        let texts_main = texts.file(main).cloned().unwrap_or_else(|| "".into());
        Pp {
            loader,
            options,
            diags,
            map,
            texts,
            out: Output::new(texts_main),
            macros: MacroTable::default(),
            conds: Vec::new(),
            frames: Vec::new(),
            cache: HashMap::new(),
            once: HashSet::new(),
            cyclic: HashSet::new(),
            counter: 0,
            includes: 0,
            expanded_total: 0,
            unit_work: 0,
            source_bytes: 0,
            expansion_off: false,
            halted: false,
            ctx: Vec::new(),
            run: Run::default(),
            in_run: false,
            last_end: None,
            main,
            defining_cmdline: false,
            directive_pos: None,
        }
    }

    /// Preprocesses the main file; returns the output text and the map.
    pub fn run(mut self) -> (SharedText, SourceMap) {
        let main_text = self
            .texts
            .file(self.main)
            .cloned()
            .unwrap_or_else(|| "".into());
        self.define_builtins();
        self.apply_macro_options();
        let path = self.map.file(self.main).path.clone();
        self.push_frame(self.main, path);
        // A UTF-8 byte order mark is not text (GCC skips it).
        if main_text.starts_with('\u{feff}') {
            if let Some(f) = self.frames.last_mut() {
                f.pos = 3;
            }
        }
        self.main_loop();
        if self.map.segments.is_empty() {
            self.map.push_segment(Segment {
                out_start: 0,
                file: self.main,
                file_start: 0,
                file_len: 0,
                exact: true,
                expansion: None,
            });
        }
        self.map.output_len = self.out.len() as u32;
        (self.out.finish(), self.map)
    }

    fn main_loop(&mut self) {
        while !self.frames.is_empty() {
            if self.halted {
                self.frames.clear();
                break;
            }
            let event = if self.skipping() {
                self.scan_skipped()
            } else {
                self.scan_active()
            };
            match event {
                Event::Eof => self.end_frame(),
                Event::Directive(hash) => self.directive(hash),
                Event::Unterminated(at) => {
                    self.report_unterminated(at);
                    // The rest of the file is in the comment: what the
                    // parser finds missing there is this error's doing.
                    self.reject_output(self.out.len());
                    self.end_frame();
                }
            }
        }
    }

    pub fn add_file(&mut self, file: SourceFile) -> FileId {
        self.texts.files.push(file.text.clone());
        self.map.add_file(file)
    }

    pub fn push_frame(&mut self, file: FileId, path: PathBuf) {
        let text = self.texts.file(file).cloned().unwrap_or_else(|| "".into());
        self.source_bytes = self.source_bytes.saturating_add(text.len());
        self.frames.push(Frame {
            file,
            text,
            key: normalize(&path),
            path,
            pos: 0,
            at_bol: true,
            line_start: 0,
            comment_end: usize::MAX,
            cond_base: self.conds.len(),
            counted_pos: 0,
            counted_lines: 0,
        });
    }

    /// Closes the innermost file: its open conditionals are errors.
    fn end_frame(&mut self) {
        let Some(frame) = self.frames.pop() else {
            return;
        };
        let open: Vec<Cond> = self
            .conds
            .drain(frame.cond_base.min(self.conds.len())..)
            .collect();
        for c in open {
            let d = Diagnostic::new(
                codes::UNTERMINATED_CONDITIONAL,
                format!("unterminated `#{}`", c.directive),
            )
            .with_file_label(
                c.at,
                Some(format!("this `#{}` has no `#endif`", c.directive)),
            )
            .with_help(
                "add the missing `#endif` (a conditional must end in the file where it starts)",
            );
            self.report_in(d, c.at.file);
        }
    }

    pub fn skipping(&self) -> bool {
        self.conds.last().is_some_and(|c| c.skipping)
    }

    /// The innermost conditional, if it belongs to the current file.
    pub fn own_cond(&mut self) -> Option<&mut Cond> {
        let base = self.frames.last().map_or(0, |f| f.cond_base);
        if self.conds.len() > base {
            self.conds.last_mut()
        } else {
            None
        }
    }

    // ---- diagnostics

    pub fn report(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Once the error cap is reached, errors are only counted: a file full
    /// of bad lines must not spend its time building labels.
    fn counted_only(&mut self, d: &Diagnostic) -> bool {
        let full = d.severity == Severity::Error && self.diags.is_full();
        if full {
            self.diags.count_dropped(d.severity);
        }
        full
    }

    /// Reports a diagnostic located in `file`, adding "included from" notes.
    pub fn report_in(&mut self, d: Diagnostic, file: FileId) {
        if self.counted_only(&d) {
            return;
        }
        let d = self.include_notes(d, file);
        self.diags.push(d);
    }

    pub fn include_notes(&self, mut d: Diagnostic, file: FileId) -> Diagnostic {
        let mut f = file;
        for _ in 0..64 {
            let Some(from) = self
                .map
                .files
                .get(f.0 as usize)
                .and_then(|x| x.included_from)
            else {
                break;
            };
            let name = self
                .map
                .files
                .get(from.file.0 as usize)
                .map_or("?", |x| &x.name);
            d = d.with_note(format!("included from {name}"), Some(from));
            f = from.file;
        }
        d
    }

    /// Labels a token where the user can see it: itself when it is file
    /// text, otherwise the outermost call site of its expansion, with notes
    /// naming the macros it came through.
    pub fn label_tok(&self, mut d: Diagnostic, t: &Tok, label: Option<String>) -> Diagnostic {
        let chain = self.map.expansion_chain(t.expansion);
        let Some(&outer) = chain.last() else {
            let d = d.with_file_label(t.span(), label);
            return self.include_notes(d, t.file);
        };
        let call = self.map.expansion(outer).call_site;
        d = d.with_file_label(call, label);
        for (i, &id) in chain.iter().enumerate().take(8) {
            let e = self.map.expansion(id);
            let at = if i == 0 && t.exact() {
                Some(t.span())
            } else {
                e.definition
            };
            let message = match e.definition {
                Some(_) => format!("in expansion of macro `{}`, defined here", e.macro_name),
                None => format!(
                    "in expansion of macro `{}`, defined on the command line",
                    e.macro_name
                ),
            };
            d = d.with_note(message, at.or(e.definition));
        }
        self.include_notes(d, call.file)
    }

    pub fn report_tok(&mut self, d: Diagnostic, t: &Tok, label: Option<String>) {
        if self.counted_only(&d) {
            return;
        }
        let d = self.label_tok(d, t, label);
        self.diags.push(d);
    }

    fn report_unterminated(&mut self, at: usize) {
        let Some(f) = self.frames.last() else {
            return;
        };
        let span = FileSpan::new(f.file, at as u32, at as u32 + 2);
        let d = Diagnostic::new(codes::UNTERMINATED_COMMENT, "unterminated comment")
            .with_file_label(span, Some("this comment is never closed".into()))
            .with_help("close the comment with `*/`; the original rayshade hangs at the end of the file instead of reporting this");
        self.report_in(d, span.file);
    }

    /// 0-based physical line of `pos` in the innermost file.
    pub fn physical_line(&mut self, pos: usize) -> u32 {
        let Some(f) = self.frames.last_mut() else {
            return 0;
        };
        let b = f.text.as_bytes();
        let pos = pos.min(b.len());
        if pos >= f.counted_pos {
            let n = memchr::memchr_iter(b'\n', &b[f.counted_pos..pos]).count() as u32;
            f.counted_lines += n;
            f.counted_pos = pos;
            f.counted_lines
        } else {
            self.map.file(f.file).physical_line(pos as u32)
        }
    }

    // ---- macros from the command line and builtins

    fn define_builtins(&mut self) {
        let builtins = [
            ("__FILE__", Builtin::File),
            ("__LINE__", Builtin::Line),
            ("__COUNTER__", Builtin::Counter),
            ("__INCLUDE_LEVEL__", Builtin::IncludeLevel),
            ("__BASE_FILE__", Builtin::BaseFile),
        ];
        for (name, b) in builtins {
            self.macros.define(Macro {
                name: name.into(),
                kind: MacroKind::Builtin(b),
                body: Vec::new().into(),
                has_paste: false,
                definition: None,
                disabled: false,
                body_is_text: false,
                inert_at: 0,
            });
        }
    }

    /// Applies `--define`/`--undefine`/`-P -D…` in order. They are written
    /// as directives into a `<command line>` file (so diagnostics can point
    /// at them) and read by the directive code.
    fn apply_macro_options(&mut self) {
        if self.options.macros.is_empty() {
            return;
        }
        let mut text = String::new();
        let mut lines = Vec::new();
        for option in &self.options.macros {
            let start = text.len();
            let (name, valid) = match option {
                MacroOption::Define { name, value } => {
                    let value = value.as_deref().unwrap_or("1").replace(['\n', '\r'], " ");
                    text.push_str("#define ");
                    let name_at = text.len();
                    text.push_str(name);
                    text.push(' ');
                    text.push_str(&value);
                    (name_at..name_at + name.len(), valid_define_name(name))
                }
                MacroOption::Undefine(name) => {
                    text.push_str("#undef ");
                    let name_at = text.len();
                    text.push_str(name);
                    let ok = !name.is_empty() && name.len() == ident_prefix(name);
                    (name_at..name_at + name.len(), ok)
                }
            };
            text.push('\n');
            lines.push((start, name, valid));
        }
        let file = self.add_file(SourceFile::new(
            PathBuf::from("<command line>"),
            "<command line>".into(),
            text.into(),
        ));
        self.push_frame(file, PathBuf::from("<command line>"));
        self.defining_cmdline = true;
        for (start, name, valid) in lines {
            if valid {
                self.directive(start);
            } else {
                let span = FileSpan::new(file, name.start as u32, name.end as u32);
                let shown = self
                    .texts
                    .file(file)
                    .and_then(|t| t.get(name.clone()))
                    .unwrap_or("");
                self.report(
                    Diagnostic::new(
                        codes::INVALID_MACRO_OPTION,
                        format!("`{shown}` is not a valid macro name"),
                    )
                    .with_file_label(span, Some("a macro name must be an identifier".into()))
                    .with_help("write `--define NAME` or `--define NAME=VALUE` (or `-P -DNAME=VALUE`), where NAME is letters, digits and `_`, not starting with a digit"),
                );
            }
        }
        self.defining_cmdline = false;
        self.frames.pop();
    }

    // ---- output

    /// Copies `text[from..to]` of `file` to the output as an exact segment.
    /// Marks the output written since `from` (empty: the current point) as
    /// standing for input already reported as an error, for the parser
    /// (see [`SourceMap::rejected`]).
    pub fn reject_output(&mut self, from: usize) {
        let (start, end) = (from as u32, self.out.len() as u32);
        if self.map.rejected.last().is_some_and(|r| r.end > start) {
            return;
        }
        self.map.rejected.push(Span::new(start, end.max(start)));
    }

    pub fn emit_verbatim(&mut self, file: FileId, text: &str, from: usize, to: usize) {
        if to <= from {
            return;
        }
        let Some(s) = text.get(from..to) else {
            return;
        };
        if !self.room_for(s.len()) {
            return;
        }
        self.map.push_segment(Segment {
            out_start: self.out.len() as u32,
            file,
            file_start: from as u32,
            file_len: s.len() as u32,
            exact: true,
            expansion: None,
        });
        self.out.push_file_text(file == self.main, from, s);
    }

    /// The token steps the unit's macro expansions may take: linear in
    /// the bytes read, so no small file expands for long.
    pub fn work_budget(&self) -> usize {
        MAX_UNIT_WORK.saturating_add(UNIT_WORK_PER_BYTE.saturating_mul(self.source_bytes))
    }

    /// The text the unit's macro expansions may produce, linear in the
    /// bytes read.
    pub fn expansion_budget(&self) -> usize {
        MAX_TOTAL_EXPANDED.saturating_add(EXPANDED_PER_BYTE.saturating_mul(self.source_bytes))
    }

    pub fn room_for(&mut self, n: usize) -> bool {
        if self.out.len() + n <= MAX_UNIT_TEXT {
            return true;
        }
        if !self.halted {
            self.halted = true;
            let d = Diagnostic::new(
                codes::MACRO_EXPANSION_LIMIT,
                "the preprocessed text exceeds 2 GiB; preprocessing stopped",
            );
            self.report(d);
        }
        false
    }

    // ---- scanners

    // ---- top-level expansion
}

/// Length of the identifier at the start of `s`.
pub(super) fn ident_prefix(s: &str) -> usize {
    let b = s.as_bytes();
    match b.first() {
        Some(&c) if class(c) == IDENT => ident_end(b, 0),
        _ => 0,
    }
}

/// `NAME` or `NAME(params)` as `--define` accepts it.
fn valid_define_name(name: &str) -> bool {
    let n = ident_prefix(name);
    n > 0 && (n == name.len() || name[n..].starts_with('('))
}

/// The diagnostic for a file that is not plain UTF-8 text.
pub(super) fn decode_diagnostic(problem: DecodeProblem, file: FileId) -> Diagnostic {
    match problem {
        DecodeProblem::Latin1 { at } => Diagnostic::new(
            codes::NOT_UTF8,
            "the file is not valid UTF-8; it was read as Latin-1",
        )
        .with_file_label(
            // The byte is >= 0x80 (ASCII is valid UTF-8), so in the decoded
            // text it is a two-byte character: label all of it, not half.
            FileSpan::new(file, at as u32, at as u32 + 2),
            Some("first byte that is not UTF-8".into()),
        )
        .with_help("convert the file to UTF-8 (e.g. `iconv -f latin1 -t utf-8`)"),
        DecodeProblem::Binary { at } => {
            Diagnostic::new(codes::BINARY_INPUT, "the file is not text")
                .with_file_label(FileSpan::new(file, 0, 0), None)
                .with_note(format!("byte {at} is a NUL or control character"), None)
                .with_help(
                    "a scene file is plain text; is this an image, a compressed or an object file?",
                )
        }
        DecodeProblem::TooLarge { len } => Diagnostic::new(
            codes::IO_ERROR,
            format!("the file is too large ({len} bytes; the limit is {MAX_FILE_LEN})"),
        )
        .with_file_label(FileSpan::new(file, 0, 0), None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_paths() {
        assert_eq!(
            normalize(Path::new("a/./b/../c.ray")),
            PathBuf::from("a/c.ray")
        );
        assert_eq!(normalize(Path::new("../x")), PathBuf::from("../x"));
    }

    #[test]
    fn define_names() {
        assert!(valid_define_name("X"));
        assert!(valid_define_name("F(x)"));
        assert!(!valid_define_name("1X"));
        assert!(!valid_define_name("X-Y"));
        assert!(!valid_define_name(""));
    }
}
