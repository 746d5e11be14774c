//! Reading a document as `rayshade lint` reads a file, and its findings
//! as LSP diagnostics.
//!
//! The reading is the library's: [`load_scene_with`] (what `check` runs)
//! then [`lint_loaded_keeping_scene`] (what `lint` runs, which merges the
//! front end's diagnostics with the rules' and applies the settings of the
//! nearest `rayshade.toml` and the suppression comments). Nothing here
//! decides what is a problem; it only says where each one is in LSP terms.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use lsp_types::{
    DiagnosticRelatedInformation, DiagnosticSeverity, DiagnosticTag, NumberOrString, Range,
};

use crate::diagnostic::render::dropped_diagnostic;
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use crate::lint::config::{self, LintSettings, Overrides};
use crate::lint::{code as rule, lint_loaded_keeping_scene};
use crate::load::{load_scene_with, LoadOptions};
use crate::scene::Scene;
use crate::span::{SourceMap, SourceUnit};

use super::documents::{disk_state, normal_path, DiskState, Snapshot};
pub use super::places::{location, place};
use super::symbols::Index;

/// What reading one document (with everything it includes) found.
pub struct Analysis {
    /// The document read as the unit's main file.
    pub root: PathBuf,
    pub unit: Arc<SourceUnit>,
    /// `None` when the file could not be read at all.
    pub scene: Option<Scene>,
    /// Sorted by place, after the settings and suppressions.
    pub diagnostics: Diagnostics,
    /// The settings the diagnostics were made with.
    pub settings: LintSettings,
    /// A `rayshade.toml` that could not be used, and its problems.
    pub config_problems: Option<(PathBuf, SourceMap, Diagnostics)>,
    /// The version of each open document the analysis read.
    pub versions: BTreeMap<PathBuf, i32>,
    /// The files the unit read from disk, and the `rayshade.toml` its
    /// settings came from, each with its state when it was read.
    pub disk: BTreeMap<PathBuf, DiskState>,
    /// The `rayshade.toml` found for the unit (normalised), if any.
    pub config_file: Option<PathBuf>,
    /// The normalised paths of the unit's files (main file first): asked
    /// for on every request and change, normalised once.
    files: Vec<PathBuf>,
    /// Names and places, built on the first request that needs them.
    index: OnceLock<Index>,
}

impl Analysis {
    /// The names, definitions and uses of the unit (built once).
    pub fn index(&self) -> &Index {
        self.index.get_or_init(|| Index::build(&self.unit))
    }

    /// The normalised paths of the unit's files (main file first).
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Whether reading the unit again would read what this analysis read:
    /// each open file at the version it read (`open` gives the versions
    /// now), each file from disk unchanged, the same `rayshade.toml`. A
    /// save, or a change undone before the analysis starts, then needs no
    /// new analysis.
    pub fn up_to_date(&self, open: &dyn Fn(&Path) -> Option<i32>) -> bool {
        // What is on disk (the settings file among it) is compared once,
        // in the last test; a unit file not open now was read from disk.
        config::find_config(&self.root).map(|f| normal_path(&f)) == self.config_file
            && self.files.iter().all(|f| match open(f) {
                Some(v) => self.versions.get(f) == Some(&v) && !self.disk.contains_key(f),
                None => self.disk.contains_key(f),
            })
            && self
                .disk
                .iter()
                .all(|(f, s)| open(f).is_none() && *s == disk_state(f))
    }
}

/// The normalised paths of a unit's files, each once, main file first
/// (`root` when the map has none).
fn unit_files(map: &SourceMap, root: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    for f in &map.files {
        let p = normal_path(&f.path);
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        out.push(root.to_path_buf());
    }
    out
}

/// The LSP diagnostics of one unit, by file: every file of the unit has
/// an entry (empty when clean, so that old findings are cleared).
pub type ByFile = BTreeMap<PathBuf, Vec<lsp_types::Diagnostic>>;

