//! Every file the tools write goes through here: render's images (`-O`,
//! numbered frames, the drop-in mode), `convert`'s files (with the `.bin`,
//! `.mtl` and texture images beside them), `verify`'s heat map, `fmt` and
//! `lint --fix`. One set of rules, so that no output destroys data:
//!
//! * a regular file is written to a temporary file beside it and renamed
//!   over it, with the old file's permissions (and owner, where the user
//!   may give it): a failed or interrupted run leaves the old file whole;
//! * a symbolic link is followed and its target written that way (the link
//!   stays a link, also when it dangles);
//! * a FIFO, a character device or anything else that is not a regular
//!   file is opened and written as it is, never replaced or renamed over;
//! * `-` is standard output;
//! * a [`Protection`] says what must not be written onto: the inputs of the
//!   run (the same file by device and inode, through links and hard links)
//!   and, for images, any `.ray` file; an existing `.ray` may need `--force`.
//!
//! [`check`] finds the problems before the work (no folder, a folder as the
//! target, read-only, an input), [`write`] and [`write_group`] check again
//! and write ([`write_streamed_group`] a group whose main file is written
//! as it is made); a group is all or nothing up to the final renames. The
//! temporary files are registered, so that an interrupt handler can remove
//! them with [`abandon`] (which also stops any later rename).

use std::fs::{self, File, Metadata, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

use crate::diagnostic::{codes, Diagnostic};

/// A file to write: its path and contents.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputFile {
    pub path: PathBuf,
    pub bytes: Vec<u8>,
}

/// Where the bytes of a path go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// `-`.
    Stdout,
    /// A regular file at its real path (links followed), new or replaced
    /// through a temporary file and a rename.
    Replace {
        real: PathBuf,
        /// Whether a file is there now (its mode and owner are kept).
        exists: bool,
    },
    /// Not a regular file (FIFO, character device, socket, …): written as
    /// it is.
    Direct,
}

/// What `.ray` files may be written over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SceneFiles {
    /// Any (fmt and `lint --fix` edit scenes; that is their job).
    #[default]
    Writable,
    /// None, new or existing: images are never written onto a scene.
    Never,
    /// A new one; an existing one only when `force` (`convert … --force`).
    NewUnlessForced { force: bool },
}

/// What a write must not replace.
#[derive(Clone, Debug, Default)]
pub struct Protection {
    /// The run's inputs: the path as given and its identity.
    inputs: Vec<(PathBuf, FileId)>,
    scenes: SceneFiles,
    /// What is written, for the messages of a refusal.
    writes: Output,
}

/// What a write puts in its file, as a refusal names it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Output {
    /// A rendered image or heat map.
    #[default]
    Image,
    /// The statistics report of `-V FILE`.
    Report,
}

impl Protection {
    pub fn new(scenes: SceneFiles) -> Protection {
        Protection {
            inputs: Vec::new(),
            scenes,
            writes: Output::Image,
        }
    }

    /// For a write of `what` (an image unless said).
    pub fn writing(mut self, what: Output) -> Protection {
        self.writes = what;
        self
    }

    /// Adds an input of the run (ignored if it cannot be looked at: a
    /// file that is not there cannot be written onto by mistake).
    pub fn add_input(&mut self, path: &Path) {
        if let Some(id) = fs::metadata(path).ok().and_then(|m| file_id(path, &m)) {
            if !self.inputs.iter().any(|(_, i)| *i == id) {
                self.inputs.push((path.to_path_buf(), id));
            }
        }
    }

    /// With these inputs added.
    pub fn with_inputs<'a>(mut self, paths: impl IntoIterator<Item = &'a Path>) -> Protection {
        for p in paths {
            self.add_input(p);
        }
        self
    }

    /// The input `meta` is, if it is one.
    fn input_matching(&self, path: &Path, meta: &Metadata) -> Option<&Path> {
        let id = file_id(path, meta)?;
        self.inputs
            .iter()
            .find(|(_, i)| *i == id)
            .map(|(p, _)| p.as_path())
    }
}

/// A file's identity: device and inode (the canonical path where there
/// are none).
#[derive(Clone, Debug, PartialEq, Eq)]
enum FileId {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg(not(unix))]
    Path(PathBuf),
}

#[cfg(unix)]
fn file_id(_path: &Path, meta: &Metadata) -> Option<FileId> {
    use std::os::unix::fs::MetadataExt;
    Some(FileId::Inode(meta.dev(), meta.ino()))
}

