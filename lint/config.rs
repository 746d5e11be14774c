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

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{find_code, Rule, Status};
use crate::diagnostic::{Code, Diagnostic, Severity};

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
        if d.severity == Severity::Error {
            return Some(d);
        }
        if !self.selection.code_enabled(&d.code) {
            return None;
        }
        if let Some(&s) = self.severity.get(d.code.code) {
            d.severity = s;
        }
        Some(d)
    }

    /// True if a finding of this severity fails the run.
    pub fn fails(&self, severity: Severity) -> bool {
        match self.fail_on {
            FailOn::Never => false,
            FailOn::Severity(min) => severity >= min,
        }
    }
}

/// The `[lint]` table of `rayshade.toml`, as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct LintTable {
    pub select: Option<Vec<String>>,
    pub extend_select: Option<Vec<String>>,
    pub ignore: Option<Vec<String>>,
    pub preview: Option<bool>,
    pub fail_on: Option<String>,
    pub max_warnings: Option<usize>,
    pub severity: Option<HashMap<String, String>>,
    pub deep: Option<bool>,
}

#[derive(Clone, Debug, Default, Deserialize)]
struct ConfigFile {
    lint: Option<LintTable>,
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

/// Reads the `[lint]` table of a configuration file.
pub fn read_config(path: &Path) -> Result<LintTable, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let file: ConfigFile =
        toml::from_str(&text).map_err(|e| format!("`{}`: {}", path.display(), e.message()))?;
    Ok(file.lint.unwrap_or_default())
}

fn selectors(list: &[String], errors: &mut Vec<String>, source: &str) -> Vec<Selector> {
    list.iter()
        .filter_map(|s| match Selector::parse(s) {
            Ok(sel) => Some(sel),
            Err(e) => {
                errors.push(format!("{source}: {e}"));
                None
            }
        })
        .collect()
}

fn severity_pairs(
    pairs: impl Iterator<Item = (String, String)>,
    into: &mut HashMap<&'static str, Severity>,
    errors: &mut Vec<String>,
    source: &str,
) {
    for (key, level) in pairs {
        let Some(code) = find_code(key.trim()) else {
            errors.push(format!(
                "{source}: `{key}` is not a known code or rule name"
            ));
            continue;
        };
        let Some(sev) = Severity::parse(level.trim()) else {
            errors.push(format!(
                "{source}: `{level}` is not a severity (error, warning, info, hint)"
            ));
            continue;
        };
        into.insert(code.code, sev);
    }
}

/// Builds the settings from an optional configuration table and the
/// command line. Problems are returned as messages (a usage error).
pub fn build_settings(
    table: Option<(&LintTable, &Path)>,
    cli: &Overrides,
) -> Result<LintSettings, Vec<String>> {
    let mut errors = Vec::new();
    let mut settings = LintSettings::default();
    if let Some((t, path)) = table {
        let src = path.display().to_string();
        if let Some(sel) = &t.select {
            settings.selection.select = selectors(sel, &mut errors, &src);
        }
        if let Some(ext) = &t.extend_select {
            let more = selectors(ext, &mut errors, &src);
            settings.selection.select.extend(more);
        }
        if let Some(ign) = &t.ignore {
            settings.selection.ignore = selectors(ign, &mut errors, &src);
        }
        settings.selection.preview = t.preview.unwrap_or(false);
        if let Some(f) = &t.fail_on {
            match FailOn::parse(f) {
                Some(v) => settings.fail_on = v,
                None => errors.push(format!(
                    "{src}: fail-on `{f}` is not one of error, warning, info, hint, never"
                )),
            }
        }
        settings.max_warnings = t.max_warnings;
        settings.deep = t.deep.unwrap_or(false);
        if let Some(map) = &t.severity {
            let mut pairs: Vec<_> = map.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
            pairs.sort();
            severity_pairs(pairs.into_iter(), &mut settings.severity, &mut errors, &src);
        }
        settings.config_file = Some(path.to_path_buf());
    }
    if let Some(sel) = &cli.select {
        settings.selection.select = selectors(sel, &mut errors, "--select");
    }
    let ext = selectors(&cli.extend_select, &mut errors, "--extend-select");
    settings.selection.select.extend(ext);
    let ign = selectors(&cli.ignore, &mut errors, "--ignore");
    settings.selection.ignore.extend(ign);
    settings.selection.preview |= cli.preview;
    settings.deep |= cli.deep;
    if let Some(f) = &cli.fail_on {
        match FailOn::parse(f) {
            Some(v) => settings.fail_on = v,
            None => errors.push(format!(
                "--fail-on: `{f}` is not one of error, warning, info, hint, never"
            )),
        }
    }
    if cli.max_warnings.is_some() {
        settings.max_warnings = cli.max_warnings;
    }
    let mut pairs = Vec::new();
    for p in &cli.severity {
        match p.split_once('=') {
            Some((k, v)) => pairs.push((k.to_string(), v.to_string())),
            None => errors.push(format!("--severity: `{p}` is not CODE=LEVEL")),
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

    #[test]
    fn config_table_then_command_line() {
        let t: ConfigFile = toml::from_str(
            "[lint]\nignore = [\"RS3\"]\nfail-on = \"error\"\n[lint.severity]\nRS101 = \"error\"\n",
        )
        .unwrap();
        let table = t.lint.unwrap();
        let cli = Overrides {
            severity: vec!["RS101=hint".into()],
            ..Overrides::default()
        };
        let s = build_settings(Some((&table, Path::new("rayshade.toml"))), &cli).unwrap();
        assert_eq!(s.fail_on, FailOn::Severity(Severity::Error));
        assert_eq!(s.severity.get("RS101"), Some(&Severity::Hint));
        assert!(!s.selection.code_enabled(&code::UNUSED_OBJECT));
        let bad: Result<ConfigFile, _> = toml::from_str("[lint]\nselekt = []\n");
        assert!(bad.is_err());
    }
}
