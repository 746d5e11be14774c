//! Which rules run and how severe their findings are: the command line's
//! `--select`, `--ignore`, `--severity CODE=LEVEL`, and the `[lint]` table
//! of a `rayshade.toml` found by walking up from the linted file.
//!
//! A *selector* is `ALL`, a code or a code prefix (`RS1`, `RS10`, `RS101`),
//! or a rule name (`unclosed-csg-operand`). A code is on when some
//! `select`/`extend-select` selector matches it and no `ignore` selector
//! does. `preview` rules run only when selected by their own code or name,
//! or with `preview = true`. The front end's codes (`RS0xx`) are selected
//! the same way, except that its errors are always reported: a scene with a
//! syntax error cannot be linted meaningfully (ruff does the same).
//!
//! ```toml
//! [lint]
//! select = ["ALL"]            # the default
//! extend-select = ["RS9"]     # added to `select`
//! ignore = ["RS302", "keyword-like-name"]
//! preview = false
//! fail-on = "warning"         # error | warning | info | hint | never
//! max-warnings = 20
//! deep = false                # true: also run the --deep rules (Manifold)
//!
//! [lint.severity]
//! RS101 = "error"
//! unused-object = "info"
//! ```

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::{find_code, Rule, Status};
use crate::diagnostic::{codes, Code, Diagnostic, Diagnostics, Severity};
use crate::names::suggest;
use crate::span::{FileId, FileSpan, SourceMap, SourceUnit};

/// The file name looked for in the linted file's folder and its parents.
pub const CONFIG_FILE: &str = "rayshade.toml";

/// Which findings fail a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailOn {
    /// Findings at or above this severity give exit status 1.
    Severity(Severity),
    /// Nothing fails the run (exit 0 unless a file cannot be read).
    Never,
}

impl FailOn {
    pub fn parse(s: &str) -> Option<FailOn> {
        match s {
            "never" | "none" => Some(FailOn::Never),
            _ => Severity::parse(s).map(FailOn::Severity),
        }
    }
}

/// A parsed selector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Selector {
    All,
    /// An upper-case code prefix: `RS1`, `RS10`, `RS101`.
    Prefix(String),
    /// A full rule or front-end code name.
    Name(&'static str),
}

impl Selector {
    /// Parses `ALL`, a code prefix or a rule name.
    pub fn parse(s: &str) -> Result<Selector, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("all") {
            return Ok(Selector::All);
        }
        let upper = t.to_ascii_uppercase();
        if upper.starts_with("RS") && upper[2..].bytes().all(|b| b.is_ascii_digit()) {
            if upper.len() > 5 {
                return Err(format!("`{t}` is not a code: codes have three digits"));
            }
            if upper.len() == 5 && find_code(&upper).is_none() {
                return Err(format!("`{t}` is not a known code"));
            }
            return Ok(Selector::Prefix(upper));
        }
        match find_code(t) {
            Some(code) => Ok(Selector::Name(code.name)),
            None => Err(format!(
                "`{t}` is neither a code (`RS101`), a code prefix (`RS1`) nor a rule name"
            )),
        }
    }

    fn matches(&self, code: &Code) -> bool {
        match self {
            Selector::All => true,
            Selector::Prefix(p) => code.code.starts_with(p.as_str()),
            Selector::Name(n) => code.name == *n,
        }
    }

    /// True if the selector names exactly this code.
    fn is_exact(&self, code: &Code) -> bool {
        match self {
            Selector::All => false,
            Selector::Prefix(p) => p == code.code,
            Selector::Name(n) => code.name == *n,
        }
    }
}

/// Which codes are on.
#[derive(Clone, Debug)]
pub struct Selection {
    pub select: Vec<Selector>,
    pub ignore: Vec<Selector>,
    /// Run preview rules too.
    pub preview: bool,
}

impl Default for Selection {
    fn default() -> Self {
        Selection {
            select: vec![Selector::All],
            ignore: Vec::new(),
            preview: false,
        }
    }
}

impl Selection {
    pub fn code_enabled(&self, code: &Code) -> bool {
        self.select.iter().any(|s| s.matches(code)) && !self.ignore.iter().any(|s| s.matches(code))
    }