/// Reads `root` (from the open documents or the disk, through `loader`)
/// and lints it with the settings of the nearest `rayshade.toml`. As soon
/// as the scene is read, `early` gets the front end's findings (what
/// `check` reports, with the settings' selection and severities): lint
/// takes about as long again on a big scene, and the first diagnostics
/// should not wait for it.
pub fn analyze(
    root: &Path,
    loader: &Snapshot,
    versions: BTreeMap<PathBuf, i32>,
    early: &mut dyn FnMut(ByFile),
) -> Analysis {
    let mut config_problems = None;
    let config_file = config::find_config(root);
    // Stated before it is read: a change after that is seen.
    let config_state = config_file
        .as_deref()
        .map(|f| (normal_path(f), disk_state(f)));
    let settings = match config::settings_from(config_file.as_deref(), &Overrides::default(), true)
    {
        Ok(s) => s,
        Err(bad) => {
            let (map, diags) = *bad;
            if let Some(file) = &config_file {
                config_problems = Some((normal_path(file), map, diags));
            }
            LintSettings::default()
        }
    };
    let options = LoadOptions::default();
    let (unit, files, scene, diagnostics) = match load_scene_with(root, loader, &options) {
        Ok(loaded) => {
            let files = unit_files(&loaded.unit.map, root);
            let front_end = loaded
                .diagnostics
                .iter()
                .filter_map(|d| settings.apply_front_end(d.clone()));
            early(lists(&loaded.unit.map, front_end, root, &files));
            let (result, scene) = lint_loaded_keeping_scene(loaded, &settings);
            (result.unit, files, Some(scene), result.diagnostics)
        }
        Err(e) => {
            let mut diags = Diagnostics::new();
            diags.push(
                Diagnostic::new(
                    codes::IO_ERROR,
                    format!("cannot read `{}`: {}", e.path.display(), e.error),
                )
                .with_help("check that the file exists and can be read"),
            );
            let name = root.display().to_string();
            let unit = Arc::new(SourceUnit::from_text(&name, ""));
            let files = unit_files(&unit.map, root);
            (unit, files, None, diags)
        }
    };
    let mut disk = loader.disk_read();
    let config_key = config_state.as_ref().map(|(key, _)| key.clone());
    disk.extend(config_state);
    // Data files are stated after the lowering read them: a change in
    // that moment is seen at the next one.
    for path in scene.iter().flat_map(|s| &s.data_paths) {
        disk.entry(normal_path(path))
            .or_insert_with(|| disk_state(path));
    }
    Analysis {
        root: root.to_path_buf(),
        disk,
        config_file: config_key,
        unit,
        scene,
        diagnostics,
        settings,
        config_problems,
        versions,
        files,
        index: OnceLock::new(),
    }
}

/// The LSP diagnostics of a unit's findings, by file; `files` are the
/// unit's files.
fn lists(
    map: &SourceMap,
    diagnostics: impl Iterator<Item = Diagnostic>,
    root: &Path,
    files: &[PathBuf],
) -> ByFile {
    let mut out = ByFile::new();
    for f in files {
        out.entry(f.clone()).or_default();
    }
    out.entry(root.to_path_buf()).or_default();
    for d in diagnostics {
        let (path, diag) = convert(map, &d, root);
        out.entry(path).or_default().push(diag);
    }
    out
}

/// The LSP diagnostics of an analysis, by file.
pub fn by_file(analysis: &Analysis) -> ByFile {
    let map = &analysis.unit.map;
    let dropped = dropped_diagnostic(&analysis.diagnostics);
    let all = analysis.diagnostics.iter().chain(dropped.as_ref()).cloned();
    let mut out = lists(map, all, &analysis.root, analysis.files());
    if let Some((path, map, diags)) = &analysis.config_problems {
        let list = out.entry(path.clone()).or_default();
        for d in diags.iter() {
            list.push(convert(map, d, path).1);
        }
    }
    out
}

pub fn severity(s: Severity) -> DiagnosticSeverity {
    match s {
        Severity::Error => DiagnosticSeverity::ERROR,
        Severity::Warning => DiagnosticSeverity::WARNING,
        Severity::Info => DiagnosticSeverity::INFORMATION,
        Severity::Hint => DiagnosticSeverity::HINT,
    }
}

/// One diagnostic in LSP terms, and the file it belongs to: the primary
/// label's (`root` when it has no place). The message is the one `check`
/// prints, with its help; the other labels and the notes with a place
/// are the related information, the notes without one are added to the
/// message.
pub fn convert(map: &SourceMap, d: &Diagnostic, root: &Path) -> (PathBuf, lsp_types::Diagnostic) {
    let (path, range) = d
        .primary()
        .and_then(|s| place(map, s))
        .unwrap_or_else(|| (root.to_path_buf(), Range::default()));
    let mut message = d.message.clone();
    let mut related = Vec::new();
    for label in d.labels.iter().skip(1) {
        if let Some(location) = location(map, label.span) {
            let text = label.message.clone().unwrap_or_else(|| "here".to_string());
            related.push(DiagnosticRelatedInformation {
                location,
                message: text,
            });
        }
    }
    for note in &d.notes {
        match note.span.and_then(|s| location(map, s)) {
            Some(location) => related.push(DiagnosticRelatedInformation {
                location,
                message: note.message.clone(),
            }),
            None => {
                message.push_str("\nnote: ");
                message.push_str(&note.message);
            }
        }
    }
    if let Some(help) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(help);
    }
    // Editors grey out what is never used.
    let unused = [
        rule::UNUSED_OBJECT.code,
        rule::UNUSED_SURFACE.code,
        rule::UNUSED_VARIABLE.code,
    ];
    let tags = unused
        .contains(&d.code.code)
        .then(|| vec![DiagnosticTag::UNNECESSARY]);
    let diag = lsp_types::Diagnostic {
        range,
        severity: Some(severity(d.severity)),
        code: Some(NumberOrString::String(d.code.code.to_string())),
        code_description: None,
        source: Some("rayshade".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        tags,
        data: None,
    };
    (path, diag)
}