#[cfg(not(unix))]
fn file_id(path: &Path, _meta: &Metadata) -> Option<FileId> {
    fs::canonicalize(path).ok().map(FileId::Path)
}

/// Why a file cannot be written.
#[derive(Debug)]
pub enum Problem {
    /// The target is a folder.
    IsFolder,
    /// The folder it would go into is not there.
    NoFolder(PathBuf),
    /// What should be its folder is a file.
    NotAFolder(PathBuf),
    /// Its folder does not let us create the temporary file.
    FolderNotWritable(PathBuf, io::Error),
    /// The file is read-only.
    ReadOnly,
    /// The file is an input of the run (the path it was given as).
    IsInput(PathBuf),
    /// An image or a report onto a `.ray` file.
    SceneFile(Output),
    /// An existing `.ray` file, without `--force`.
    SceneExists,
    /// Symbolic links that never end.
    TooManyLinks,
    /// The run was interrupted before the file was written.
    Interrupted,
    /// Any other failure of the system.
    Io(io::Error),
}

/// A file that cannot be written, and why.
#[derive(Debug)]
pub struct WriteError {
    /// The path as the user gave it.
    pub path: PathBuf,
    pub problem: Problem,
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message())
    }
}

impl std::error::Error for WriteError {}

impl WriteError {
    fn new(path: &Path, problem: Problem) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            problem,
        }
    }

    /// One line: what could not be written, and why.
    pub fn message(&self) -> String {
        let p = self.path.display();
        match &self.problem {
            Problem::IsFolder => format!("cannot write `{p}`: it is a folder"),
            Problem::NoFolder(d) => {
                format!("cannot write `{p}`: there is no folder `{}`", d.display())
            }
            Problem::NotAFolder(d) => {
                format!("cannot write `{p}`: `{}` is not a folder", d.display())
            }
            Problem::FolderNotWritable(d, e) => format!(
                "cannot write `{p}`: cannot create files in `{}` ({e})",
                d.display()
            ),
            Problem::ReadOnly => format!("cannot write `{p}`: it is read-only"),
            Problem::IsInput(i) if i == &self.path => {
                format!("not writing `{p}`: it is an input of this run")
            }
            Problem::IsInput(i) => format!(
                "not writing `{p}`: it is `{}`, an input of this run",
                i.display()
            ),
            Problem::SceneFile(Output::Image) => {
                format!("not writing an image onto the scene file `{p}`")
            }
            Problem::SceneFile(Output::Report) => {
                format!("not writing the statistics report onto the scene file `{p}`")
            }
            Problem::SceneExists => format!("not replacing the existing scene `{p}`"),
            Problem::TooManyLinks => {
                format!("cannot write `{p}`: too many levels of symbolic links")
            }
            Problem::Interrupted => format!("`{p}` was not written: interrupted"),
            Problem::Io(e) => format!("cannot write `{p}`: {e}"),
        }
    }

    /// What to do about it.
    pub fn help(&self) -> Option<String> {
        let p = self.path.display();
        Some(match &self.problem {
            Problem::IsFolder => format!("name a file inside it, e.g. `{}`", {
                let dir = self.path.to_string_lossy();
                format!("{}/NAME", dir.trim_end_matches('/'))
            }),
            Problem::NoFolder(d) => format!(
                "create the folder first (`mkdir -p {}`) or write somewhere else",
                d.display()
            ),
            Problem::NotAFolder(_) | Problem::FolderNotWritable(..) => {
                "write somewhere else".into()
            }
            Problem::ReadOnly => {
                format!("make it writable (`chmod u+w {p}`) or write somewhere else")
            }
            Problem::IsInput(_) => "choose another name for the output".into(),
            Problem::SceneFile(Output::Image) => {
                "name an image file: `.png`, `.ppm` or `.mtv`".into()
            }
            Problem::SceneFile(Output::Report) => {
                "name a file for the report, e.g. `-V stats.txt`".into()
            }
            Problem::SceneExists => {
                "pass --force to replace it, or choose another name for the output".into()
            }
            Problem::TooManyLinks | Problem::Interrupted | Problem::Io(_) => return None,
        })
    }

    /// As an RS090 diagnostic with its help.
    pub fn to_diagnostic(&self) -> Diagnostic {
        let d = Diagnostic::new(codes::IO_ERROR, self.message());
        match self.help() {
            Some(h) => d.with_help(h),
            None => d,
        }
    }
}

