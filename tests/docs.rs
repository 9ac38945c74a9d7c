//! Every command line shown in `README.md` and `docs/*.md` runs, and every relative link in them
//! points to a file (and heading) that exists.
//!
//! The convention (also in `docs/architecture.md`, "Documented commands are tested"):
//! - a command line is a line of a fenced code block tagged `sh`, one command per line, no `$`
//!   prompt; lines starting with `#` are comments; words split on spaces and simple quotes;
//! - `glint ARGS` and `cargo run --release -- ARGS` run this build's binary with `ARGS`;
//! - a trailing `# exit N` is the documented exit status of a command shown failing on purpose;
//!   every other command must exit 0;
//! - the commands of one page run in order in one fresh temporary folder holding a copy of the
//!   repository's `pipelines/`;
//! - long commands run smaller through [`SHRINK`], the one substitution table;
//! - any other program must be listed in [`OTHER_PROGRAMS`]: an external tool runs when present
//!   and is required with `GLINT_REQUIRE_TOOLS=1` (as `tests/common` does for every test), or it
//!   is not run, with the reason.
//!
//! A page added under `docs/` is picked up without changing this file.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Folders of the repository copied into each page's temporary folder (those that exist), at
/// the relative paths the docs use.
const FIXTURE_DIRS: &[&str] = &["pipelines", "scenes"];

/// How a substitution of [`SHRINK`] applies to an option.
#[derive(Clone, Copy)]
enum Mode {
    /// When given with a larger number, lower it to this one.
    Cap,
    /// As [`Mode::Cap`], and add the option when it is not given.
    CapOrAdd,
    /// Add the option when it is not given (and none of `unless` is); leave a given one.
    AddIfAbsent,
    /// Set the option to this value, given or not.
    Set,
}

/// One substitution: in `glint SUBCOMMAND …`, the option `option` gets `value` as `mode` says.
struct Shrink {
    subcommand: &'static str,
    option: &'static str,
    value: &'static str,
    mode: Mode,
    /// Options in whose presence the substitution does not apply.
    unless: &'static [&'static str],
}

const fn shrink(
    subcommand: &'static str,
    option: &'static str,
    value: &'static str,
    mode: Mode,
) -> Shrink {
    Shrink {
        subcommand,
        option,
        value,
        mode,
        unless: &[],
    }
}

/// The one table of smaller sizes, so that the whole docs test takes a few minutes at most on
/// this project's 2-core machine. What each run proves is unchanged: the command line parses,
/// its files are found and written, and it exits as documented.
const SHRINK: &[Shrink] = &[
    // 100 000 random rows → 2 000.
    shrink("sim", "--random", "2000", Mode::Cap),
    // 2 000 000 rows × 5 or 7 repetitions → 2 000 rows once.
    Shrink {
        subcommand: "bench",
        option: "--rows",
        value: "2000",
        mode: Mode::CapOrAdd,
        // A scene's render has no random rows (`--rows` conflicts with `--scene`).
        unless: &["--scene"],
    },
    shrink("bench", "--reps", "1", Mode::CapOrAdd),
    // Every n of 0..=1000 → four of them (the claims sweep fig2_cosn in full, about 10 s of CPU).
    Shrink {
        subcommand: "accuracy",
        option: "--n",
        value: "0,1,36,1000",
        mode: Mode::AddIfAbsent,
        unless: &["--claims"],
    },
    // Every input code (32.8 M rows for Fig. 2) → edges and a sample of 20 000 rows.
    shrink("stress", "--limit", "20000", Mode::CapOrAdd),
    // The default space (30 designs, 113+ n, timed) → the quick space (3), two n, short timing.
    shrink("sweep", "--space", "quick", Mode::Set),
    Shrink {
        subcommand: "sweep",
        option: "--n",
        value: "1,1000",
        mode: Mode::AddIfAbsent,
        unless: &["--exhaustive"],
    },
    shrink("sweep", "--rows", "256", Mode::CapOrAdd),
    shrink("sweep", "--reps", "1", Mode::CapOrAdd),
    // 2^18 rows checked against the general pipeline → 20 000.
    shrink("specialize", "--check-rows", "20000", Mode::CapOrAdd),
];

/// A glint option that needs an external tool.
const GLINT_TOOLS: &[(&str, &str)] = &[("--verilator", "verilator")];