    pub fn rule_enabled(&self, rule: &Rule) -> bool {
        match rule.status {
            Status::Deprecated => false,
            Status::Stable => self.code_enabled(&rule.code),
            Status::Preview => {
                self.code_enabled(&rule.code)
                    && (self.preview || self.select.iter().any(|s| s.is_exact(&rule.code)))
            }
        }
    }
}

/// Everything that decides what a lint run reports and when it fails.
#[derive(Clone, Debug)]
pub struct LintSettings {
    pub selection: Selection,
    /// Severity overrides by code.
    pub severity: HashMap<&'static str, Severity>,
    pub fail_on: FailOn,
    pub max_warnings: Option<usize>,
    /// The configuration file these settings came from, if any.
    pub config_file: Option<PathBuf>,
    /// The files are read through the C preprocessor (not `-u`).
    pub cpp: bool,
    /// Run the `--deep` rules (the Manifold kernel on every CSG object).
    pub deep: bool,
}

impl Default for LintSettings {
    fn default() -> Self {
        LintSettings {
            selection: Selection::default(),
            severity: super::FRONT_END_SEVERITY
                .iter()
                .map(|(c, s)| (c.code, *s))
                .collect(),
            fail_on: FailOn::Severity(Severity::Warning),
            max_warnings: None,
            config_file: None,
            cpp: true,
            deep: false,
        }
    }
}

impl LintSettings {
    pub fn enabled(&self, rule: &Rule) -> bool {
        self.selection.rule_enabled(rule)
    }

    /// A rule's finding with the severity override applied.
    pub fn apply_rule(&self, mut d: Diagnostic) -> Diagnostic {
        if let Some(&s) = self.severity.get(d.code.code) {
            d.severity = s;
        }
        d
    }

    /// A front-end finding, or `None` if its code is not selected. Errors
    /// are always kept and keep their severity.
    pub fn apply_front_end(&self, mut d: Diagnostic) -> Option<Diagnostic> {
        d.severity = self.front_end_severity(&d.code, d.severity)?;
        Some(d)
    }

    /// The severity lint gives a front-end finding the front end reported
    /// with `severity`, or `None` if its code is not selected.
    pub fn front_end_severity(&self, code: &Code, severity: Severity) -> Option<Severity> {
        if severity == Severity::Error {
            return Some(severity);
        }
        if !self.selection.code_enabled(code) {
            return None;
        }
        Some(self.severity.get(code.code).copied().unwrap_or(severity))
    }

    /// True if a finding of this severity fails the run.
    pub fn fails(&self, severity: Severity) -> bool {
        match self.fail_on {
            FailOn::Never => false,
            FailOn::Severity(min) => severity >= min,
        }
    }
}

/// The `[lint]` table of `rayshade.toml`, as written (strings with their
/// places in the file, for the messages about them).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct LintTable {
    pub select: Option<Vec<Spanned<String>>>,
    pub extend_select: Option<Vec<Spanned<String>>>,
    pub ignore: Option<Vec<Spanned<String>>>,
    pub preview: Option<bool>,
    pub fail_on: Option<Spanned<String>>,
    pub max_warnings: Option<usize>,
    pub severity: Option<BTreeMap<Spanned<String>, Spanned<String>>>,
    pub deep: Option<bool>,
}

/// The keys of [`LintTable`] as written in the file.
const LINT_KEYS: &[&str] = &[
    "select",
    "extend-select",
    "ignore",
    "preview",
    "fail-on",
    "max-warnings",
    "severity",
    "deep",
];

/// The tables of `rayshade.toml`.
const TABLES: &[&str] = &["lint"];

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Document {
    lint: Option<LintTable>,
}

/// A configuration file as read: its text (where problems are shown) and
/// its `[lint]` table.
#[derive(Clone, Debug)]
pub struct ConfigFile {
    pub path: PathBuf,
    pub text: String,
    pub table: LintTable,
}

/// A problem with a configuration file or a command-line option: a usage
/// error. `span` is a byte range of the configuration file's text.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    pub message: String,
    pub span: Option<Range<usize>>,
    pub help: Option<String>,
}

impl ConfigError {
    fn new(message: impl Into<String>, span: Option<Range<usize>>) -> ConfigError {
        ConfigError {
            message: message.into(),
            span,
            help: None,
        }
    }

