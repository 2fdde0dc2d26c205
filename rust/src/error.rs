//! Errors of the pure core. The bindings map every variant to a Python `ValueError` subclass.

use std::fmt;

/// Everything the core can reject. Each variant names the argument and, for arrays, the first
/// offending index, so the user can find the bad row.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// A per-service array value is out of its domain (`arg[index] = value`).
    BadValue {
        arg: &'static str,
        index: usize,
        value: f64,
        rule: &'static str,
    },
    /// A direction code outside `0..n_directions`.
    BadCode {
        arg: &'static str,
        index: usize,
        code: i64,
        n: usize,
    },
    /// Arrays that must have the same length do not.
    LengthMismatch {
        arg: &'static str,
        len: usize,
        expected: usize,
        other: &'static str,
    },
    /// A scalar or table parameter is invalid.
    BadParameter { arg: String, message: String },
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::BadValue {
                arg,
                index,
                value,
                rule,
            } => write!(f, "{arg}[{index}] = {value}: {rule}"),
            CoreError::BadCode { arg, index, code, n } => write!(
                f,
                "{arg}[{index}] = {code}: direction codes must be in 0..{n} (indices into table.directions)"
            ),
            CoreError::LengthMismatch {
                arg,
                len,
                expected,
                other,
            } => write!(
                f,
                "{arg} has length {len} but {other} has length {expected}; they must match"
            ),
            CoreError::BadParameter { arg, message } => write!(f, "{arg}: {message}"),
        }
    }
}

impl std::error::Error for CoreError {}

pub(crate) fn bad_param(arg: impl Into<String>, message: impl Into<String>) -> CoreError {
    CoreError::BadParameter {
        arg: arg.into(),
        message: message.into(),
    }
}