/// Whether a path names a `.ray` file.
fn is_scene_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ray"))
}

/// Follows symbolic links to the path that would be written, also when the
/// last one dangles (the file it names is then created).
fn follow_links(path: &Path) -> Result<PathBuf, Problem> {
    let mut p = path.to_path_buf();
    // Linux's limit (MAXSYMLINKS).
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = fs::read_link(&p).map_err(Problem::Io)?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Problem::TooManyLinks)
}

/// Whether following `path`'s links passes through `/proc` (`/dev/stdout`,
/// `/dev/fd/N`, `/proc/self/fd/N`): such a link names an open file, not a
/// place in the file system to put a new file.
fn through_open_file_link(path: &Path) -> bool {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        if p.starts_with("/proc") {
            return true;
        }
        match fs::read_link(&p) {
            Ok(target) => {
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            Err(_) => return false,
        }
    }
    false
}

/// Whether `path` (with its metadata) is the file standard output is.
fn is_stdout(path: &Path, meta: &Metadata) -> bool {
    let stdout = Path::new("/proc/self/fd/1");
    let Some(id) = fs::metadata(stdout).ok().and_then(|s| file_id(stdout, &s)) else {
        return false;
    };
    file_id(path, meta) == Some(id)
}

/// The folder a file is created in ("." for a bare name).
fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Whether an error says a path component is not a folder (ENOTDIR).
fn is_not_a_folder(e: &io::Error) -> bool {
    #[cfg(unix)]
    {
        e.raw_os_error() == Some(libc::ENOTDIR)
    }
    #[cfg(not(unix))]
    {
        let _ = e;
        false
    }
}

/// The folder `real` goes into, if it is a folder we can create files in.
fn writable_folder(real: &Path) -> Result<(), Problem> {
    let dir = folder_of(real);
    match fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(Problem::NotAFolder(dir.to_path_buf())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(Problem::NoFolder(dir.to_path_buf()))
        }
        Err(e) if is_not_a_folder(&e) => return Err(Problem::NotAFolder(dir.to_path_buf())),
        Err(e) => return Err(Problem::Io(e)),
    }
    // Permissions, read-only file systems, ACLs: only trying tells.
    let probe = REGISTRY.create_temporary(real).map_err(|e| match e {
        Problem::Io(e) => Problem::FolderNotWritable(dir.to_path_buf(), e),
        other => other,
    })?;
    drop(probe.file);
    REGISTRY.discard(&probe.path);
    Ok(())
}

/// Where `path`'s bytes would go, or why they cannot: checks the target
/// and its folder now, before the work (nothing is written).
pub fn check(path: &Path, protection: &Protection) -> Result<Destination, WriteError> {
    let fail = |problem| WriteError::new(path, problem);
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    if path.as_os_str().is_empty() {
        let empty = io::Error::new(io::ErrorKind::InvalidInput, "the file name is empty");
        return Err(fail(Problem::Io(empty)));
    }
    if protection.scenes == SceneFiles::Never && is_scene_path(path) {
        return Err(fail(Problem::SceneFile(protection.writes)));
    }
    let trailing_slash = path.as_os_str().to_string_lossy().ends_with('/');
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(fail(Problem::IsFolder)),
        Ok(m) => {
            if let Some(input) = protection.input_matching(path, &m) {
                return Err(fail(Problem::IsInput(input.to_path_buf())));
            }
            if !m.is_file() {
                return Ok(Destination::Direct);
            }
            if through_open_file_link(path) {
                // `/dev/stdout` when standard output is a file: the shell
                // opened it (perhaps to append); write through the stream.
                return Ok(if is_stdout(path, &m) {
                    Destination::Stdout
                } else {
                    Destination::Direct
                });
            }
            let real = fs::canonicalize(path).map_err(|e| fail(Problem::Io(e)))?;
            if is_scene_path(&real) || is_scene_path(path) {
                match protection.scenes {
                    SceneFiles::Never => return Err(fail(Problem::SceneFile(protection.writes))),
                    SceneFiles::NewUnlessForced { force: false } => {
                        return Err(fail(Problem::SceneExists))
                    }
                    _ => {}
                }
            }
            // Opening for writing changes nothing, and respects a file
            // made read-only to protect it.
            if let Err(e) = OpenOptions::new().write(true).open(&real) {
                return Err(fail(if e.kind() == io::ErrorKind::PermissionDenied {
                    Problem::ReadOnly
                } else {
                    Problem::Io(e)
                }));
            }
            writable_folder(&real).map_err(fail)?;
            Ok(Destination::Replace { real, exists: true })
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound || is_not_a_folder(&e) => {
            if trailing_slash {
                let dir = PathBuf::from(path.to_string_lossy().trim_end_matches('/'));
                return Err(fail(if dir.exists() {
                    Problem::NotAFolder(dir)
                } else {
                    Problem::NoFolder(dir)
                }));
            }
            let real = follow_links(path).map_err(fail)?;
            if protection.scenes == SceneFiles::Never && is_scene_path(&real) {
                return Err(fail(Problem::SceneFile(protection.writes)));
            }
            writable_folder(&real).map_err(fail)?;
            Ok(Destination::Replace {
                real,
                exists: false,
            })
        }
        Err(e) => Err(fail(Problem::Io(e))),
    }
}

