//! Input options shared by every subcommand: how scene files are read
//! (preprocessor macros, include directories, `-P`, `-u`).
//!
//! The same [`InputArgs`] is flattened into each subcommand so that
//! `rayshade check`, `lint`, `convert` and `render` read a scene the same
//! way. None of them takes `-D`: in rayshade that is the ray depth.
//!
//! A scene named `-` is standard input ([`read_stdin`], [`scene_path`]):
//! read once, loaded as `<stdin>` (the name in diagnostics), its includes
//! and data files found from the working directory.

use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};

use clap::{ArgMatches, Args};
use rayshade::diagnostic::{codes, Diagnostic, Diagnostics, Severity};
use rayshade::load::{LoadOptions, STDIN_PATH};
use rayshade::syntax::preprocess::{MacroOption, PreprocessOptions};

/// How scene files are read.
#[derive(Args, Clone, Debug, Default)]
#[command(next_help_heading = "Input")]
pub struct InputArgs {
    /// Define a preprocessor macro, as `#define NAME VALUE` would (the value
    /// defaults to 1). Repeatable; applied in command-line order together
    /// with --undefine and -P.
    #[arg(long, value_name = "NAME[=VALUE]")]
    pub define: Vec<String>,

    /// Undefine a preprocessor macro. Repeatable.
    #[arg(long, value_name = "NAME")]
    pub undefine: Vec<String>,

    /// Search DIR for `#include` files after the including file's directory.
    /// Repeatable; searched in order.
    #[arg(short = 'I', long = "include-dir", value_name = "DIR")]
    pub include_dir: Vec<PathBuf>,

    /// Arguments for the C preprocessor, as rayshade's own -P takes them:
    /// `-DNAME[=VALUE]`, `-UNAME`, `-IDIR`, split at white space (quotes as
    /// in the shell). The value may start with `-`: `-P -DIMAGEFILE=x.mtv`.
    /// Other cpp options are ignored with a warning. Repeatable.
    #[arg(
        short = 'P',
        long = "cpp-args",
        value_name = "ARGS",
        allow_hyphen_values = true
    )]
    pub cpp_args: Vec<String>,

    /// Do not preprocess: read the file as rayshade -u does (a `#define`
    /// line is then an error; line markers are still understood).
    #[arg(short = 'u', long = "no-cpp")]
    pub no_cpp: bool,
}

/// How many errors of a scene are kept, for every subcommand that reads
/// scenes (the cap of `LoadOptions::max_errors`).
#[derive(Args, Clone, Debug)]
pub struct ErrorCapArgs {
    /// Keep at most N errors per file; later ones are counted, not shown.
    /// Warnings and notes are all kept; counts and the exit status cover
    /// everything.
    #[arg(
        long,
        value_name = "N",
        default_value_t = Diagnostics::DEFAULT_CAP as u32,
        value_parser = clap::value_parser!(u32).range(1..)
    )]
    pub max_errors: u32,
}

impl ErrorCapArgs {
    /// The cap for [`LoadOptions::max_errors`].
    pub fn cap(&self) -> Option<usize> {
        Some(self.max_errors as usize)
    }
}

/// The preprocessor options the input arguments ask for, plus diagnostics
/// about arguments that could not be used.
#[derive(Debug)]
pub struct InputOptions {
    pub preprocess: PreprocessOptions,
    /// RS082: warnings for ignored `-P` arguments, errors for unusable
    /// `--define`/`--undefine` values.
    pub diagnostics: Vec<Diagnostic>,
}

impl InputOptions {
    /// True if an argument was unusable (a usage error: exit 2).
    pub fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == Severity::Error)
    }
}

