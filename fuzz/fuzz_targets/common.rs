//! What every target asks of a refusal, as the malformed-input tests do: one line, naming the file and
//! where in it (a line of a text format, a byte offset of a binary one).

use mocapseg::{Error, Place};

/// Where a refusal must point.
#[allow(dead_code)] // each target uses one of them
pub enum Where {
    Line,
    Byte,
    /// Anywhere, or the file as a whole ("not a C3D, BVH, TRC, ASF or AMC file").
    Any,
}

/// Panics unless `e` is one line naming `file` and a place of the kind `at`.
pub fn check_refusal(e: &Error, file: &str, at: Where) {
    let text = e.to_string();
    assert!(!text.contains('\n'), "a refusal of more than one line: {text}");
    assert!(text.contains(file), "a refusal that does not name the file: {text}");
    let placed = match at {
        Where::Byte => text.contains("byte "),
        Where::Any => true,
        Where::Line => match e {
            Error::Parse { place: Place::Line(l), .. } | Error::Limit { place: Place::Line(l), .. } => {
                *l >= 1
            }
            Error::Limit { message, .. } | Error::Unsupported { message, .. } => message.starts_with("line "),
            _ => false,
        },
    };
    assert!(placed, "a refusal that does not say where: {text}");
}
