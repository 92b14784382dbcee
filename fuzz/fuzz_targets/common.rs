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

/// Panics unless a take's arrays match its counts: a finite positive rate, one rotation and translation per
/// frame and joint with parents before children, one position and residual per frame and marker.
#[allow(dead_code)] // the targets that read a whole take use it
pub fn check_take(take: &mocapseg::Take) {
    assert!(take.frame_rate.is_finite() && take.frame_rate > 0.0, "frame rate {}", take.frame_rate);
    if let Some(s) = &take.skeleton {
        let n = take.frames * s.joints.len();
        assert_eq!((s.rotations.len(), s.translations.len()), (n, n), "rotations, translations");
        assert!(s.joints.iter().enumerate().all(|(i, j)| j.parent.is_none_or(|p| p < i)), "parents first");
    }
    if let Some(m) = &take.markers {
        let n = take.frames * m.count();
        assert_eq!(m.lengths(), (n, n, n), "samples");
    }
}