/// Writes one file by the rules of this module (see [`write_group`]).
pub fn write(path: &Path, bytes: &[u8], protection: &Protection) -> Result<(), WriteError> {
    write_parts(&[(path, bytes)], protection).map(|_| ())
}

/// Writes a group of files (a `.gltf` with its `.bin` and images, the
/// frames of an animation): every one is checked and written to its
/// temporary file first, and only when all are there are they renamed
/// into place, so that a failure leaves none of them. Files that are not
/// regular (and `-`) are written after the renames. Returns the bytes
/// written.
pub fn write_group(files: &[OutputFile], protection: &Protection) -> Result<u64, WriteError> {
    let parts: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|f| (f.path.as_path(), f.bytes.as_slice()))
        .collect();
    write_parts(&parts, protection)
}

/// Writes a group whose first file, `main`, is made by `produce` as it
/// writes it (an OBJ that expands instancing can be gigabytes, never held
/// in memory): into its temporary file beside it (a FIFO or standard
/// output is written as it comes), then the other files `produce` returns,
/// as [`write_group`] writes them, `main` renamed last, so that it appears
/// only with the files it names. `Ok(Err(e))`: `produce` gave up (nothing
/// of the group is left). Returns the bytes written.
pub fn write_streamed_group<E>(
    main: &Path,
    protection: &Protection,
    produce: impl FnOnce(&mut dyn Write) -> Result<Vec<OutputFile>, E>,
) -> Result<Result<u64, E>, WriteError> {
    let io_error = |e: io::Error| WriteError::new(main, Problem::Io(e));
    let (real, exists) = match check(main, protection)? {
        Destination::Replace { real, exists } => (real, exists),
        direct => {
            let mut out: Box<dyn Write> = match direct {
                Destination::Stdout => Box::new(io::stdout().lock()),
                _ => Box::new(
                    OpenOptions::new()
                        .write(true)
                        .open(main)
                        .map_err(io_error)?,
                ),
            };
            let mut counting = Counting {
                out: &mut *out,
                bytes: 0,
            };
            let others = match produce(&mut counting) {
                Ok(others) => others,
                Err(e) => return Ok(Err(e)),
            };
            let bytes = counting.bytes;
            out.flush().map_err(io_error)?;
            REGISTRY.lock().written.push(main.to_path_buf());
            return write_group(&others, protection).map(|b| Ok(b + bytes));
        }
    };
    let temp = REGISTRY
        .create_temporary(&real)
        .map_err(|p| WriteError::new(main, p))?;
    let path = temp.path.clone();
    let mut file = io::BufWriter::with_capacity(1 << 20, temp.file);
    let produced = produce(&mut file);
    let streamed = (|| {
        let file = file.into_inner().map_err(|e| e.into_error())?;
        if exists {
            take_mode_and_owner(&file, &real)?;
        }
        file.sync_all()?;
        fs::metadata(&path).map(|m| m.len())
    })();
    let (others, bytes) = match (produced, streamed) {
        (Ok(others), Ok(bytes)) => (others, bytes),
        (Err(e), _) => {
            REGISTRY.discard(&path);
            return Ok(Err(e));
        }
        (Ok(_), Err(e)) => {
            REGISTRY.discard(&path);
            return Err(io_error(e));
        }
    };
    let parts: Vec<(&Path, &[u8])> = others
        .iter()
        .map(|f| (f.path.as_path(), f.bytes.as_slice()))
        .collect();
    let streamed = Staged {
        temp: path,
        path: main,
        real,
    };
    write_parts_after(Some((streamed, bytes)), &parts, protection).map(Ok)
}