/// One input option with its place on the command line.
enum Event<'a> {
    Define(&'a str),
    Undefine(&'a str),
    IncludeDir(&'a PathBuf),
    CppArgs(&'a str),
}

impl InputArgs {
    /// Builds the preprocessor options. `matches` are the subcommand's
    /// matches: their indices restore the command-line order of defines,
    /// undefines, include directories and `-P` arguments, which clap keeps
    /// in separate lists.
    pub fn to_options<'a>(&'a self, matches: &ArgMatches) -> InputOptions {
        let mut events: Vec<(usize, Event<'_>)> = Vec::new();
        // Each list's items with their places on the command line, for
        // the option whose clap id is `id`. An index that is missing
        // (options built in code rather than parsed) falls back to the
        // list order: still deterministic.
        let mut placed = |id: &str, items: Vec<Event<'a>>| {
            let at: Vec<usize> = matches
                .indices_of(id)
                .map(|i| i.collect())
                .unwrap_or_default();
            events.extend(items.into_iter().enumerate().map(|(i, event)| {
                let place = at.get(i).copied().unwrap_or(usize::MAX);
                (place, event)
            }));
        };
        placed(
            "define",
            self.define.iter().map(|d| Event::Define(d)).collect(),
        );
        placed(
            "undefine",
            self.undefine.iter().map(|u| Event::Undefine(u)).collect(),
        );
        placed(
            "include_dir",
            self.include_dir.iter().map(Event::IncludeDir).collect(),
        );
        placed(
            "cpp_args",
            self.cpp_args.iter().map(|p| Event::CppArgs(p)).collect(),
        );
        events.sort_by_key(|(i, _)| *i);

        let mut preprocess = PreprocessOptions {
            enabled: !self.no_cpp,
            ..PreprocessOptions::default()
        };
        let mut diagnostics = Vec::new();
        for (_, event) in events {
            match event {
                Event::Define(text) => {
                    let m = MacroOption::parse_define(text);
                    if is_valid(&m) {
                        preprocess.macros.push(m);
                    } else {
                        diagnostics.push(
                            Diagnostic::new(
                                codes::INVALID_MACRO_OPTION,
                                format!(
                                    "`--define {text}`: `{}` is not a macro name",
                                    name_part(text)
                                ),
                            )
                            .with_help(
                                "write `--define NAME` or `--define NAME=VALUE`; a name is a \
                                 letter or `_` followed by letters, digits or `_`",
                            ),
                        );
                    }
                }
                Event::Undefine(name) => {
                    if is_identifier(name) {
                        preprocess
                            .macros
                            .push(MacroOption::Undefine(name.to_string()));
                    } else {
                        diagnostics.push(
                            Diagnostic::new(
                                codes::INVALID_MACRO_OPTION,
                                format!("`--undefine {name}`: `{name}` is not a macro name"),
                            )
                            .with_help("write `--undefine NAME`"),
                        );
                    }
                }
                Event::IncludeDir(dir) => preprocess.include_dirs.push(dir.clone()),
                Event::CppArgs(args) => {
                    for unused in apply_cpp_args(&mut preprocess, args) {
                        diagnostics.push(
                            Diagnostic::new(
                                codes::INVALID_MACRO_OPTION,
                                format!("ignored cpp argument `{unused}` in `-P {args}`"),
                            )
                            .with_severity(Severity::Warning)
                            .with_help(
                                "the built-in preprocessor understands `-DNAME[=VALUE]`, \
                                 `-UNAME` and `-IDIR`",
                            ),
                        );
                    }
                }
            }
        }
        InputOptions {
            preprocess,
            diagnostics,
        }
    }
}

/// `-` on the command line: the scene on standard input.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The path a scene named on the command line is loaded as:
/// [`STDIN_PATH`] for `-`, else the path itself.
pub fn scene_path(path: &Path) -> PathBuf {
    if is_stdin(path) {
        PathBuf::from(STDIN_PATH)
    } else {
        path.to_path_buf()
    }
}

/// Reads standard input into `options` when one of `paths` is `-`.
/// Standard input can be read only once, so `-` named twice is a usage
/// error, as is standard input that cannot be read (RS090, exit 2).
pub fn read_stdin<'a>(
    paths: impl IntoIterator<Item = &'a Path>,
    options: &mut LoadOptions,
) -> Result<(), Box<Diagnostic>> {
    let dashes = paths.into_iter().filter(|p| is_stdin(p)).count();
    if dashes == 0 {
        return Ok(());
    }
    if dashes > 1 {
        return Err(Box::new(
            Diagnostic::new(
                codes::IO_ERROR,
                format!("`-` (standard input) is named {dashes} times; it can be read only once"),
            )
            .with_help("name `-` once, or save the scene to a file"),
        ));
    }
    let stdin = std::io::stdin();
    if stdin.is_terminal() && std::io::stderr().is_terminal() {
        // Not a hang: the program waits for the user to type the scene.
        let _ = std::io::stderr()
            .write_all(b"reading the scene from standard input (Ctrl-D ends it)\n");
    }
    let mut bytes = Vec::new();
    stdin.lock().read_to_end(&mut bytes).map_err(|e| {
        Box::new(
            Diagnostic::new(codes::IO_ERROR, format!("cannot read standard input: {e}"))
                .with_help("give the scene as a file instead of `-`"),
        )
    })?;
    options.stdin = Some(bytes.into());
    Ok(())
}

/// Applies rayshade `-P` arguments with
/// [`PreprocessOptions::apply_cpp_args`] and returns those that could not be
/// used: the ones it did not understand, and `-D`/`-U` whose name is not a
/// macro name (those are taken out again).
fn apply_cpp_args(options: &mut PreprocessOptions, args: &str) -> Vec<String> {
    let before = options.macros.len();
    let mut unused = options.apply_cpp_args(args);
    let added = options.macros.split_off(before);
    for m in added {
        if is_valid(&m) {
            options.macros.push(m);
        } else {
            unused.push(match m {
                MacroOption::Define { name, value: None } => format!("-D{name}"),
                MacroOption::Define {
                    name,
                    value: Some(v),
                } => format!("-D{name}={v}"),
                MacroOption::Undefine(name) => format!("-U{name}"),
            });
        }
    }
    unused
}

/// Whether a macro option names a macro: `NAME` (or `NAME(PARAMS)` for a
/// function-like definition), as cpp requires.
fn is_valid(m: &MacroOption) -> bool {
    match m {
        MacroOption::Define { name, .. } => match name.split_once('(') {
            Some((base, params)) => {
                is_identifier(base)
                    && params.strip_suffix(')').is_some_and(|p| {
                        p.trim().is_empty()
                            || p.split(',')
                                .all(|a| is_identifier(a.trim()) || a.trim() == "...")
                    })
            }
            None => is_identifier(name),
        },
        MacroOption::Undefine(name) => is_identifier(name),
    }
}

/// The `NAME` part of a `NAME=VALUE` option.
fn name_part(text: &str) -> &str {
    text.split_once('=').map_or(text, |(n, _)| n)
}

/// A C identifier: a letter or `_`, then letters, digits or `_`.
fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn define(name: &str, value: Option<&str>) -> MacroOption {
        MacroOption::Define {
            name: name.into(),
            value: value.map(Into::into),
        }
    }

    #[test]
    fn cpp_args_define_undefine_include() {
        let mut o = PreprocessOptions::default();
        let unused = apply_cpp_args(&mut o, "-DA -DB=2 -D C=x.mtv -UA -Iinc -I other -P -C");
        assert_eq!(
            o.macros,
            vec![
                define("A", None),
                define("B", Some("2")),
                define("C", Some("x.mtv")),
                MacroOption::Undefine("A".into()),
            ]
        );
        assert_eq!(
            o.include_dirs,
            vec![PathBuf::from("inc"), PathBuf::from("other")]
        );
        assert_eq!(unused, vec!["-P", "-C"]);
    }

    #[test]
    fn cpp_args_quotes_and_bad_names() {
        let mut o = PreprocessOptions::default();
        let unused = apply_cpp_args(&mut o, r#"'-DS="a b"' -D1X -U -D"#);
        assert_eq!(o.macros, vec![define("S", Some("\"a b\""))]);
        // `-U -D`: the -U takes `-D` as its name, which is not one.
        assert_eq!(unused, vec!["-D1X", "-U-D"]);
    }

    #[test]
    fn function_like_defines() {
        assert!(is_valid(&MacroOption::parse_define("F(x,y)=x+y")));
        assert!(is_valid(&MacroOption::parse_define("G()")));
        assert!(!is_valid(&MacroOption::parse_define("F(x")));
        assert!(!is_valid(&MacroOption::parse_define("=1")));
    }

    /// A command with only the input options, as every subcommand has them.
    #[derive(clap::Parser, Debug)]
    struct Probe {
        #[command(flatten)]
        input: InputArgs,
    }

    fn options(args: &[&str]) -> InputOptions {
        use clap::{CommandFactory, FromArgMatches};
        let matches = Probe::command()
            .try_get_matches_from(std::iter::once("probe").chain(args.iter().copied()))
            .expect("valid arguments");
        let probe = Probe::from_arg_matches(&matches).expect("matches");
        probe.input.to_options(&matches)
    }

    #[test]
    fn command_line_order_is_kept_across_options() {
        let o = options(&[
            "--define",
            "A=1",
            "-P",
            "-UA -DB",
            "--undefine",
            "B",
            "-I",
            "x",
            "-P",
            "-Iy -DC",
            "--define",
            "D",
            "--include-dir",
            "z",
        ]);
        assert!(o.diagnostics.is_empty(), "{:?}", o.diagnostics);
        assert_eq!(
            o.preprocess.macros,
            vec![
                define("A", Some("1")),
                MacroOption::Undefine("A".into()),
                define("B", None),
                MacroOption::Undefine("B".into()),
                define("C", None),
                define("D", None),
            ]
        );
        let dirs: Vec<_> = o
            .preprocess
            .include_dirs
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        assert_eq!(dirs, ["x", "y", "z"]);
        assert!(o.preprocess.enabled);
        assert!(!options(&["-u"]).preprocess.enabled);
    }

    #[test]
    fn ignored_cpp_args_are_warnings_bad_names_errors() {
        let o = options(&["-P", "-C -DX"]);
        assert_eq!(o.diagnostics.len(), 1);
        assert_eq!(o.diagnostics[0].severity, Severity::Warning);
        assert!(!o.has_errors());
        let o = options(&["--define", "9=1"]);
        assert!(o.has_errors());
        assert_eq!(o.diagnostics[0].code, codes::INVALID_MACRO_OPTION);
    }
}
