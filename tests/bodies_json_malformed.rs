//! Damaged marker-set JSON (`--bodies FILE`): every refusal is one line naming the file and a line. The
//! files of `tests/malformed/bodies_json/` are inputs the fuzzer (`fuzz/`, target `bodies_json`) found the
//! parser wrong on.

use std::path::Path;

use mocapseg::bodies::MarkerSet;
use mocapseg::{Error, Place};

#[path = "support/malformed.rs"]
mod malformed;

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
    for (p, bytes) in malformed::findings("bodies_json") {
        refusal(&p.display().to_string(), &String::from_utf8_lossy(&bytes));
    }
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