/// Counts the bytes that go through it; crate-wide, so that the back ends
/// streaming their files (OBJ, STL) count with this one rather than a copy.
pub(crate) struct Counting<'a> {
    pub out: &'a mut dyn Write,
    pub bytes: u64,
}

impl Write for Counting<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.out.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// A file written to its temporary name, waiting to be renamed onto
/// `real` (`path` as the user named it).
struct Staged<'a> {
    temp: PathBuf,
    path: &'a Path,
    real: PathBuf,
}

fn write_parts(files: &[(&Path, &[u8])], protection: &Protection) -> Result<u64, WriteError> {
    write_parts_after(None, files, protection)
}

/// [`write_parts`] with a file already staged (and its size), renamed
/// after the others.
fn write_parts_after(
    first: Option<(Staged, u64)>,
    files: &[(&Path, &[u8])],
    protection: &Protection,
) -> Result<u64, WriteError> {
    let (first, first_bytes) = match first {
        Some((s, b)) => (Some(s), b),
        None => (None, 0),
    };
    let discard_first = |first: &Option<Staged>| {
        if let Some(s) = first {
            REGISTRY.discard(&s.temp);
        }
    };
    let mut destinations = Vec::with_capacity(files.len());
    for (path, _) in files {
        match check(path, protection) {
            Ok(d) => destinations.push(d),
            Err(e) => {
                discard_first(&first);
                return Err(e);
            }
        }
    }
    let mut staged: Vec<(PathBuf, &Path, PathBuf)> = Vec::new();
    let discard_all = |staged: &[(PathBuf, &Path, PathBuf)]| {
        for (temp, _, _) in staged {
            REGISTRY.discard(temp);
        }
    };
    for ((path, bytes), destination) in files.iter().zip(&destinations) {
        let Destination::Replace { real, exists } = destination else {
            continue;
        };
        match stage(real, *exists, bytes) {
            Ok(temp) => staged.push((temp, path, real.clone())),
            Err(problem) => {
                discard_all(&staged);
                discard_first(&first);
                return Err(WriteError::new(path, problem));
            }
        }
    }
    staged.extend(first.map(|s| (s.temp, s.path, s.real)));
    {
        let mut state = REGISTRY.lock();
        if state.abandoned {
            drop(state);
            discard_all(&staged);
            let path = files
                .first()
                .map(|f| f.0)
                .or(staged.last().map(|s| s.1))
                .unwrap_or(Path::new("-"));
            return Err(WriteError::new(path, Problem::Interrupted));
        }
        for (i, (temp, path, real)) in staged.iter().enumerate() {
            if let Err(e) = fs::rename(temp, real) {
                state.temporaries.retain(|t| t != temp);
                drop(state);
                let _ = fs::remove_file(temp);
                discard_all(&staged[i + 1..]);
                return Err(WriteError::new(path, Problem::Io(e)));
            }
            state.temporaries.retain(|t| t != temp);
            state.written.push(path.to_path_buf());
        }
    }
    for ((path, bytes), destination) in files.iter().zip(&destinations) {
        let result = match destination {
            Destination::Replace { .. } => continue,
            Destination::Stdout => {
                let mut out = io::stdout().lock();
                out.write_all(bytes).and_then(|_| out.flush())
            }
            Destination::Direct => OpenOptions::new()
                .write(true)
                // A regular file reached through an open-file link.
                .truncate(fs::metadata(path).is_ok_and(|m| m.is_file()))
                .open(path)
                .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush())),
        };
        result.map_err(|e| WriteError::new(path, Problem::Io(e)))?;
        REGISTRY.lock().written.push(path.to_path_buf());
    }
    Ok(files.iter().map(|(_, b)| b.len() as u64).sum::<u64>() + first_bytes)
}