/// What is done with a command line of a program other than glint.
enum Other {
    /// An external tool: run when on PATH, required with `GLINT_REQUIRE_TOOLS=1`.
    Tool,
    /// Not run, for the reason given.
    NotRun(&'static str),
}

/// Every program other than glint the docs may show, by its first words.
const OTHER_PROGRAMS: &[(&str, Other)] = &[
    ("vcd2fst", Other::Tool),
    ("fst2vcd", Other::Tool),
    ("verilator", Other::Tool),
    ("iverilog", Other::Tool),
    ("yosys", Other::Tool),
    ("parallel", Other::Tool),
    (
        "gtkwave",
        Other::NotRun(
            "a GUI; the .gtkw files it opens are loaded by GTKWave under Xvfb in tests/vcd.rs",
        ),
    ),
    (
        ".ci/run",
        Other::NotRun("runs this very test suite (and apt-get)"),
    ),
    ("cargo test", Other::NotRun("runs this very test suite")),
    (
        "cargo bench",
        Other::NotRun(
            "criterion benchmarks, minutes of timing; the same measurements run in `glint bench`",
        ),
    ),
];

/// One command line of a page.
#[derive(Debug)]
struct Shown {
    file: PathBuf,
    line: usize,
    text: String,
    words: Vec<String>,
    exit: i32,
}

/// The repository's root.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every docs/*.md, in name order.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// Splits a command line into words (spaces, `'…'` and `"…"`) and its trailing `# …` comment.
fn split(line: &str) -> Result<(Vec<String>, Option<String>), String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.get_or_insert_with(String::new).push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                word.get_or_insert_with(String::new);
            }
            (None, '#') if word.is_none() => {
                words.extend(word.take());
                return Ok((words, Some(line[i + 1..].trim().to_string())));
            }
            (None, c) if c.is_whitespace() => words.extend(word.take()),
            (None, '|' | '>' | '<' | '$' | '`' | ';' | '&' | '*' | '?') => {
                return Err(format!(
                    "`{c}` outside quotes: a documented command is one plain command"
                ))
            }
            (None, c) => word.get_or_insert_with(String::new).push(c),
        }
    }
    if quote.is_some() {
        return Err("an unclosed quote".into());
    }
    words.extend(word);
    Ok((words, None))
}

/// The command lines of one page, with their line numbers.
fn commands(file: &Path) -> Result<Vec<Shown>, String> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut shown = Vec::new();
    let mut fence: Option<String> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(rest) = trimmed.strip_prefix("```") {
            fence = match fence {
                None => Some(rest.trim().to_string()),
                Some(_) => None,
            };
            continue;
        }
        if fence.as_deref() != Some("sh") || trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let at = format!("{}:{}", file.display(), i + 1);
        let (words, comment) = split(trimmed).map_err(|e| format!("{at}: {e}: {trimmed}"))?;
        let exit = match comment.as_deref().and_then(|c| c.strip_prefix("exit ")) {
            Some(n) => n
                .trim()
                .parse()
                .map_err(|_| format!("{at}: `# exit N` needs a number: {trimmed}"))?,
            None => 0,
        };
        shown.push(Shown {
            file: file.to_path_buf(),
            line: i + 1,
            text: trimmed.to_string(),
            words,
            exit,
        });
    }
    if fence.is_some() {
        return Err(format!("{}: a code block is not closed", file.display()));
    }
    Ok(shown)
}

/// The glint arguments of a command line, if it runs glint.
fn glint_args(words: &[String]) -> Option<Vec<String>> {
    let cargo_run = ["cargo", "run", "--release", "--"];
    if words.first().is_some_and(|w| w == "glint") {
        Some(words[1..].to_vec())
    } else if words.len() >= cargo_run.len() && words[..cargo_run.len()] == cargo_run {
        Some(words[cargo_run.len()..].to_vec())
    } else {
        None
    }
}