    fn with_help(mut self, help: impl Into<String>) -> ConfigError {
        self.help = Some(help.into());
        self
    }
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// A configuration file that cannot be used: why, and its text when it
/// could be read.
#[derive(Clone, Debug)]
pub struct ConfigFailure {
    pub path: PathBuf,
    pub text: Option<String>,
    pub errors: Vec<ConfigError>,
}

impl ConfigFailure {
    /// The problems as diagnostics (RS091) located in the file, with the
    /// map to render them with.
    pub fn diagnostics(&self) -> (SourceMap, Diagnostics) {
        config_diagnostics(&self.path, self.text.as_deref(), &self.errors)
    }
}

/// Problems with a configuration file (or the command line, without a
/// file) as RS091 diagnostics, with the map to render them with.
pub fn config_diagnostics(
    path: &Path,
    text: Option<&str>,
    errors: &[ConfigError],
) -> (SourceMap, Diagnostics) {
    let name = path.display().to_string();
    let unit = SourceUnit::from_text(&name, text.unwrap_or(""));
    let mut out = Diagnostics::new();
    for e in errors {
        let mut d = Diagnostic::new(codes::INVALID_CONFIG, e.message.clone());
        match (&e.span, text) {
            (Some(r), Some(_)) => {
                d = d.with_file_label(
                    FileSpan::new(FileId(0), r.start as u32, r.end.max(r.start) as u32),
                    None,
                );
            }
            _ => d = d.with_note(format!("in {name}"), None),
        }
        if let Some(h) = &e.help {
            d = d.with_help(h.clone());
        }
        out.push(d);
    }
    (unit.map, out)
}

/// Options given on the command line, applied over the configuration file.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub select: Option<Vec<String>>,
    pub extend_select: Vec<String>,
    pub ignore: Vec<String>,
    pub preview: bool,
    pub fail_on: Option<String>,
    pub max_warnings: Option<usize>,
    /// `CODE=LEVEL` pairs.
    pub severity: Vec<String>,
    /// Do not look for `rayshade.toml`.
    pub isolated: bool,
    /// Use this configuration file instead of looking for one.
    pub config: Option<PathBuf>,
    /// `--deep`.
    pub deep: bool,
}

/// Finds the nearest `rayshade.toml` in `start`'s folder or above.
pub fn find_config(start: &Path) -> Option<PathBuf> {
    let abs = if start.is_absolute() {
        start.to_path_buf()
    } else {
        std::env::current_dir().ok()?.join(start)
    };
    let mut dir = if abs.is_dir() {
        Some(abs.as_path())
    } else {
        abs.parent()
    };
    while let Some(d) = dir {
        let candidate = d.join(CONFIG_FILE);
        if candidate.is_file() {
            return Some(candidate);
        }
        dir = d.parent();
    }
    None
}

/// Reads a configuration file: its tables and keys are checked against
/// the known ones (with did-you-mean), and the values' types.
pub fn read_config(path: &Path) -> Result<ConfigFile, ConfigFailure> {
    let fail = |text: Option<String>, errors: Vec<ConfigError>| ConfigFailure {
        path: path.to_path_buf(),
        text,
        errors,
    };
    let text = std::fs::read_to_string(path).map_err(|e| {
        fail(
            None,
            vec![
                ConfigError::new(format!("cannot read `{}`: {e}", path.display()), None)
                    .with_help("check the path and the file's permissions"),
            ],
        )
    })?;
    if let Err(errors) = check_structure(&text) {
        return Err(fail(Some(text), errors));
    }
    let document: Document = match toml::from_str(&text) {
        Ok(d) => d,
        Err(e) => {
            let error = ConfigError::new(e.message().to_string(), e.span());
            return Err(fail(Some(text), vec![error]));
        }
    };
    Ok(ConfigFile {
        path: path.to_path_buf(),
        text,
        table: document.lint.unwrap_or_default(),
    })
}

