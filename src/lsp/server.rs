//! The server loop: the protocol over standard input and output
//! (`lsp-server`), the debounced analysis on a worker thread, and the
//! dispatch of requests to the other modules.
//!
//! A document is read as the main file of a unit, as `check` and `lint`
//! read a file named on the command line, unless another open document's
//! unit includes it: then its diagnostics come from the includer (the
//! `*.def.ray` files that only define objects are not reported as
//! unused, as `check` checks them through their includer). Analyses run
//! on one worker thread, so that requests are answered while a big scene
//! is read: an open or a save starts one at once, an edit after
//! [`DEBOUNCE`] without another.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{select, Receiver, Sender};
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::{self as lsp, notification, request};
use serde_json::Value;

use super::actions::{self, NotFormatted};
use super::completion;
use super::diagnostics::{analyze, by_file, Analysis, ByFile};
use super::documents::{self, path_of, uri_of, Documents, Snapshot};
use super::hover;

/// How long after an edit, without another, the document is read again.
pub const DEBOUNCE: Duration = Duration::from_millis(200);

/// Runs the language server on standard input and output until the
/// client says `exit`; returns the exit status.
pub fn run() -> u8 {
    let (connection, io_threads) = match super::transport::stdio() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("rayshade lsp: cannot start its I/O threads: {e}");
            return 2;
        }
    };
    let status = match serve(&connection) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("rayshade lsp: {e}");
            2
        }
    };
    // The writer thread ends when the connection's sender is dropped.
    drop(connection);
    match io_threads.join() {
        Ok(()) => status,
        Err(e) => {
            eprintln!("rayshade lsp: {e}");
            2
        }
    }
}

type Failure = Box<dyn std::error::Error + Send + Sync>;

/// The capabilities this server has.
fn capabilities() -> lsp::ServerCapabilities {
    use lsp::*;
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Options(
            TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(TextDocumentSyncKind::INCREMENTAL),
                save: Some(TextDocumentSyncSaveOptions::Supported(true)),
                ..TextDocumentSyncOptions::default()
            },
        )),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions::default()),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(CodeActionProviderCapability::Options(CodeActionOptions {
            code_action_kinds: Some(vec![
                CodeActionKind::QUICKFIX,
                CodeActionKind::SOURCE_FIX_ALL,
            ]),
            ..CodeActionOptions::default()
        })),
        ..ServerCapabilities::default()
    }
}

fn serve(connection: &Connection) -> Result<(), Failure> {
    let (id, params) = connection.initialize_start()?;
    let params: lsp::InitializeParams = serde_json::from_value(params)?;
    let snippets = params
        .capabilities
        .text_document
        .as_ref()
        .and_then(|t| t.completion.as_ref())
        .and_then(|c| c.completion_item.as_ref())
        .and_then(|i| i.snippet_support)
        .unwrap_or(false);
    let result = serde_json::json!({
        "capabilities": capabilities(),
        "serverInfo": {"name": "rayshade", "version": env!("CARGO_PKG_VERSION")},
    });
    connection.initialize_finish(id, result)?;
    let (jobs, job_queue) = crossbeam_channel::unbounded::<Job>();
    let (finished, done) = crossbeam_channel::unbounded::<Outcome>();
    let worker = std::thread::Builder::new()
        .name("rayshade-lsp-analysis".into())
        .spawn(move || work(job_queue, finished))?;
    let mut server = Server {
        connection,
        docs: Documents::default(),
        analyses: BTreeMap::new(),
        published: HashMap::new(),
        pending: BTreeSet::new(),
        deadline: None,
        busy: false,
        jobs,
        done,
        snippets,
    };
    let outcome = server.main_loop();
    drop(server);
    let _ = worker.join();
    outcome
}

/// Documents to read, with the open texts they read.
struct Job {
    roots: Vec<PathBuf>,
    snapshot: Snapshot,
}

/// What the worker sends back.
enum Outcome {
    /// The front end's findings of a unit, before lint's.
    Early {
        root: PathBuf,
        lists: ByFile,
        versions: BTreeMap<PathBuf, i32>,
    },
    /// The job's analyses, complete.
    Done(Vec<Analysis>),
}