/// `args` with [`SHRINK`] applied.
fn shrunk(args: &[String]) -> Vec<String> {
    let mut args = args.to_vec();
    // The subcommand is the first word that is not an option (`export` has its own below it).
    let Some(sub) = args.iter().find(|a| !a.starts_with('-')).cloned() else {
        return args;
    };
    for rule in SHRINK.iter().filter(|r| r.subcommand == sub) {
        if rule.unless.iter().any(|u| args.iter().any(|a| a == u)) {
            continue;
        }
        let at = args.iter().position(|a| a == rule.option);
        match (at, rule.mode) {
            (Some(i), Mode::Cap | Mode::CapOrAdd) => {
                let given: Option<f64> = args.get(i + 1).and_then(|v| v.parse().ok());
                let cap: f64 = rule.value.parse().expect("a cap is a number");
                if given.is_some_and(|g| g > cap) {
                    args[i + 1] = rule.value.to_string();
                }
            }
            (Some(i), Mode::Set) => args[i + 1] = rule.value.to_string(),
            (Some(_), Mode::AddIfAbsent) | (None, Mode::Cap) => {}
            (None, Mode::CapOrAdd | Mode::AddIfAbsent | Mode::Set) => {
                args.push(rule.option.to_string());
                args.push(rule.value.to_string());
            }
        }
    }
    args
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// A fresh folder for one page's commands, with the fixtures copied in.
fn page_dir(page: &Path) -> common::Scratch {
    let stem = page.file_stem().unwrap().to_string_lossy();
    let dir = common::temp_dir(&format!("docs-{stem}"));
    for fixture in FIXTURE_DIRS {
        let from = root().join(fixture);
        if from.is_dir() {
            copy_dir(&from, &dir.join(fixture));
        }
    }
    dir
}

/// Runs one command line in `dir`; `Err` says why it failed, `Ok(None)` that it ran as
/// documented, `Ok(Some(reason))` that it was not run.
fn run(shown: &Shown, dir: &Path) -> Result<Option<String>, String> {
    let at = format!("{}:{}: `{}`", shown.file.display(), shown.line, shown.text);
    let (mut command, what) = if let Some(args) = glint_args(&shown.words) {
        for (option, tool) in GLINT_TOOLS {
            if args.iter().any(|a| a == option) && common::tool(tool).is_none() {
                return Ok(Some(format!("`{tool}` is not on PATH")));
            }
        }
        let args = shrunk(&args);
        let mut command = Command::new(env!("CARGO_BIN_EXE_glint"));
        command.args(&args);
        (command, format!("glint {}", args.join(" ")))
    } else {
        let Some((name, other)) = OTHER_PROGRAMS.iter().find(|(name, _)| {
            let first: Vec<&str> = name.split(' ').collect();
            shown.words.len() >= first.len()
                && shown.words[..first.len()]
                    .iter()
                    .zip(&first)
                    .all(|(a, b)| a == b)
        }) else {
            return Err(format!(
                "{at}: not a glint command and not in OTHER_PROGRAMS of tests/docs.rs"
            ));
        };
        match other {
            Other::NotRun(reason) => return Ok(Some(format!("`{name}` is not run: {reason}"))),
            Other::Tool => {
                let Some(path) = common::tool(name) else {
                    return Ok(Some(format!("`{name}` is not on PATH")));
                };
                let mut command = Command::new(path);
                command.args(&shown.words[1..]);
                // A `glint` that the tool runs (`parallel glint …`) is this build's.
                let bin = Path::new(env!("CARGO_BIN_EXE_glint")).parent().unwrap();
                let paths = std::env::var_os("PATH").unwrap_or_default();
                let paths = std::iter::once(bin.to_path_buf()).chain(std::env::split_paths(&paths));
                command.env("PATH", std::env::join_paths(paths).unwrap());
                (command, shown.words.join(" "))
            }
        }
    };
    let out = command
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("{at}: cannot run: {e}"))?;
    let code = out.status.code().unwrap_or(-1);
    if code == shown.exit {
        Ok(None)
    } else {
        Err(format!(
            "{at}: ran `{what}` in {}: exit status {code}, documented {}\nstderr:\n{}",
            dir.display(),
            shown.exit,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

#[test]
fn every_documented_command_runs() {
    let started = std::time::Instant::now();
    let mut failures = Vec::new();
    let mut ran = 0;
    for page in pages() {
        let shown = match commands(&page) {
            Ok(shown) => shown,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        if shown.is_empty() {
            continue;
        }
        let dir = page_dir(&page);
        for command in &shown {
            match run(command, &dir) {
                Ok(None) => ran += 1,
                Ok(Some(reason)) => eprintln!(
                    "skipped {}:{}: {reason}",
                    command.file.display(),
                    command.line
                ),
                Err(e) => failures.push(e),
            }
        }
        if failures.is_empty() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
    eprintln!("{ran} documented commands ran in {:.1?}", started.elapsed());
    assert!(ran >= 20, "only {ran} documented commands found");
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, other punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => {
                Some(c.to_lowercase().next().unwrap())
            }
            _ => None,
        })
        .collect()
}

/// The anchors of a Markdown file's headings (outside code blocks).
fn anchors(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut in_code = false;
    let mut found = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            found.push(anchor(line.trim_start_matches('#')));
        }
    }
    found
}

/// The targets of the `[text](target)` links of a Markdown text, outside code blocks.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut in_code = false;
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            found.push((i + 1, after[..end].to_string()));
            rest = &after[end..];
        }
    }
    found
}

