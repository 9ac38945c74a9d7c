//! The fixture corpora under `tests/fixtures/`: `good/` (valid pipelines other tests load),
//! `bad/` (one validation error each), `nasty/` (hostile files: accepted or rejected, never a
//! panic) and `stress/` (pipelines broken on purpose for `glint stress`, tested in stress.rs).
//!
//! One convention for expected outcomes: each of `bad/` and `nasty/` holds a file `EXPECTED`
//! with one line per fixture, `<file><TAB><the exact error glint gives>` (or `ok` where the file
//! loads). A `.ron` is loaded as a pipeline, a `.csv` parsed as a stimulus of `good/small.ron`.
//! `GLINT_BLESS=1 cargo test --test fixtures` rewrites both files from what glint now says.

use glint::netlist;
use glint::stimulus::parse_csv;

const ROOT: &str = "tests/fixtures";

/// What glint says about one fixture: `ok`, or its error (one line, naming the file).
fn outcome(path: &str) -> String {
    let result = if path.ends_with(".csv") {
        let small = netlist::load(&format!("{ROOT}/good/small.ron")).unwrap();
        let bytes = std::fs::read(path).unwrap();
        parse_csv(&String::from_utf8_lossy(&bytes), path, &small, false).map(|_| ())
    } else {
        netlist::load(path).map(|_| ())
    };
    match result {
        Ok(()) => "ok".into(),
        Err(e) => {
            let message = e.to_string();
            assert!(!message.contains('\n'), "one line: {message}");
            assert!(message.starts_with(path), "names its file: {message}");
            message
        }
    }
}

/// Checks a folder's fixtures against its `EXPECTED`; returns the outcomes by file.
fn check_folder(folder: &str, at_least: usize) -> Vec<(String, String)> {
    let dir = format!("{ROOT}/{folder}");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".ron") || f.ends_with(".csv"))
        .collect();
    files.sort();
    assert!(files.len() >= at_least, "{dir} shrank to {}", files.len());
    let outcomes: Vec<(String, String)> = files
        .iter()
        .map(|f| (f.clone(), outcome(&format!("{dir}/{f}"))))
        .collect();
    let actual: String = outcomes
        .iter()
        .map(|(f, o)| format!("{f}\t{o}\n"))
        .collect();
    let expected_path = format!("{dir}/EXPECTED");
    if std::env::var("GLINT_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&expected_path, &actual).unwrap();
        return outcomes;
    }
    let expected = std::fs::read_to_string(&expected_path).unwrap();
    for (want, got) in expected.lines().zip(actual.lines()) {
        assert_eq!(got, want, "{expected_path}");
    }
    assert_eq!(
        expected.lines().count(),
        actual.lines().count(),
        "{expected_path}: files added or removed: bless"
    );
    outcomes
}

#[test]
fn every_bad_netlist_gives_its_error() {
    for (file, outcome) in check_folder("bad", 25) {
        assert_ne!(outcome, "ok", "{file} must fail");
    }
}

#[test]
fn the_nasty_corpus_gives_its_expected_results() {
    check_folder("nasty", 30);
}
