//! Damaged marker-set JSON (`--bodies FILE`): every refusal is one line naming the file and a line. The
//! files of `tests/malformed/bodies_json/` are inputs the fuzzer (`fuzz/`, target `bodies_json`) found the
//! parser wrong on.

use std::path::Path;

use mocapseg::bodies::MarkerSet;
use mocapseg::{Error, Place};

/// Parses `text` as `name`; returns the refusal's message after checking that it is one line naming the
/// file and a line.
fn refusal(name: &str, text: &str) -> String {
    let e = MarkerSet::from_json(Path::new(name), text).expect_err("a refusal");
    let message = e.to_string();
    assert!(matches!(e, Error::Parse { place: Place::Line(l), .. } if l >= 1), "{message}");
    assert!(message.starts_with(&format!("{name}: line ")), "{message}");
    assert!(!message.contains('\n') && !message.contains('\r'), "more than one line: {message:?}");
    message
}

#[test]
fn fuzz_findings_are_refused_in_one_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/bodies_json");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("tests/malformed/bodies_json") {
        let p = entry.expect("entry").path();
        let text = String::from_utf8_lossy(&std::fs::read(&p).expect("finding")).into_owned();
        refusal(&p.display().to_string(), &text);
        n += 1;
    }
    assert!(n >= 1, "no finding in {}", dir.display());
}

#[test]
fn a_control_character_in_an_unknown_field_is_escaped() {
    let m = refusal("set.json", r#"{"name": "x", "bodies": [{"na\nme": "pelvis", "markers": []}]}"#);
    assert!(m.contains(r"unknown field `na\nme`"), "{m}");
}

#[test]
fn wrong_types_and_truncations_are_refused_with_their_line() {
    let m = refusal("set.json", "{\"name\": \"x\",\n \"bodies\": 3}");
    assert!(m.starts_with("set.json: line 2: "), "{m}");
    refusal("set.json", r#"{"name": "x", "bodies": [{"name": "a", "markers": ["LASI""#);
    refusal("set.json", "");
}
