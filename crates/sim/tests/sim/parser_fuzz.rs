//! The scenario parser never panics: arbitrary bytes, truncated files, and
//! well-typed-but-wrong scenarios (the paper's file with one value replaced
//! by a hostile one, or a hostile `[faults]`/`[sweep]` table) all come back
//! as `Ok` or as a typed bad-input error (exit code 2) naming a key.

use proptest::prelude::*;
use sim::{Scenario, SimError};

const PAPER: &str = include_str!("../../scenarios/paper.toml");
const SWEEP: &str = include_str!("../../scenarios/sweep-paper.toml");

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        ..ProptestConfig::default()
    }
}

/// Parses (and so validates) `text`; a rejection must be bad input with a
/// one-line message.
fn parse(text: &str) {
    check(Scenario::from_toml_str(text));
}

/// Parses `text` as a file beside a copy of `paper.toml`, so that its
/// `extends = "paper.toml"` composes (the sweep file extends the paper).
fn parse_extending(text: &str) {
    let dir = std::env::temp_dir().join(format!(
        "sim-parser-fuzz-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("paper.toml"), PAPER).unwrap();
    let file = dir.join("extending.toml");
    std::fs::write(&file, text).unwrap();
    check(Scenario::load(&file));
}

/// Parses `text` with the parser its file needs: `paper.toml` from text,
/// the sweep file (which extends it) from a file.
fn parse_shipped(text: &str, sweep: bool) {
    if sweep {
        parse_extending(text)
    } else {
        parse(text)
    }
}

fn check(result: Result<Scenario, SimError>) {
    match result {
        Ok(_) => {}
        Err(e) => {
            assert_eq!(e.kind(), sim::ErrorKind::BadInput, "{e}");
            assert!(
                matches!(
                    e,
                    SimError::ScenarioParse { .. } | SimError::InvalidScenario { .. }
                ),
                "{e:?}"
            );
        }
    }
}

/// Byte offsets of every number-looking token in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || matches!(b[i - 1], b' ' | b'[' | b'=' | b','));
        if starts {
            let j = (i + 1..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'-')))
                .unwrap_or(b.len());
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

const HOSTILE: &[&str] = &[
    "-1.0",
    "0.0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-320",
    "0",
    "-1",
    "9223372036854775807",
    "\"x\"",
    "[]",
    "[1.0]",
    "[1.0, 2.0, 3.0]",
    "{}",
    "true",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        parse(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn truncated_files_never_panic(cut in 0usize..PAPER.len() + SWEEP.len()) {
        let (text, at, sweep) = if cut < PAPER.len() { (PAPER, cut, false) } else { (SWEEP, cut - PAPER.len(), true) };
        let mut at = at;
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        parse_shipped(&text[..at], sweep);
    }

    #[test]
    fn one_hostile_value_never_panics(which in any::<proptest::sample::Index>(), v in 0..HOSTILE.len(), sweep in any::<bool>()) {
        let text = if sweep { SWEEP } else { PAPER };
        let spans = number_spans(text);
        let (a, b) = spans[which.index(spans.len())];
        let edited = format!("{}{}{}", &text[..a], HOSTILE[v], &text[b..]);
        parse_shipped(&edited, sweep);
    }

    #[test]
    fn hostile_fault_and_sweep_tables_never_panic(
        delay in prop_oneof![Just(0i64), Just(-1), Just(3), Just(i64::MAX)],
        lim in prop_oneof![Just("[]"), Just("[1.0]"), Just("[1.0, -1.0]"), Just("[0.0, 0.0]"), Just("[nan, 1.0]"), Just("[1e308, 1e308]")],
        bound in prop_oneof![Just("-1.0"), Just("0.0"), Just("nan"), Just("0.5"), Just("inf")],
        key in prop_oneof![Just("duration"), Just("plant.model.two_link.m9"), Just("initial_state.q[7]"), Just("controllers[0].name"), Just("plant.model.two_link.m1"), Just(""), Just("a[b]"), Just("controllers[0].gains.kv[0]"), Just("integrator.substeps")],
        dist in prop_oneof![Just("{ uniform = [1.0, 1.0] }"), Just("{ uniform = [2.0, 1.0] }"), Just("{ normal = [0.0, 0.0] }"), Just("{ normal = [0.0, -1.0] }"), Just("{ uniform = [0.5, 1.5] }"), Just("{ uniform = [nan, 1.0] }"), Just("{ triangle = [0.0, 1.0] }")],
        noise in prop_oneof![Just("{ q_std = [1e-3, 1e-3] }"), Just("{ q_std = [-1.0, 0.0] }"), Just("{ q_std = [1.0] }"), Just("{ seed = -5 }")],
        payload in prop_oneof![Just("{ at = 5.0, m2 = 1.5 }"), Just("{ at = -1.0 }"), Just("{ at = 1.0, m1 = 0.0 }"), Just("{ at = nan }")],
    ) {
        let text = format!(
            "{PAPER}\n[faults]\ndelay_samples = {delay}\ntorque_limit = {lim}\nerror_bound = {bound}\nnoise = {noise}\npayload = {payload}\n\n[sweep]\n[[sweep.params]]\nkey = \"{key}\"\ndist = {dist}\n"
        );
        parse(&text);
    }
}

/// Deterministic companion of `one_hostile_value_never_panics`: every
/// hostile value at every number of both files (the proptest samples 256 of
/// these; a huge rbf `centres.count` once panicked inside `fcmac`).
#[test]
fn every_hostile_value_at_every_number_never_panics() {
    let mut tried = 0;
    for (text, sweep) in [(PAPER, false), (SWEEP, true)] {
        for (a, b) in number_spans(text) {
            for v in HOSTILE {
                parse_shipped(&format!("{}{v}{}", &text[..a], &text[b..]), sweep);
                tried += 1;
            }
        }
    }
    assert!(tried > 1000, "{tried}");
}