fn work(jobs: Receiver<Job>, finished: Sender<Outcome>) {
    for job in jobs {
        let versions: BTreeMap<PathBuf, i32> = job
            .snapshot
            .texts
            .iter()
            .map(|(p, (_, v))| (p.clone(), *v))
            .collect();
        let mut results = Vec::new();
        for root in &job.roots {
            let mut early = |lists: ByFile| {
                let _ = finished.send(Outcome::Early {
                    root: root.clone(),
                    lists,
                    versions: versions.clone(),
                });
            };
            results.push(analyze(root, &job.snapshot, versions.clone(), &mut early));
        }
        if finished.send(Outcome::Done(results)).is_err() {
            return;
        }
    }
}

struct Server<'a> {
    connection: &'a Connection,
    docs: Documents,
    /// The latest analysis of each document read as a unit's main file.
    analyses: BTreeMap<PathBuf, Arc<Analysis>>,
    /// The files each unit published diagnostics for.
    published: HashMap<PathBuf, Vec<PathBuf>>,
    /// Documents changed since their last analysis started.
    pending: BTreeSet<PathBuf>,
    /// When to start analysing `pending`.
    deadline: Option<Instant>,
    /// An analysis is running.
    busy: bool,
    jobs: Sender<Job>,
    done: Receiver<Outcome>,
    snippets: bool,
}

