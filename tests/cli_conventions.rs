//! The conventions users know from other command-line tools: a mistyped
//! subcommand gets "did you mean", `-V`/`--version`, help with examples,
//! shell completions, manual pages, `--color` and `NO_COLOR`.

use std::collections::BTreeSet;
use std::process::Command;

use crate::common::{blessing, fresh_dir, on_a_terminal, root, run_in};

/// The subcommands, as `rayshade --help` lists them (without `help`).
fn subcommands() -> Vec<String> {
    let help = run_in(&root(), &["--help"]).stdout;
    let commands = help
        .split("Commands:\n")
        .nth(1)
        .expect("a Commands section")
        .split("\n\n")
        .next()
        .unwrap_or_default();
    commands
        .lines()
        // A subcommand's line starts with two spaces and its name; wrapped
        // descriptions are indented further.
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn the_subcommands_are_listed() {
    let names = subcommands();
    for expected in [
        "check",
        "lint",
        "render",
        "convert",
        "verify",
        "assemble",
        "fmt",
        "info",
        "completions",
        "man",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
}

/// `rayshade SUB --help` shows the subcommand's whole description, exit
/// statuses included, not only the one line `rayshade --help` lists (a doc
/// comment on the subcommand's variant used to replace it).
#[test]
fn every_subcommand_help_says_its_exit_statuses() {
    for sub in [
        "check", "lint", "render", "convert", "verify", "assemble", "fmt", "info",
    ] {
        let long = run_in(&root(), &[sub, "--help"]);
        assert_eq!(long.status, 0, "{sub} --help");
        assert!(
            long.stdout.contains("Exit status"),
            "`rayshade {sub} --help` says its exit statuses:\n{}",
            long.stdout
        );
        // The first words: the two texts wrap at different columns.
        let short = run_in(&root(), &[sub, "-h"]).stdout;
        let words: Vec<&str> = short.split_whitespace().take(5).collect();
        let summary = words.join(" ");
        let listing = run_in(&root(), &["--help"]).stdout;
        let listing: Vec<&str> = listing.split_whitespace().collect();
        assert!(
            listing.join(" ").contains(&summary),
            "`rayshade --help` lists {sub} with its summary `{summary}`"
        );
    }
}

#[test]
fn a_mistyped_subcommand_gets_did_you_mean() {
    let dir = fresh_dir("conventions-typo");
    for (args, meant) in [
        (&["chek", "x.ray"][..], "rayshade check x.ray"),
        (&["lnt"], "rayshade lint"),
        (
            &["rendr", "-R", "8", "8", "a.ray"],
            "rayshade render -R 8 8 a.ray",
        ),
        (
            &["conver", "a.ray", "a.glb"],
            "rayshade convert a.ray a.glb",
        ),
        (&["fnt", "."], "rayshade fmt ."),
    ] {
        let run = run_in(&dir, args);
        assert_eq!(run.status, 2, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains(&format!("did you mean `{meant}`?")),
            "{args:?}: {}",
            run.stderr
        );
        assert!(
            run.stderr.contains("is not a subcommand, nor a scene file"),
            "{}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "nothing rendered for {args:?}");
    }
    // A word close to nothing: no suggestion, but still not the renderer's
    // "unexpected argument".
    let run = run_in(&dir, &["frobnicate", "x.ray"]);
    assert_eq!(run.status, 2);
    assert!(!run.stderr.contains("did you mean"), "{}", run.stderr);
    assert!(
        run.stderr.contains("the subcommands are `check`"),
        "{}",
        run.stderr
    );
    // `man` takes subcommand names too.
    let run = run_in(&dir, &["man", "chek"]);
    assert_eq!(run.status, 2);
    assert!(
        run.stderr.contains("did you mean `rayshade man check`?"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_file_named_like_a_typo_is_rendered_and_a_missing_scene_is_reported() {
    let dir = fresh_dir("conventions-file");
    std::fs::write(dir.join("lnt"), "sphere 1 0 0 0\n").expect("write");
    let run = run_in(&dir, &["lnt", "-q", "-R", "4", "4"]);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(run.stdout_bytes.starts_with(b"4 4\n"));
    // A scene file that does not exist: the renderer says it cannot read it.
    let run = run_in(&dir, &["missing.ray"]);
    assert_eq!(run.status, 2);
    assert!(
        run.stderr.contains("cannot read `missing.ray`"),
        "{}",
        run.stderr
    );
}

#[test]
fn help_says_which_command_line_is_the_dropin() {
    let help = run_in(&root(), &["--help"]);
    assert_eq!(help.status, 0);
    assert!(
        help.stdout
            .contains("rayshade [RENDER OPTIONS] [SCENE]    (the drop-in renderer)"),
        "{}",
        help.stdout
    );
    assert!(
        help.stdout.contains("`rayshade [options] scene.ray`"),
        "{}",
        help.stdout
    );
    // `-V, --version` is listed and works.
    assert!(help.stdout.contains("-V, --version"));
    let version = run_in(&root(), &["-V"]);
    assert_eq!(version.status, 0, "{}", version.stderr);
    assert!(
        version.stdout.starts_with("rayshade "),
        "{}",
        version.stdout
    );
    // The drop-in's own help names itself and has examples.
    let dropin = run_in(&root(), &["-q", "--help"]);
    assert_eq!(dropin.status, 0, "{}", dropin.stderr);
    assert!(
        dropin.stdout.contains("The drop-in renderer"),
        "{}",
        dropin.stdout
    );
    assert!(
        dropin.stdout.contains("Usage: rayshade [OPTIONS] [SCENE]"),
        "{}",
        dropin.stdout
    );
    assert!(
        dropin.stdout.contains("-V, --report-file <FILE>"),
        "{}",
        dropin.stdout
    );
    assert!(dropin.stdout.contains("Examples:"), "{}", dropin.stdout);
}

/// The options (`-X`, `--long`) an example command line gives rayshade:
/// up to a pipe or a redirection.
fn options_of(example: &str) -> Vec<&str> {
    example
        .split_whitespace()
        .take_while(|w| !matches!(*w, "|" | "<" | ">" | ">>"))
        .filter(|w| w.starts_with('-') && *w != "-")
        .collect()
}

#[test]
fn every_help_has_examples_that_use_its_own_options() {
    let mut helps = vec![("rayshade".to_string(), run_in(&root(), &["--help"]).stdout)];
    for sub in subcommands() {
        let run = run_in(&root(), &[&sub, "--help"]);
        assert_eq!(run.status, 0, "{sub} --help");
        helps.push((sub, run.stdout));
    }
    helps.push((
        "the drop-in".into(),
        run_in(&root(), &["-q", "--help"]).stdout,
    ));
    // The drop-in takes render's options.
    let render_help = helps
        .iter()
        .find(|(n, _)| n == "render")
        .map(|(_, h)| h.clone())
        .expect("render");
    for (name, help) in &helps {
        let examples = help
            .split("Examples:\n")
            .nth(1)
            .unwrap_or_else(|| panic!("{name} --help has no examples:\n{help}"));
        let lines: Vec<&str> = examples
            .lines()
            .map(str::trim)
            .filter(|l| l.starts_with("rayshade "))
            .collect();
        assert!(!lines.is_empty(), "{name}: no example lines");
        for line in lines {
            let words: Vec<&str> = line.split_whitespace().collect();
            let own = words.get(1) == Some(&name.as_str());
            let dropin = words.get(1).is_some_and(|w| w.starts_with('-'));
            let known = if name == "rayshade" || own {
                match words.get(1) {
                    Some(sub) if !sub.starts_with('-') => helps
                        .iter()
                        .find(|(n, _)| n == sub)
                        .map(|(_, h)| h.as_str()),
                    _ => Some(render_help.as_str()),
                }
            } else if dropin {
                Some(render_help.as_str())
            } else {
                None
            };
            let Some(options_help) = known else {
                panic!("{name}: the example `{line}` is not a command of its own");
            };
            for option in options_of(line) {
                let listed = if option.starts_with("--") {
                    options_help.contains(&format!("{option} "))
                        || options_help.contains(&format!("{option}\n"))
                } else {
                    options_help.contains(&format!("{option},"))
                        || options_help.contains(&format!("{option} "))
                };
                assert!(
                    listed,
                    "{name}: `{line}` uses {option}, which its help does not list"
                );
            }
        }
    }
}

#[test]
fn bash_completions_parse_and_complete_subcommands_and_values() {
    let dir = fresh_dir("conventions-completions");
    let run = run_in(&dir, &["completions", "bash"]);
    assert_eq!(run.status, 0, "{}", run.stderr);
    let script = dir.join("rayshade.bash");
    std::fs::write(&script, &run.stdout).expect("write");
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .expect("bash");
    assert!(
        syntax.status.success(),
        "bash rejects the script: {}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    // What bash offers after `rayshade ` and after `rayshade lint --format `.
    let complete = |words: &str, cword: usize, cur: &str, prev: &str| -> BTreeSet<String> {
        let program = format!(
            "source '{}'; COMP_WORDS=({words}); COMP_CWORD={cword}; \
             _rayshade rayshade '{cur}' '{prev}'; printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            script.display()
        );
        let o = Command::new("bash")
            .args(["-c", &program])
            .output()
            .expect("bash");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(str::to_string)
            .collect()
    };
    let first = complete("rayshade ''", 1, "", "rayshade");
    for sub in subcommands() {
        assert!(first.contains(&sub), "{sub} is completed: {first:?}");
    }
    let formats = complete("rayshade lint --format ''", 3, "", "--format");
    let expected: BTreeSet<String> = ["human", "json", "sarif", "github"]
        .map(String::from)
        .into();
    assert_eq!(formats, expected);
}

#[test]
fn completions_for_the_other_shells() {
    let dir = fresh_dir("conventions-shells");
    for (shell, marker, checker) in [
        ("zsh", "#compdef rayshade", Some(("zsh", "-n"))),
        (
            "fish",
            "complete -c rayshade",
            Some(("fish", "--no-execute")),
        ),
        ("powershell", "Register-ArgumentCompleter", None),
        ("elvish", "edit:completion:arg-completer[rayshade]", None),
    ] {
        let run = run_in(&dir, &["completions", shell]);
        assert_eq!(run.status, 0, "{shell}: {}", run.stderr);
        assert!(
            run.stdout.contains(marker),
            "{shell}: {}",
            &run.stdout[..200.min(run.stdout.len())]
        );
        for sub in subcommands() {
            assert!(run.stdout.contains(&sub), "{shell} completes {sub}");
        }
        // The shell itself checks the script where it is installed (they
        // are not installed for this test).
        let Some((program, flag)) = checker else {
            continue;
        };
        let script = dir.join(format!("rayshade.{shell}"));
        std::fs::write(&script, &run.stdout).expect("write");
        match Command::new(program).arg(flag).arg(&script).output() {
            Ok(o) => assert!(
                o.status.success(),
                "{shell} rejects the script: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(_) => eprintln!("{program} is not installed: its script is not parsed"),
        }
    }
    let run = run_in(&dir, &["completions", "tcsh"]);
    assert_eq!(run.status, 2, "an unknown shell is a usage error");
}

/// The manual pages `rayshade man` prints: (file name, roff).
fn man_pages() -> Vec<(String, String)> {
    let mut pages = Vec::new();
    let top = run_in(&root(), &["man"]);
    assert_eq!(top.status, 0, "{}", top.stderr);
    pages.push(("rayshade.1".to_string(), top.stdout));
    for sub in subcommands() {
        let run = run_in(&root(), &["man", &sub]);
        assert_eq!(run.status, 0, "man {sub}: {}", run.stderr);
        pages.push((format!("rayshade-{sub}.1"), run.stdout));
    }
    pages
}

#[test]
fn man_pages_in_docs_are_fresh() {
    let dir = root().join("docs/man");
    let pages = man_pages();
    if blessing() {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("docs/man");
        for (name, roff) in &pages {
            std::fs::write(dir.join(name), roff).expect("write a page");
        }
        return;
    }
    let on_disk: BTreeSet<String> = std::fs::read_dir(&dir)
        .expect("docs/man exists: run `RAYSHADE_BLESS=1 cargo test --release man_pages`")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = pages.iter().map(|(n, _)| n.clone()).collect();
    assert_eq!(
        on_disk, expected,
        "docs/man has a page per subcommand, no other"
    );
    for (name, roff) in &pages {
        let committed = std::fs::read_to_string(dir.join(name)).unwrap_or_default();
        assert!(
            committed == *roff,
            "docs/man/{name} is stale: run `RAYSHADE_BLESS=1 cargo test --release man_pages`"
        );
    }
}

#[test]
fn man_pages_are_valid_roff_with_the_examples() {
    for (name, roff) in man_pages() {
        assert!(roff.starts_with(".ie"), "{name}");
        assert!(roff.contains(".SH NAME"), "{name}");
        assert!(roff.contains("Examples:"), "{name} shows the examples");
        // groff (with preconv for UTF-8) reads it without a warning.
        let mut child = match Command::new("groff")
            .args(["-k", "-man", "-Tutf8", "-ww", "-z"])
            .stdin(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
        {
            Ok(c) => c,
            Err(_) => {
                eprintln!("groff is not installed: {name} is not typeset");
                continue;
            }
        };
        {
            use std::io::Write;
            let mut stdin = child.stdin.take().expect("stdin");
            stdin.write_all(roff.as_bytes()).expect("feed groff");
        }
        let o = child.wait_with_output().expect("groff");
        let warnings = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success() && warnings.is_empty(),
            "{name}: {warnings}"
        );
    }
}

/// Whether `text` has an SGR sequence (`ESC [ … m`): colour or bold.
/// Other escapes (a progress bar clearing its line) are not colour, and
/// NO_COLOR does not forbid them.
fn has_colour(text: &str) -> bool {
    text.split('\u{1b}').skip(1).any(|rest| {
        rest.strip_prefix('[').is_some_and(|params| {
            let end = params
                .find(|c: char| !(c.is_ascii_digit() || c == ';'))
                .unwrap_or(params.len());
            params[end..].starts_with('m')
        })
    })
}

#[test]
fn color_follows_the_option_and_no_color_in_every_subcommand() {
    let dir = fresh_dir("conventions-color");
    let bin = env!("CARGO_BIN_EXE_rayshade");
    let scene = root().join("tests/in/check/errors.ray");
    let scene = scene.to_str().expect("UTF-8 path");
    let out = dir.join("x.glb");
    let out = out.to_str().expect("UTF-8 path");
    for sub in [
        vec!["check"],
        vec!["lint"],
        vec!["render"],
        vec!["convert"],
        vec!["verify"],
        vec!["fmt", "--expand"],
    ] {
        let mut args = sub.clone();
        args.push(scene);
        if sub[0] == "convert" {
            args.push(out);
        }
        let shown = args.join(" ");
        let with = |color: &'static str| {
            let mut a = args.clone();
            a.insert(1, color);
            a.insert(1, "--color");
            a
        };
        // Through a pipe: only `always` colours.
        let always = run_in(&dir, &with("always"));
        assert!(has_colour(&always.stderr), "{shown} --color always");
        let never = run_in(&dir, &with("never"));
        assert!(
            !has_colour(&never.stderr) && never.stderr.contains("RS0"),
            "{shown}"
        );
        let auto = run_in(&dir, &args);
        assert!(!has_colour(&auto.stderr), "{shown}: a pipe gets no colour");
        // On a terminal: colour unless NO_COLOR or --color never; an
        // explicit --color always wins over NO_COLOR.
        let command = |a: &[&str]| format!("'{bin}' {}", a.join(" "));
        let tty = on_a_terminal(&command(&args), false);
        assert!(
            tty.contains("RS0") && has_colour(&tty),
            "{shown} on a terminal"
        );
        let no_color = on_a_terminal(&command(&args), true);
        assert!(
            no_color.contains("RS0") && !has_colour(&no_color),
            "{shown} NO_COLOR"
        );
        let never = on_a_terminal(&command(&with("never")), false);
        assert!(
            never.contains("RS0") && !has_colour(&never),
            "{shown} never"
        );
        let forced = on_a_terminal(&command(&with("always")), true);
        assert!(has_colour(&forced), "{shown}: --color always over NO_COLOR");
    }
}