/// Writes `bytes` to a new temporary file beside `real`, with the mode and
/// owner of the file there if `exists`; returns its path.
fn stage(real: &Path, exists: bool, bytes: &[u8]) -> Result<PathBuf, Problem> {
    let temp = REGISTRY.create_temporary(real)?;
    let result = (|| {
        let mut file = temp.file;
        if exists {
            take_mode_and_owner(&file, real)?;
        }
        file.write_all(bytes)?;
        // When a file is replaced, its data is on disk before the name
        // points at it, so that a crash cannot leave the name on an empty
        // file where the old one was. A new name has nothing to lose, and
        // the flush is most of the time of a small write (the render
        // bench's notes in docs/benchmarks.md).
        if exists {
            file.sync_all()?;
        }
        Ok(())
    })();
    match result {
        Ok(()) => Ok(temp.path),
        Err(e) => {
            REGISTRY.discard(&temp.path);
            Err(Problem::Io(e))
        }
    }
}

/// Gives a temporary file the owner (see [`keep_owner`]) and permissions
/// of the file at `real` that it replaces.
fn take_mode_and_owner(file: &File, real: &Path) -> io::Result<()> {
    let old = fs::metadata(real)?;
    keep_owner(file, &old);
    // After the owner: changing it may clear set-id bits.
    file.set_permissions(old.permissions())
}

/// Gives the new file the old one's owner and group where the system lets
/// us (root; a group the user is in), and leaves it as it is elsewhere.
#[cfg(unix)]
fn keep_owner(file: &File, old: &Metadata) {
    use std::os::unix::fs::MetadataExt;
    let Ok(new) = file.metadata() else { return };
    if (new.uid(), new.gid()) != (old.uid(), old.gid()) {
        let uid = (new.uid() != old.uid()).then_some(old.uid());
        if std::os::unix::fs::fchown(file, uid, Some(old.gid())).is_err() {
            let _ = std::os::unix::fs::fchown(file, None, Some(old.gid()));
        }
    }
}

#[cfg(not(unix))]
fn keep_owner(_file: &File, _old: &Metadata) {}

/// What [`abandon`] found.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Abandoned {
    /// Files written completely before it (as the user named them).
    pub written: Vec<PathBuf>,
    /// Temporary files it removed.
    pub removed: usize,
}

/// For an interrupt handler: removes every temporary file of the run and
/// stops any later rename (waiting for one in progress, so that a group is
/// renamed whole or not at all); says what was written already.
pub fn abandon() -> Abandoned {
    REGISTRY.abandon()
}

/// The temporary files of a process, and what it has written.
struct Registry {
    state: Mutex<State>,
    /// Numbers the temporary names.
    counter: AtomicU64,
}

#[derive(Default)]
struct State {
    temporaries: Vec<PathBuf>,
    written: Vec<PathBuf>,
    abandoned: bool,
}

struct Temporary {
    path: PathBuf,
    file: File,
}

static REGISTRY: Registry = Registry::new();