#[test]
fn every_relative_link_points_to_a_file() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages().into_iter().chain([root().join("CHANGELOG.md")]) {
        let text = std::fs::read_to_string(&page).unwrap();
        for (line, target) in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (path, fragment) = match target.split_once('#') {
                Some((p, f)) => (p, Some(f)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(path)
            };
            checked += 1;
            let at = format!("{}:{line}: ({target})", page.display());
            if !file.exists() {
                broken.push(format!("{at}: no file {}", file.display()));
            } else if let Some(fragment) = fragment {
                if file.extension().is_some_and(|e| e == "md")
                    && !anchors(&file).iter().any(|a| a == fragment)
                {
                    broken.push(format!(
                        "{at}: no heading #{fragment} in {}",
                        file.display()
                    ));
                }
            }
        }
    }
    assert!(checked >= 20, "only {checked} links found");
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}

#[test]
fn the_convention_is_read_as_documented() {
    let words = |line: &str| split(line).unwrap();
    assert_eq!(
        words("glint sim --vcd-signals 'cos,n,*.q' --json # exit 1"),
        (
            ["glint", "sim", "--vcd-signals", "cos,n,*.q", "--json"]
                .map(String::from)
                .to_vec(),
            Some("exit 1".to_string())
        )
    );
    assert_eq!(words("yosys -p \"synth; stat\" a.v").0.len(), 4);
    assert!(split("glint sim | head").is_err());
    assert!(split("glint sim 'open").is_err());
    let args = |line: &str| shrunk(&glint_args(&words(line).0).unwrap());
    assert_eq!(
        args("cargo run --release -- sim --random 100000").join(" "),
        "sim --random 2000"
    );
    assert_eq!(args("glint sim --random 200").join(" "), "sim --random 200");
    assert_eq!(
        args("glint bench --reps 7 --json").join(" "),
        "bench --reps 1 --json --rows 2000"
    );
    assert_eq!(
        args("glint accuracy fig2_onepct --plot plots/").join(" "),
        "accuracy fig2_onepct --plot plots/ --n 0,1,36,1000"
    );
    assert_eq!(
        args("glint accuracy --claims").join(" "),
        "accuracy --claims"
    );
    assert_eq!(
        args("glint sweep --space full --exhaustive").join(" "),
        "sweep --space quick --exhaustive --rows 256 --reps 1"
    );
    let unlisted = Shown {
        file: PathBuf::from("page.md"),
        line: 1,
        text: "ls pipelines".into(),
        words: words("ls pipelines").0,
        exit: 0,
    };
    let err = run(&unlisted, &root()).unwrap_err();
    assert!(err.contains("not in OTHER_PROGRAMS"), "{err}");
    let failing = Shown {
        text: "glint check no_such_pipeline".into(),
        words: words("glint check no_such_pipeline").0,
        ..unlisted
    };
    assert!(run(&failing, &root())
        .unwrap_err()
        .contains("exit status 1, documented 0"));
    let documented = Shown { exit: 1, ..failing };
    assert_eq!(run(&documented, &root()), Ok(None));
    assert_eq!(anchor(" `glint export rom`"), "glint-export-rom");
    assert_eq!(anchor(" The paper's claims"), "the-papers-claims");
    assert_eq!(anchor(" Bad input, and outputs"), "bad-input-and-outputs");
}