/// Finds TOML syntax errors and unknown tables and keys, with their places.
fn check_structure(text: &str) -> Result<(), Vec<ConfigError>> {
    let document = toml::de::DeTable::parse(text).map_err(|e| {
        vec![ConfigError::new(
            format!("this is not valid TOML: {}", e.message()),
            e.span(),
        )]
    })?;
    let mut errors = Vec::new();
    // "did you mean `x`? " before a sentence, and that sentence's first
    // letter.
    let unknown =
        |word: &str, known: &[&'static str], then: &str| match suggest(word, known.iter().copied())
        {
            Some(s) => {
                let mut rest = then.chars();
                let first = rest.next().map(|c| c.to_ascii_uppercase());
                format!(
                    "did you mean `{s}`? {}{}",
                    first.into_iter().collect::<String>(),
                    rest.as_str()
                )
            }
            None => then.to_string(),
        };
    for (key, value) in document.get_ref().iter() {
        let name: &str = key.get_ref();
        if TABLES.contains(&name) {
            let toml::de::DeValue::Table(lint) = value.get_ref() else {
                errors.push(
                    ConfigError::new("`lint` must be a table", Some(value.span()))
                        .with_help("write the settings under a `[lint]` line"),
                );
                continue;
            };
            for (key, _) in lint.iter() {
                let k: &str = key.get_ref();
                if !LINT_KEYS.contains(&k) {
                    errors.push(
                        ConfigError::new(
                            format!("unknown key `{k}` in `[lint]`"),
                            Some(key.span()),
                        )
                        .with_help(unknown(
                            k,
                            LINT_KEYS,
                            &format!(
                                "the keys of `[lint]` are {} (docs/lint.md)",
                                LINT_KEYS.join(", ")
                            ),
                        )),
                    );
                }
            }
        } else if matches!(value.get_ref(), toml::de::DeValue::Table(_)) {
            errors.push(
                ConfigError::new(format!("unknown table `[{name}]`"), Some(key.span())).with_help(
                    unknown(
                        name,
                        TABLES,
                        "`rayshade.toml` has a `[lint]` table (docs/lint.md)",
                    ),
                ),
            );
        } else {
            let help = if LINT_KEYS.contains(&name) {
                format!("`{name}` belongs in the `[lint]` table: put a `[lint]` line above it")
            } else {
                "`rayshade.toml` has a `[lint]` table (docs/lint.md)".to_string()
            };
            errors.push(
                ConfigError::new(format!("unknown key `{name}`"), Some(key.span())).with_help(help),
            );
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Parses selectors written in the file (with their places) or on the
/// command line (`source` names the option).
fn selectors<'a>(
    list: impl IntoIterator<Item = (&'a str, Option<Range<usize>>)>,
    errors: &mut Vec<ConfigError>,
    source: &str,
) -> Vec<Selector> {
    list.into_iter()
        .filter_map(|(s, span)| match Selector::parse(s) {
            Ok(sel) => Some(sel),
            Err(e) => {
                errors.push(located(e, source, span));
                None
            }
        })
        .collect()
}

/// A message about a value: at its place in the file, or prefixed with
/// the option it was given to.
fn located(message: String, source: &str, span: Option<Range<usize>>) -> ConfigError {
    match span {
        Some(_) => ConfigError::new(message, span),
        None => ConfigError::new(format!("{source}: {message}"), None),
    }
}

fn spanned(list: &[Spanned<String>]) -> impl Iterator<Item = (&str, Option<Range<usize>>)> {
    list.iter().map(|s| (s.get_ref().as_str(), Some(s.span())))
}

fn unspanned(list: &[String]) -> impl Iterator<Item = (&str, Option<Range<usize>>)> {
    list.iter().map(|s| (s.as_str(), None))
}

/// A code or rule name and a severity, each with its place if written in
/// the file.
type SeverityPair<'a> = (
    (&'a str, Option<Range<usize>>),
    (&'a str, Option<Range<usize>>),
);

fn severity_pairs<'a>(
    pairs: impl Iterator<Item = SeverityPair<'a>>,
    into: &mut HashMap<&'static str, Severity>,
    errors: &mut Vec<ConfigError>,
    source: &str,
) {
    for ((key, key_span), (level, level_span)) in pairs {
        let Some(code) = find_code(key.trim()) else {
            errors.push(located(
                format!("`{key}` is not a known code or rule name"),
                source,
                key_span,
            ));
            continue;
        };
        let Some(sev) = Severity::parse(level.trim()) else {
            errors.push(located(
                format!("`{level}` is not a severity (error, warning, info, hint)"),
                source,
                level_span,
            ));
            continue;
        };
        into.insert(code.code, sev);
    }
}

fn fail_on(value: &str, source: &str, span: Option<Range<usize>>) -> Result<FailOn, ConfigError> {
    FailOn::parse(value).ok_or_else(|| {
        located(
            format!("fail-on `{value}` is not one of error, warning, info, hint, never"),
            source,
            span,
        )
    })
}

/// The settings from a configuration file (`None`: none) and the command
/// line, or the file's problems as diagnostics to render.
pub fn settings_from(
    file: Option<&Path>,
    overrides: &Overrides,
    cpp: bool,
) -> Result<LintSettings, Box<(SourceMap, Diagnostics)>> {
    let config = match file {
        Some(f) => Some(read_config(f).map_err(|e| Box::new(e.diagnostics()))?),
        None => None,
    };
    let mut s = build_settings(config.as_ref(), overrides).map_err(|errors| {
        Box::new(match &config {
            Some(c) => config_diagnostics(&c.path, Some(&c.text), &errors),
            None => config_diagnostics(Path::new("the command line"), None, &errors),
        })
    })?;
    s.cpp = cpp;
    Ok(s)
}

/// Builds the settings from an optional configuration file and the
/// command line. Problems are usage errors.
pub fn build_settings(
    file: Option<&ConfigFile>,
    cli: &Overrides,
) -> Result<LintSettings, Vec<ConfigError>> {
    let mut errors = Vec::new();
    let mut settings = LintSettings::default();
    if let Some(file) = file {
        let t = &file.table;
        let src = file.path.display().to_string();
        if let Some(sel) = &t.select {
            settings.selection.select = selectors(spanned(sel), &mut errors, &src);
        }
        if let Some(ext) = &t.extend_select {
            let more = selectors(spanned(ext), &mut errors, &src);
            settings.selection.select.extend(more);
        }
        if let Some(ign) = &t.ignore {
            settings.selection.ignore = selectors(spanned(ign), &mut errors, &src);
        }
        settings.selection.preview = t.preview.unwrap_or(false);
        if let Some(f) = &t.fail_on {
            match fail_on(f.get_ref(), &src, Some(f.span())) {
                Ok(v) => settings.fail_on = v,
                Err(e) => errors.push(e),
            }
        }
        settings.max_warnings = t.max_warnings;
        settings.deep = t.deep.unwrap_or(false);
        if let Some(map) = &t.severity {
            let pairs = map.iter().map(|(k, v)| {
                (
                    (k.get_ref().as_str(), Some(k.span())),
                    (v.get_ref().as_str(), Some(v.span())),
                )
            });
            severity_pairs(pairs, &mut settings.severity, &mut errors, &src);
        }
        settings.config_file = Some(file.path.clone());
    }
    if let Some(sel) = &cli.select {
        settings.selection.select = selectors(unspanned(sel), &mut errors, "--select");
    }
    let ext = selectors(
        unspanned(&cli.extend_select),
        &mut errors,
        "--extend-select",
    );
    settings.selection.select.extend(ext);
    let ign = selectors(unspanned(&cli.ignore), &mut errors, "--ignore");
    settings.selection.ignore.extend(ign);
    settings.selection.preview |= cli.preview;
    settings.deep |= cli.deep;
    if let Some(f) = &cli.fail_on {
        match fail_on(f, "--fail-on", None) {
            Ok(v) => settings.fail_on = v,
            Err(e) => errors.push(e),
        }
    }
    if cli.max_warnings.is_some() {
        settings.max_warnings = cli.max_warnings;
    }
    let mut pairs = Vec::new();
    for p in &cli.severity {
        match p.split_once('=') {
            Some((k, v)) => pairs.push(((k, None), (v, None))),
            None => errors.push(ConfigError::new(
                format!("--severity: `{p}` is not CODE=LEVEL"),
                None,
            )),
        }
    }
    severity_pairs(
        pairs.into_iter(),
        &mut settings.severity,
        &mut errors,
        "--severity",
    );
    if errors.is_empty() {
        Ok(settings)
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lint::code;

    #[test]
    fn selectors_parse() {
        assert_eq!(Selector::parse("all"), Ok(Selector::All));
        assert_eq!(Selector::parse("rs1"), Ok(Selector::Prefix("RS1".into())));
        assert_eq!(
            Selector::parse("unclosed-csg-operand"),
            Ok(Selector::Name("unclosed-csg-operand"))
        );
        assert!(Selector::parse("RS999").is_err());
        assert!(Selector::parse("RS1011").is_err());
        assert!(Selector::parse("frobnicate").is_err());
    }

    #[test]
    fn ignore_wins_and_front_end_errors_stay() {
        let cli = Overrides {
            select: Some(vec!["RS1".into()]),
            ignore: vec!["RS102".into()],
            ..Overrides::default()
        };
        let s = build_settings(None, &cli).unwrap();
        assert!(s.selection.code_enabled(&code::UNCLOSED_CSG_OPERAND));
        assert!(!s
            .selection
            .code_enabled(&code::OVERLAPPING_AGGREGATE_OPERAND));
        assert!(!s.selection.code_enabled(&code::INSIDE_OUT_MESH));
        let err = Diagnostic::new(crate::diagnostic::codes::UNEXPECTED_TOKEN, "x");
        assert!(s.apply_front_end(err).is_some());
        let warn = Diagnostic::new(crate::diagnostic::codes::SURFACE_REDEFINED, "x");
        assert!(s.apply_front_end(warn).is_none());
    }

    fn file(text: &str) -> ConfigFile {
        let d: Document = toml::from_str(text).unwrap();
        ConfigFile {
            path: "rayshade.toml".into(),
            text: text.into(),
            table: d.lint.unwrap(),
        }
    }

    #[test]
    fn config_table_then_command_line() {
        let f = file(
            "[lint]\nignore = [\"RS3\"]\nfail-on = \"error\"\n[lint.severity]\nRS101 = \"error\"\n",
        );
        let cli = Overrides {
            severity: vec!["RS101=hint".into()],
            ..Overrides::default()
        };
        let s = build_settings(Some(&f), &cli).unwrap();
        assert_eq!(s.fail_on, FailOn::Severity(Severity::Error));
        assert_eq!(s.severity.get("RS101"), Some(&Severity::Hint));
        assert!(!s.selection.code_enabled(&code::UNUSED_OBJECT));
        let bad: Result<Document, _> = toml::from_str("[lint]\nselekt = []\n");
        assert!(bad.is_err());
    }

    /// Every key `check_structure` knows is one serde reads, and the other
    /// way round.
    #[test]
    fn known_keys_are_the_fields() {
        for key in LINT_KEYS {
            let value = match *key {
                "preview" | "deep" => "true",
                "max-warnings" => "1",
                "severity" => "{}",
                "fail-on" => "\"error\"",
                _ => "[]",
            };
            let text = format!("[lint]\n{key} = {value}\n");
            assert!(check_structure(&text).is_ok(), "{key}");
            assert!(toml::from_str::<Document>(&text).is_ok(), "{key}");
        }
        assert!(toml::from_str::<Document>("[lint]\nbogus = 1\n").is_err());
    }

    /// Problems are located: unknown tables and keys (with did-you-mean),
    /// bad values, TOML syntax.
    #[test]
    fn problems_have_places() {
        let at = |text: &str, needle: &str| {
            let i = text.find(needle).unwrap();
            i..i + needle.len()
        };
        let text = "[lnt]\nselect = [\"ALL\"]\n";
        let e = check_structure(text).unwrap_err();
        assert_eq!(e[0].message, "unknown table `[lnt]`");
        assert_eq!(e[0].span, Some(at(text, "lnt")));
        assert!(e[0]
            .help
            .as_deref()
            .unwrap()
            .starts_with("did you mean `lint`?"));
        let text = "[lint]\nselekt = [\"ALL\"]\n";
        let e = check_structure(text).unwrap_err();
        assert_eq!(e[0].span, Some(at(text, "selekt")));
        assert!(e[0]
            .help
            .as_deref()
            .unwrap()
            .starts_with("did you mean `select`?"));
        let text = "[lint]\nselect = [\"ALL\"\n";
        let e = check_structure(text).unwrap_err();
        assert!(e[0].message.starts_with("this is not valid TOML"), "{e:?}");
        assert!(e[0].span.is_some());
        let text = "[lint]\nselect = [\"RS999\"]\n[lint.severity]\nRS101 = \"fatal\"\n";
        let e = build_settings(Some(&file(text)), &Overrides::default()).unwrap_err();
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].span, Some(at(text, "\"RS999\"")));
        assert_eq!(e[1].span, Some(at(text, "\"fatal\"")));
    }
}