impl Registry {
    const fn new() -> Registry {
        Registry {
            state: Mutex::new(State {
                temporaries: Vec::new(),
                written: Vec::new(),
                abandoned: false,
            }),
            counter: AtomicU64::new(0),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic elsewhere must not stop the clean-up.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A new, empty, registered file beside `real` with a hidden name that
    /// says whose it is.
    fn create_temporary(&self, real: &Path) -> Result<Temporary, Problem> {
        let dir = folder_of(real);
        let name = real
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        // Room for the suffix within a file name's 255 bytes.
        let mut cut = name.len().min(200);
        while !name.is_char_boundary(cut) {
            cut -= 1;
        }
        loop {
            let n = self.counter.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!(
                ".{}.rayshade-{}-{n}.tmp",
                &name[..cut],
                std::process::id()
            ));
            // Registered under the lock with the file created: an
            // interrupt finds every file that exists.
            let mut state = self.lock();
            if state.abandoned {
                return Err(Problem::Interrupted);
            }
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    state.temporaries.push(path.clone());
                    return Ok(Temporary { path, file });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Problem::Io(e)),
            }
        }
    }

    /// Removes a temporary file and forgets it.
    fn discard(&self, temp: &Path) {
        let mut state = self.lock();
        state.temporaries.retain(|t| t != temp);
        let _ = fs::remove_file(temp);
    }

    fn abandon(&self) -> Abandoned {
        let mut state = self.lock();
        state.abandoned = true;
        let temporaries = std::mem::take(&mut state.temporaries);
        let removed = temporaries
            .iter()
            .filter(|t| fs::remove_file(t).is_ok())
            .count();
        Abandoned {
            written: state.written.clone(),
            removed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("rayshade-safe-write-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).expect("temp dir");
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .expect("read dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_file_is_written_and_no_temporary_is_left() {
        let d = scratch("new");
        let p = d.join("a.txt");
        write(&p, b"hello", &Protection::default()).expect("writes");
        assert_eq!(fs::read(&p).expect("read"), b"hello");
        assert_eq!(entries(&d), ["a.txt"]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn checks_say_what_is_wrong_before_anything_is_written() {
        let d = scratch("check");
        let none = Protection::default();
        let problem = |p: &Path, prot: &Protection| check(p, prot).err().map(|e| e.problem);
        assert!(matches!(
            problem(&d.join("nodir/x.obj"), &none),
            Some(Problem::NoFolder(f)) if f == d.join("nodir")
        ));
        assert!(matches!(problem(&d, &none), Some(Problem::IsFolder)));
        let file = d.join("file");
        fs::write(&file, "x").expect("write");
        assert!(matches!(
            problem(&file.join("x.png"), &none),
            Some(Problem::NotAFolder(f)) if f == file
        ));
        assert!(matches!(
            problem(&d.join("missing/"), &none),
            Some(Problem::NoFolder(_))
        ));
        // An image never goes onto a scene, new or old.
        let images = Protection::new(SceneFiles::Never);
        assert!(matches!(
            problem(&d.join("new.ray"), &images),
            Some(Problem::SceneFile(Output::Image))
        ));
        let reports = Protection::new(SceneFiles::Never).writing(Output::Report);
        let refused = check(&d.join("new.ray"), &reports).expect_err("refused");
        assert!(refused.message().contains("statistics report"), "{refused}");
        // An existing scene needs force; a new one does not.
        let scene = d.join("old.ray");
        fs::write(&scene, "sphere 1 0 0 0\n").expect("write");
        let unforced = Protection::new(SceneFiles::NewUnlessForced { force: false });
        assert!(matches!(
            problem(&scene, &unforced),
            Some(Problem::SceneExists)
        ));
        assert!(check(&d.join("new.ray"), &unforced).is_ok());
        let forced = Protection::new(SceneFiles::NewUnlessForced { force: true });
        assert!(check(&scene, &forced).is_ok());
        // An input, also under another name (a hard link).
        let other = d.join("other-name.ray");
        fs::hard_link(&scene, &other).expect("link");
        let inputs = Protection::default().with_inputs([scene.as_path()]);
        assert!(matches!(
            problem(&other, &inputs),
            Some(Problem::IsInput(i)) if i == scene
        ));
        assert_eq!(check(Path::new("-"), &none).ok(), Some(Destination::Stdout));
        assert!(matches!(
            problem(Path::new(""), &none),
            Some(Problem::Io(_))
        ));
        // Nothing was created by the checks.
        assert_eq!(entries(&d), ["file", "old.ray", "other-name.ray"]);
        let _ = fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn the_mode_of_a_replaced_file_is_kept() {
        use std::os::unix::fs::PermissionsExt;
        let d = scratch("mode");
        let p = d.join("script.ray");
        fs::write(&p, "old").expect("write");
        fs::set_permissions(&p, fs::Permissions::from_mode(0o751)).expect("chmod");
        write(&p, b"new", &Protection::default()).expect("writes");
        assert_eq!(fs::read(&p).expect("read"), b"new");
        let mode = fs::metadata(&p).expect("meta").permissions().mode() & 0o7777;
        assert_eq!(mode, 0o751);
        let _ = fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_stays_a_link_and_its_target_is_written() {
        let d = scratch("link");
        fs::create_dir(d.join("real")).expect("mkdir");
        let target = d.join("real/target.png");
        fs::write(&target, "old").expect("write");
        let link = d.join("link.png");
        std::os::unix::fs::symlink("real/target.png", &link).expect("symlink");
        write(&link, b"new", &Protection::default()).expect("writes");
        let is_link = |p: &Path| fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink());
        assert!(is_link(&link));
        assert_eq!(fs::read(&target).expect("read"), b"new");
        // A dangling link: the file it names is created.
        let dangling = d.join("dangling.png");
        std::os::unix::fs::symlink("real/later.png", &dangling).expect("symlink");
        write(&dangling, b"later", &Protection::default()).expect("writes");
        assert!(is_link(&dangling));
        assert_eq!(fs::read(d.join("real/later.png")).expect("read"), b"later");
        assert_eq!(entries(&d.join("real")), ["later.png", "target.png"]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_group_is_all_or_nothing() {
        let d = scratch("group");
        fs::write(d.join("a.gltf"), "old a").expect("write");
        let files = [
            OutputFile {
                path: d.join("a.gltf"),
                bytes: b"new a".to_vec(),
            },
            OutputFile {
                path: d.join("nodir/a.bin"),
                bytes: b"new b".to_vec(),
            },
        ];
        let e = write_group(&files, &Protection::default()).expect_err("fails");
        assert!(matches!(e.problem, Problem::NoFolder(_)), "{e}");
        assert_eq!(fs::read(d.join("a.gltf")).expect("read"), b"old a");
        assert_eq!(entries(&d), ["a.gltf"]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_streamed_group_is_all_or_nothing_with_its_main_file_last() {
        let d = scratch("streamed");
        fs::write(d.join("a.obj"), "old obj").expect("write");
        let p = Protection::default();
        // The files the stream names, and a failure after streaming.
        let mtl = |name: &str| OutputFile {
            path: d.join(name),
            bytes: b"newmtl m0\n".to_vec(),
        };
        let r = write_streamed_group(&d.join("a.obj"), &p, |out| {
            out.write_all(b"v 0 0 0\n")?;
            Ok::<_, io::Error>(vec![mtl("nodir/a.mtl")])
        });
        assert!(matches!(
            r,
            Err(WriteError {
                problem: Problem::NoFolder(_),
                ..
            })
        ));
        assert_eq!(fs::read(d.join("a.obj")).expect("read"), b"old obj");
        assert_eq!(entries(&d), ["a.obj"]);
        // The producer giving up.
        let r = write_streamed_group(&d.join("a.obj"), &p, |out| {
            out.write_all(b"v 0 0 0\n").map_err(|e| e.to_string())?;
            Err::<Vec<OutputFile>, _>("stopped".to_string())
        });
        assert_eq!(r.ok(), Some(Err("stopped".to_string())));
        assert_eq!(entries(&d), ["a.obj"]);
        // Written: both, the main file as streamed.
        let r = write_streamed_group(&d.join("a.obj"), &p, |out| {
            out.write_all(b"v 0 0 0\n")?;
            Ok::<_, io::Error>(vec![mtl("a.mtl")])
        });
        assert_eq!(r.ok().and_then(Result::ok), Some(8 + 10));
        assert_eq!(fs::read(d.join("a.obj")).expect("read"), b"v 0 0 0\n");
        assert_eq!(entries(&d), ["a.mtl", "a.obj"]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn abandoning_removes_the_temporaries_and_stops_renames() {
        // A registry of its own: the process's one must stay usable.
        let registry = Registry::new();
        let d = scratch("abandon");
        let target = d.join("out.png");
        let temp = registry.create_temporary(&target).expect("temporary");
        assert!(temp.path.exists());
        registry.lock().written.push(d.join("before.png"));
        let abandoned = registry.abandon();
        assert_eq!(abandoned.removed, 1);
        assert_eq!(abandoned.written, [d.join("before.png")]);
        assert!(!temp.path.exists());
        assert!(matches!(
            registry.create_temporary(&target),
            Err(Problem::Interrupted)
        ));
        assert_eq!(entries(&d), Vec::<String>::new());
        let _ = fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_directly() {
        // Only looked at: /dev/null is never written by a test.
        let null = Path::new("/dev/null");
        if null.exists() {
            assert_eq!(
                check(null, &Protection::default()).ok(),
                Some(Destination::Direct)
            );
        }
    }

    #[test]
    fn messages_have_a_help_line() {
        let e = WriteError::new(Path::new("nodir/x.obj"), Problem::NoFolder("nodir".into()));
        assert_eq!(
            e.message(),
            "cannot write `nodir/x.obj`: there is no folder `nodir`"
        );
        assert!(e.help().is_some_and(|h| h.contains("mkdir -p nodir")));
        let e = WriteError::new(Path::new("out/"), Problem::IsFolder);
        assert_eq!(e.message(), "cannot write `out/`: it is a folder");
        assert_eq!(
            e.help().as_deref(),
            Some("name a file inside it, e.g. `out/NAME`")
        );
    }
}
