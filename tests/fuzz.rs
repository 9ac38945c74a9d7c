//! Hostile input never crashes glint: random bytes and random mutations of valid pipelines and
//! stimuli (the corpus of nasty files is checked in tests/fixtures.rs). Every input is accepted
//! or rejected with an error naming its file; none may panic or hang.

use glint::netlist::{self, load_source, Netlist, PipelineSource};
use glint::stimulus::parse_csv;
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// Far beyond anything a few kilobytes of input may take; only a hang trips it.
const HANG: Duration = Duration::from_secs(20);

fn small() -> Netlist {
    netlist::load("tests/fixtures/good/small.ron").unwrap()
}

/// Loads text as a pipeline; an error must name the file.
fn load_text(text: &str) {
    let start = Instant::now();
    if let Err(e) = load_source(text, &PipelineSource::Text("fuzz.ron".into())) {
        assert!(e.to_string().starts_with("fuzz.ron"), "{e}");
    }
    assert!(start.elapsed() < HANG, "hang on {text:?}");
}

fn seeds() -> Vec<String> {
    let mut texts: Vec<String> = glint::builtin::BUILTINS
        .iter()
        .map(|b| b.text.to_string())
        .collect();
    texts.push(std::fs::read_to_string("tests/fixtures/good/small.ron").unwrap());
    texts
}

/// Fragments that steer mutations into the parser's and elaborator's corners.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "name",
    "Mul",
    "Rom",
    "Instance",
    "-",
    "0",
    "-1",
    "4294967295",
    "18446744073709551616",
    "1e308",
    "NaN",
    "inf",
    "\"s64.64\"",
    "\"u64.0\"",
    "\"u0.0\"",
    "\"s-64.64\"",
    "/*",
    "*/",
    "//",
    "\n",
    "\\",
    "r#\"",
    "Some(",
    "None",
    "\"x\"",
    "\"in_valid\"",
    "'",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize, usize),
    Duplicate(usize, usize),
    Insert(usize, usize),
    Flip(usize, u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, n)| Mutation::Delete(at, n)),
        (any::<usize>(), 1usize..200).prop_map(|(at, n)| Mutation::Duplicate(at, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, t)| Mutation::Insert(at, t)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Mutation::Flip(at, b)),
    ]
}

fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Delete(at, n) => {
                let at = at % len;
                bytes.drain(at..(at + n).min(bytes.len()));
            }
            Mutation::Duplicate(at, n) => {
                let at = at % len;
                let piece: Vec<u8> = bytes[at..(at + n).min(bytes.len())].to_vec();
                bytes.splice(at..at, piece);
            }
            Mutation::Insert(at, t) => {
                let at = at % (bytes.len() + 1);
                bytes.splice(at..at, TOKENS[t].bytes());
            }
            Mutation::Flip(at, b) => {
                if !bytes.is_empty() {
                    let at = at % bytes.len();
                    bytes[at] = b;
                }
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_crash_the_loader(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        load_text(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn mutated_pipelines_never_crash_the_loader(seed in 0usize..3, mutations in proptest::collection::vec(mutation(), 1..6)) {
        let seeds = seeds();
        load_text(&mutate(&seeds[seed % seeds.len()], &mutations));
    }

    #[test]
    fn mutated_stimuli_never_crash_the_reader(mutations in proptest::collection::vec(mutation(), 1..6), bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let net = small();
        let valid = "x,k,valid\n-0.5,1,1\n7.99,3,0\n-8,0,1\n0.125,2,1\n";
        for text in [mutate(valid, &mutations), String::from_utf8_lossy(&bytes).into_owned()] {
            for clamp in [false, true] {
                if let Err(e) = parse_csv(&text, "fuzz.csv", &net, clamp) {
                    prop_assert!(e.to_string().starts_with("fuzz.csv"), "{}", e);
                }
            }
        }
    }
}