impl Server<'_> {
    fn main_loop(&mut self) -> Result<(), Failure> {
        let done = self.done.clone();
        loop {
            let wait = match self.deadline {
                Some(d) if !self.busy => d.saturating_duration_since(Instant::now()),
                _ => Duration::from_secs(3600),
            };
            select! {
                recv(self.connection.receiver) -> message => match message {
                    Err(_) => return Ok(()),
                    Ok(Message::Request(req)) => {
                        if self.connection.handle_shutdown(&req)? {
                            return Ok(());
                        }
                        self.request(req)?;
                    }
                    Ok(Message::Notification(n)) => {
                        if n.method == notification::Exit::METHOD {
                            return Ok(());
                        }
                        self.notification(n)?;
                    }
                    Ok(Message::Response(_)) => {}
                },
                recv(done) -> outcome => self.outcome(outcome.ok())?,
                default(wait) => {}
            }
            if !self.busy && self.deadline.is_some_and(|d| d <= Instant::now()) {
                self.start_analysis();
            }
        }
    }

    /// Handles what the worker sent (`None`: it is gone).
    fn outcome(&mut self, outcome: Option<Outcome>) -> Result<(), Failure> {
        match outcome {
            Some(Outcome::Early {
                root,
                lists,
                versions,
            }) => self.publish_early(&root, lists, &versions),
            Some(Outcome::Done(results)) => {
                self.busy = false;
                self.finished(results)
            }
            None => {
                self.busy = false;
                Ok(())
            }
        }
    }

    /// Marks a document for analysis after `delay`.
    fn schedule(&mut self, path: PathBuf, delay: Duration) {
        self.pending.insert(path);
        let at = Instant::now() + delay;
        self.deadline = Some(match self.deadline {
            Some(d) if delay.is_zero() => d.min(at),
            _ => at,
        });
    }

    /// The documents to read as main files for the pending changes: the
    /// changed document (unless a unit includes it) and every unit that
    /// includes it.
    fn roots_for(&self, changed: &BTreeSet<PathBuf>) -> Vec<PathBuf> {
        let mut roots: BTreeSet<PathBuf> = BTreeSet::new();
        for path in changed {
            let includers: Vec<&PathBuf> = self
                .analyses
                .iter()
                .filter(|(root, a)| *root != path && a.files().contains(path))
                .map(|(root, _)| root)
                .collect();
            if includers.is_empty() {
                if self.docs.get(path).is_some() {
                    roots.insert(path.clone());
                }
            } else {
                roots.extend(includers.into_iter().cloned());
            }
        }
        roots.into_iter().collect()
    }

    fn start_analysis(&mut self) {
        let changed = std::mem::take(&mut self.pending);
        self.deadline = None;
        let mut roots = self.roots_for(&changed);
        // A unit whose files are as its analysis read them (a save, an
        // edit undone) keeps its analysis and diagnostics.
        let docs = &self.docs;
        let open = |p: &Path| docs.get(p).map(|d| d.version);
        roots.retain(|r| !self.analyses.get(r).is_some_and(|a| a.up_to_date(&open)));
        if roots.is_empty() {
            return;
        }
        let job = Job {
            roots,
            snapshot: self.docs.snapshot(),
        };
        if self.jobs.send(job).is_ok() {
            self.busy = true;
        }
    }

    /// Stores new analyses and publishes their diagnostics.
    fn finished(&mut self, results: Vec<Analysis>) -> Result<(), Failure> {
        for analysis in results {
            let analysis = Arc::new(analysis);
            // A document this unit includes is read through it from now on.
            for file in analysis.files().iter().skip(1) {
                self.analyses.remove(file);
            }
            let root = analysis.root.clone();
            if self.docs.get(&root).is_none() {
                continue;
            }
            self.analyses.insert(root.clone(), analysis.clone());
            self.publish(&root, &analysis)?;
        }
        Ok(())
    }

    /// Publishes the front end's findings of a unit, unless a unit that
    /// includes this one covers its files.
    fn publish_early(
        &mut self,
        root: &Path,
        lists: ByFile,
        versions: &BTreeMap<PathBuf, i32>,
    ) -> Result<(), Failure> {
        let included = self
            .analyses
            .iter()
            .any(|(r, a)| r != root && a.files().iter().any(|f| f == root));
        if included || self.docs.get(root).is_none() {
            return Ok(());
        }
        for (path, list) in lists {
            self.send_diagnostics(&path, list, versions.get(&path).copied())?;
        }
        Ok(())
    }

    fn publish(&mut self, root: &Path, analysis: &Analysis) -> Result<(), Failure> {
        let lists = by_file(analysis);
        let old = self.published.remove(root).unwrap_or_default();
        for path in old.iter().filter(|p| !lists.contains_key(*p)) {
            self.send_diagnostics(path, Vec::new(), None)?;
        }
        let mut now = Vec::new();
        for (path, list) in lists {
            let version = analysis.versions.get(&path).copied();
            self.send_diagnostics(&path, list, version)?;
            now.push(path);
        }
        self.published.insert(root.to_path_buf(), now);
        Ok(())
    }

    fn send_diagnostics(
        &self,
        path: &Path,
        diagnostics: Vec<lsp::Diagnostic>,
        version: Option<i32>,
    ) -> Result<(), Failure> {
        let Some(uri) = uri_of(path) else {
            return Ok(());
        };
        let params = lsp::PublishDiagnosticsParams {
            uri,
            diagnostics,
            version,
        };
        self.notify(notification::PublishDiagnostics::METHOD, params)
    }

    fn notify(&self, method: &str, params: impl serde::Serialize) -> Result<(), Failure> {
        let n = Notification::new(method.to_string(), params);
        self.connection.sender.send(Message::Notification(n))?;
        Ok(())
    }

    fn respond(&self, response: Response) -> Result<(), Failure> {
        self.connection.sender.send(Message::Response(response))?;
        Ok(())
    }

    fn notification(&mut self, n: Notification) -> Result<(), Failure> {
        match n.method.as_str() {
            notification::DidOpenTextDocument::METHOD => {
                let p: lsp::DidOpenTextDocumentParams = serde_json::from_value(n.params)?;
                let doc = p.text_document;
                if let Some(path) = path_of(&doc.uri) {
                    self.docs.open(path.clone(), doc.uri, doc.text, doc.version);
                    self.schedule(path, Duration::ZERO);
                }
            }
            notification::DidChangeTextDocument::METHOD => {
                let p: lsp::DidChangeTextDocumentParams = serde_json::from_value(n.params)?;
                if let Some(path) = path_of(&p.text_document.uri) {
                    if self
                        .docs
                        .change(&path, p.text_document.version, p.content_changes)
                    {
                        self.schedule(path, DEBOUNCE);
                    }
                }
            }
            notification::DidSaveTextDocument::METHOD => {
                let p: lsp::DidSaveTextDocumentParams = serde_json::from_value(n.params)?;
                if let Some(path) = path_of(&p.text_document.uri) {
                    self.schedule(path, Duration::ZERO);
                }
            }
            notification::DidCloseTextDocument::METHOD => {
                let p: lsp::DidCloseTextDocumentParams = serde_json::from_value(n.params)?;
                if let Some(path) = path_of(&p.text_document.uri) {
                    self.close(&path)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// A closed document: its own unit's diagnostics are cleared; a unit
    /// that includes it reads it from disk again.
    fn close(&mut self, path: &Path) -> Result<(), Failure> {
        self.docs.close(path);
        if self.analyses.remove(path).is_some() {
            for file in self.published.remove(path).unwrap_or_default() {
                let covered = self.analyses.values().any(|a| a.files().contains(&file));
                if !covered {
                    self.send_diagnostics(&file, Vec::new(), None)?;
                }
            }
        } else if self
            .analyses
            .values()
            .any(|a| a.files().iter().any(|f| f == path))
        {
            self.schedule(path.to_path_buf(), Duration::ZERO);
        }
        Ok(())
    }

    /// The analysis that covers `path`: its own, else a unit including
    /// it; made now if there is none yet (a request before the first
    /// diagnostics).
    fn analysis_for(&mut self, path: &Path) -> Option<Arc<Analysis>> {
        if !self.analyses.contains_key(path) && self.busy {
            // The first analysis is running: wait for it rather than read
            // the scene a second time.
            while self.busy {
                let outcome = self.done.recv().ok();
                if self.outcome(outcome).is_err() {
                    break;
                }
            }
        }
        if let Some(a) = self.analyses.get(path) {
            return Some(a.clone());
        }
        if let Some(a) = self
            .analyses
            .values()
            .find(|a| a.files().iter().any(|f| f == path))
        {
            return Some(a.clone());
        }
        self.docs.get(path)?;
        let snapshot = self.docs.snapshot();
        let versions = snapshot
            .texts
            .iter()
            .map(|(p, (_, v))| (p.clone(), *v))
            .collect();
        let analysis = Arc::new(analyze(path, &snapshot, versions, &mut |_| {}));
        self.analyses.insert(path.to_path_buf(), analysis.clone());
        Some(analysis)
    }

    /// The text of a file as the editor has it, else as the disk has it.
    fn text_of(&self, path: &Path) -> Option<Arc<String>> {
        if let Some(d) = self.docs.get(path) {
            return Some(d.text.clone());
        }
        std::fs::read_to_string(path).ok().map(Arc::new)
    }

    /// [`Self::text_of`] for a request: a file that cannot be read is a
    /// bad request.
    fn request_text(&self, path: &Path) -> Result<Arc<String>, Reply> {
        self.text_of(path)
            .ok_or_else(|| Reply::Bad(format!("cannot read `{}`", path.display())))
    }

    fn request(&mut self, req: Request) -> Result<(), Failure> {
        let id = req.id.clone();
        let result = match req.method.as_str() {
            request::HoverRequest::METHOD => self.hover(req.params),
            request::GotoDefinition::METHOD => self.definition(req.params),
            request::References::METHOD => self.references(req.params),
            request::DocumentSymbolRequest::METHOD => self.symbols(req.params),
            request::Completion::METHOD => self.completion(req.params),
            request::Formatting::METHOD => self.formatting(req.params),
            request::CodeActionRequest::METHOD => self.code_action(req.params),
            _ => Err(Reply::Error(
                ErrorCode::MethodNotFound as i32,
                format!("`{}` is not supported by rayshade lsp", req.method),
            )),
        };
        self.respond(match result {
            Ok(value) => Response::new_ok(id, value),
            Err(Reply::Error(code, message)) => Response::new_err(id, code, message),
            Err(Reply::Bad(e)) => Response::new_err(id, ErrorCode::InvalidParams as i32, e),
        })
    }

    /// The document, its path, text and the byte offset of a position.
    fn locate(&mut self, p: &lsp::TextDocumentPositionParams) -> Result<Place, Reply> {
        let path = request_path(&p.text_document.uri)?;
        let text = self.request_text(&path)?;
        let offset = documents::offset_at(&text, p.position) as u32;
        let analysis = self.analysis_for(&path);
        Ok(Place {
            path,
            text,
            offset,
            analysis,
        })
    }

    fn hover(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::HoverParams = parse(params)?;
        let place = self.locate(&p.text_document_position_params)?;
        let text = place.text.as_str();
        let word = word_at(text, place.offset as usize);
        let mut doc = None;
        if let Some(a) = &place.analysis {
            let index = a.index();
            if let Some(w) = index.written_at(&a.unit.map, &place.path, place.offset) {
                doc = Some(hover::name_doc(a, &w));
            }
        }
        let doc = doc
            .or_else(|| hover::code_doc(word))
            .or_else(|| hover::keyword_doc(word))
            .or_else(|| {
                let a = place.analysis.as_ref()?;
                let code =
                    diagnostic_code_at(a, &place.path, p.text_document_position_params.position)?;
                hover::code_doc(&code)
            });
        Ok(match doc {
            Some(text) => json(hover::markdown(text)),
            None => Value::Null,
        })
    }

    fn definition(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::GotoDefinitionParams = parse(params)?;
        let place = self.locate(&p.text_document_position_params)?;
        let Some(a) = place.analysis else {
            return Ok(Value::Null);
        };
        let index = a.index();
        let Some(target) = index.at(&a.unit.map, &place.path, place.offset) else {
            return Ok(Value::Null);
        };
        let found = index.definition(&a.unit.map, &target);
        Ok(json(lsp::GotoDefinitionResponse::Array(found)))
    }

    fn references(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::ReferenceParams = parse(params)?;
        let place = self.locate(&p.text_document_position)?;
        let Some(a) = place.analysis else {
            return Ok(Value::Null);
        };
        let index = a.index();
        let Some(target) = index.at(&a.unit.map, &place.path, place.offset) else {
            return Ok(json(Vec::<lsp::Location>::new()));
        };
        let found = index.references(&a.unit.map, &target, p.context.include_declaration);
        Ok(json(found))
    }

    fn symbols(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::DocumentSymbolParams = parse(params)?;
        let path = request_path(&p.text_document.uri)?;
        let Some(a) = self.analysis_for(&path) else {
            return Ok(Value::Null);
        };
        let symbols = a.index().document_symbols(&a.unit.map, &path);
        Ok(json(lsp::DocumentSymbolResponse::Nested(symbols)))
    }

    fn completion(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::CompletionParams = parse(params)?;
        let place = self.locate(&p.text_document_position)?;
        let text = place.text.as_str();
        let offset = (place.offset as usize).min(text.len());
        let line_start = memchr::memrchr(b'\n', &text.as_bytes()[..offset]).map_or(0, |i| i + 1);
        let before = text.get(line_start..offset).unwrap_or("");
        let items = completion::complete(
            place.analysis.as_deref(),
            &place.path,
            place.offset,
            before,
            self.snippets,
        );
        Ok(json(lsp::CompletionResponse::Array(items)))
    }

    fn formatting(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::DocumentFormattingParams = parse(params)?;
        let path = request_path(&p.text_document.uri)?;
        let text = self.request_text(&path)?;
        match actions::format(&path, &text, &self.docs.snapshot()) {
            Ok(edits) => Ok(json(edits)),
            Err(NotFormatted::DoesNotParse(errors)) => Err(Reply::Error(
                ErrorCode::RequestFailed as i32,
                format!(
                    "`{}` does not parse ({errors} error{}); it is left as it is, as `rayshade fmt` leaves it",
                    path.display(),
                    if errors == 1 { "" } else { "s" }
                ),
            )),
            Err(NotFormatted::Unreadable(e)) => Err(Reply::Error(ErrorCode::RequestFailed as i32, e)),
        }
    }

    fn code_action(&mut self, params: Value) -> Result<Value, Reply> {
        let p: lsp::CodeActionParams = parse(params)?;
        let path = request_path(&p.text_document.uri)?;
        let Some(a) = self.analysis_for(&path) else {
            return Ok(Value::Null);
        };
        Ok(json(actions::code_actions(&a, &path, p.range)))
    }
}

/// A request's document and position, resolved.
struct Place {
    path: PathBuf,
    text: Arc<String>,
    offset: u32,
    analysis: Option<Arc<Analysis>>,
}

/// A request that gets an error response.
enum Reply {
    Error(i32, String),
    Bad(String),
}

/// The path of a request's document; a URI that is not `file:` is a bad
/// request.
fn request_path(uri: &lsp::Url) -> Result<PathBuf, Reply> {
    path_of(uri).ok_or_else(|| Reply::Bad("not a file: URI".to_string()))
}

fn parse<T: serde::de::DeserializeOwned>(params: Value) -> Result<T, Reply> {
    serde_json::from_value(params).map_err(|e| Reply::Bad(e.to_string()))
}

fn json(value: impl serde::Serialize) -> Value {
    serde_json::to_value(value).unwrap_or(Value::Null)
}

/// The word (letters, digits, `_`) around byte `at`.
fn word_at(text: &str, at: usize) -> &str {
    let bytes = text.as_bytes();
    let at = at.min(bytes.len());
    let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let start = bytes[..at]
        .iter()
        .rposition(|&b| !is_word(b))
        .map_or(0, |i| i + 1);
    let end = bytes[at..]
        .iter()
        .position(|&b| !is_word(b))
        .map_or(bytes.len(), |i| at + i);
    text.get(start..end).unwrap_or("")
}

/// The code of a diagnostic of the analysis whose range holds `position`.
fn diagnostic_code_at(a: &Analysis, path: &Path, position: lsp::Position) -> Option<String> {
    let lists = by_file(a);
    let list = lists.get(path)?;
    list.iter()
        .find(|d| d.range.start <= position && position <= d.range.end)
        .and_then(|d| match &d.code {
            Some(lsp::NumberOrString::String(s)) => Some(s.clone()),
            _ => None,
        })
}
