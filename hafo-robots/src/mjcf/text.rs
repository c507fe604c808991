//! Text primitives of the MJCF writer: numbers as MuJoCo reads them back exactly, rotations as `quat`,
//! placements as `pos`/`quat` attributes, escaped names, indented lines, and the export's error.

use std::fmt::Write as _;

use hafo_dynamics::SE3;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::error::RobotError;

/// The error for an element that cannot be written.
pub(super) fn unwritable(what: impl Into<String>, reason: impl Into<String>) -> RobotError {
    RobotError::Mjcf {
        what: what.into(),
        reason: reason.into(),
    }
}

/// A finite number as MuJoCo reads it: the shortest decimal that parses back to the same `f64`.
pub(super) fn num(what: &str, x: f64) -> Result<String, RobotError> {
    if !x.is_finite() {
        return Err(unwritable(what, format!("{x} is not finite")));
    }
    // `-0` reads fine but is noise in a file.
    Ok(if x == 0.0 { "0".into() } else { format!("{x}") })
}

/// Numbers separated by spaces.
pub(super) fn nums(what: &str, xs: &[f64]) -> Result<String, RobotError> {
    let parts: Result<Vec<String>, RobotError> = xs.iter().map(|&x| num(what, x)).collect();
    Ok(parts?.join(" "))
}

/// A rotation as MuJoCo's `quat` (w x y z, w ≥ 0), or `None` for the exact identity.
pub(super) fn quat(what: &str, r: &Matrix3<f64>) -> Result<Option<String>, RobotError> {
    if *r == Matrix3::identity() {
        return Ok(None);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    Ok(Some(nums(what, &[s * q.w, s * q.i, s * q.j, s * q.k])?))
}

/// `pos` and `quat` attributes of a placement (zeros and the identity left out).
pub(super) fn placement_attrs(what: &str, x: &SE3) -> Result<String, RobotError> {
    let mut out = String::new();
    if x.translation != Vector3::zeros() {
        let _ = write!(out, r#" pos="{}""#, nums(what, x.translation.as_slice())?);
    }
    if let Some(q) = quat(what, &x.rotation)? {
        let _ = write!(out, r#" quat="{q}""#);
    }
    Ok(out)
}

/// Escapes a name for an attribute value.
pub(super) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Appends one line at an indentation depth.
pub(super) fn line(out: &mut String, depth: usize, text: &str) {
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push_str(text);
    out.push('\n');
}
