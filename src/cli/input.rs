//! Input options shared by every subcommand: how scene files are read
//! (preprocessor macros, include directories, `-P`, `-u`).
//!
//! The same [`InputArgs`] is flattened into each subcommand so that
//! `rayshade check`, `lint`, `convert` and `render` read a scene the same
//! way. None of them takes `-D`: in rayshade that is the ray depth.

use std::path::PathBuf;

use clap::{ArgMatches, Args};
use rayshade::diagnostic::{codes, Diagnostic, Severity};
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
    pub fn to_options(&self, matches: &ArgMatches) -> InputOptions {
        let mut events: Vec<(usize, Event<'_>)> = Vec::new();
        let indices = |id: &str| -> Vec<usize> {
            matches
                .indices_of(id)
                .map(|i| i.collect())
                .unwrap_or_default()
        };
        // Fall back to the list order when an index is missing (options
        // built in code rather than parsed): still deterministic.
        let at = |list: &[usize], i: usize| list.get(i).copied().unwrap_or(usize::MAX);
        let di = indices("define");
        events.extend(
            self.define
                .iter()
                .enumerate()
                .map(|(i, d)| (at(&di, i), Event::Define(d))),
        );
        let ui = indices("undefine");
        events.extend(
            self.undefine
                .iter()
                .enumerate()
                .map(|(i, u)| (at(&ui, i), Event::Undefine(u))),
        );
        let ii = indices("include_dir");
        events.extend(
            self.include_dir
                .iter()
                .enumerate()
                .map(|(i, d)| (at(&ii, i), Event::IncludeDir(d))),
        );
        let pi = indices("cpp_args");
        events.extend(
            self.cpp_args
                .iter()
                .enumerate()
                .map(|(i, p)| (at(&pi, i), Event::CppArgs(p))),
        );
        events.sort_by_key(|(i, _)| *i);

        let mut preprocess = PreprocessOptions {
            enabled: !self.no_cpp,
            ..PreprocessOptions::default()
        };
        let mut diagnostics = Vec::new();
        for (_, event) in events {
            match event {
                Event::Define(text) => match parse_define(text) {
                    Some(m) => preprocess.macros.push(m),
                    None => diagnostics.push(
                        Diagnostic::new(
                            codes::INVALID_MACRO_OPTION,
                            format!(
                                "`--define {text}`: `{}` is not a macro name",
                                name_part(text)
                            ),
                        )
                        .with_help(
                            "write `--define NAME` or `--define NAME=VALUE`; a name is a letter \
                             or `_` followed by letters, digits or `_`",
                        ),
                    ),
                },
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

/// Applies rayshade `-P` arguments (`-DNAME[=VALUE]`, `-UNAME`, `-IDIR`,
/// also with the value as the next word) to `options`, in order, and returns
/// the arguments it could not use.
///
/// Stand-in for `PreprocessOptions::apply_cpp_args`, which the preprocessor
/// will provide; the CLI calls only this function, so switching is one line.
pub fn apply_cpp_args(options: &mut PreprocessOptions, args: &str) -> Vec<String> {
    let words = split_shell_words(args);
    let mut unused = Vec::new();
    let mut words = words.into_iter();
    while let Some(word) = words.next() {
        let (flag, rest) = match word.get(..2) {
            Some(f @ ("-D" | "-U" | "-I")) => (f, &word[2..]),
            _ => {
                unused.push(word);
                continue;
            }
        };
        // cpp accepts both `-DX` and `-D X`.
        let value = if rest.is_empty() {
            match words.next() {
                Some(next) => next,
                None => {
                    unused.push(word);
                    continue;
                }
            }
        } else {
            rest.to_string()
        };
        match flag {
            "-D" => match parse_define(&value) {
                Some(m) => options.macros.push(m),
                None => unused.push(format!("-D{value}")),
            },
            "-U" if is_identifier(&value) => options.macros.push(MacroOption::Undefine(value)),
            "-U" => unused.push(format!("-U{value}")),
            _ => options.include_dirs.push(PathBuf::from(value)),
        }
    }
    unused
}

/// Parses `NAME`, `NAME=VALUE` or `NAME(PARAMS)=BODY` (cpp's `-D` forms).
fn parse_define(text: &str) -> Option<MacroOption> {
    let (name, value) = match text.split_once('=') {
        Some((n, v)) => (n, Some(v.to_string())),
        None => (text, None),
    };
    let valid = match name.split_once('(') {
        // A function-like macro: `F(a,b)`.
        Some((base, params)) => {
            is_identifier(base)
                && params.strip_suffix(')').is_some_and(|p| {
                    p.trim().is_empty()
                        || p.split(',')
                            .all(|a| is_identifier(a.trim()) || a.trim() == "...")
                })
        }
        None => is_identifier(name),
    };
    valid.then(|| MacroOption::Define {
        name: name.to_string(),
        value,
    })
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

/// Splits `-P` text into words as `sh` would (rayshade hands it to cpp
/// through `popen`): white space separates, quotes group and are removed,
/// a backslash escapes the next character outside single quotes.
fn split_shell_words(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    word.push(q);
                }
            }
            '"' => {
                in_word = true;
                while let Some(q) = chars.next() {
                    match q {
                        '"' => break,
                        '\\' => match chars.next() {
                            Some(e @ ('"' | '\\' | '$' | '`')) => word.push(e),
                            Some(e) => {
                                word.push('\\');
                                word.push(e);
                            }
                            None => word.push('\\'),
                        },
                        _ => word.push(q),
                    }
                }
            }
            '\\' => {
                in_word = true;
                if let Some(e) = chars.next() {
                    word.push(e);
                }
            }
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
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
        assert_eq!(
            parse_define("F(x,y)=x+y"),
            Some(define("F(x,y)", Some("x+y")))
        );
        assert_eq!(parse_define("F(x"), None);
        assert_eq!(parse_define("=1"), None);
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

    #[test]
    fn shell_words() {
        assert_eq!(
            split_shell_words("  a  b\\ c \"d\\\"e\" ''"),
            vec!["a", "b c", "d\"e", ""]
        );
    }
}
