//! Errors of the parameter stage: values the table does not accept and
//! `--set KEY=VALUE` assignments it cannot read.
//!
//! A variant that wraps another error shows it in its own message (as the
//! text errors did), so it does not also report it as `source()`: the
//! command line prints the whole chain, which would repeat it.

use super::value::ParamValue;
use crate::sequence::AirEmitterError;

/// A parameter value or assignment the table does not accept, naming the
/// key where one is known ([`PresetError`](super::PresetError) adds the
/// file and the section).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No parameter has this key; `hint` says where the keys are listed.
    #[error("unknown parameter `{key}`{hint}")]
    UnknownKey { key: String, hint: &'static str },
    /// A value of the parameter's kind outside its range.
    #[error("{value} is out of range (allowed: {allowed})")]
    OutOfRange { value: ParamValue, allowed: String },
    /// A value of another kind than the parameter takes.
    #[error("expected {expected}, got {got}")]
    WrongType { expected: String, got: String },
    /// A value the parameter's field cannot hold.
    #[error("`{key}`: wrong kind of value {value}")]
    WrongKind { key: String, value: ParamValue },
    /// The value given for `key` is not accepted.
    #[error("`{key}`: {error}")]
    Value { key: String, error: Box<ParamError> },
    /// The value of a `--set` assignment is not accepted.
    #[error("`{key}`: {error}{}", allowed_unless_said(error, allowed))]
    Assignment {
        key: String,
        error: Box<ParamError>,
        allowed: String,
    },
    /// A `--set` argument without `=`.
    #[error("expected KEY=VALUE")]
    NotAnAssignment,
    /// A `--set` value that is not TOML value syntax.
    #[error("`{text}` is not a value for `{key}` (allowed: {allowed})")]
    NotAValue {
        key: String,
        text: String,
        allowed: String,
    },
    /// A `--set` value that parsed to nothing.
    #[error("no value")]
    NoValue { key: String },
    /// An air emitter table that does not have the emitter's form (a
    /// missing `center`, an unknown key).
    #[error(transparent)]
    EmitterSyntax(toml::de::Error),
    /// An air emitter value out of range.
    #[error(transparent)]
    Emitter(#[from] AirEmitterError),
}

/// ` (allowed: …)` after an error that does not already say what is allowed.
fn allowed_unless_said(error: &ParamError, allowed: &str) -> String {
    match error {
        ParamError::OutOfRange { .. } => String::new(),
        _ => format!(" (allowed: {allowed})"),
    }
}
