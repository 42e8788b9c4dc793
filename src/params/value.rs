//! Values, kinds and descriptions of parameters.

use std::fmt;

use super::error::ParamError;
use crate::sequence::Dimension;

/// Which pipeline stage a parameter invalidates (DESIGN.md §1).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum ParamGroup {
    /// The visual state of every frame from the first on.
    State,
    /// Primitives and fields of the shown frame.
    Shape,
    /// Only the image.
    Look,
}

impl ParamGroup {
    pub const ALL: [ParamGroup; 3] = [ParamGroup::State, ParamGroup::Shape, ParamGroup::Look];
    /// The preset section name.
    pub fn key(self) -> &'static str {
        match self {
            ParamGroup::State => "state",
            ParamGroup::Shape => "shape",
            ParamGroup::Look => "look",
        }
    }
    pub fn title(self) -> &'static str {
        match self {
            ParamGroup::State => "State",
            ParamGroup::Shape => "Shape",
            ParamGroup::Look => "Look",
        }
    }
}

/// An sRGB colour with straight alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Rgba([r, g, b, 255])
    }
    pub const fn with_alpha(r: u8, g: u8, b: u8, a: u8) -> Self {
        Rgba([r, g, b, a])
    }
    /// Parses `#rrggbb` or `#rrggbbaa`.
    pub fn parse_hex(s: &str) -> Option<Self> {
        let hex = s.trim().strip_prefix('#')?;
        let byte = |i: usize| u8::from_str_radix(hex.get(i..i + 2)?, 16).ok();
        match hex.len() {
            6 => Some(Rgba([byte(0)?, byte(2)?, byte(4)?, 255])),
            8 => Some(Rgba([byte(0)?, byte(2)?, byte(4)?, byte(6)?])),
            _ => None,
        }
    }
    pub fn to_hex(self) -> String {
        let [r, g, b, a] = self.0;
        if a == 255 {
            format!("#{r:02x}{g:02x}{b:02x}")
        } else {
            format!("#{r:02x}{g:02x}{b:02x}{a:02x}")
        }
    }
    /// Linear-light RGB and alpha in [0, 1].
    pub fn to_linear(self) -> [f32; 4] {
        let f = |c: u8| {
            let c = c as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        [
            f(self.0[0]),
            f(self.0[1]),
            f(self.0[2]),
            self.0[3] as f32 / 255.0,
        ]
    }
}

impl fmt::Display for Rgba {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_hex())
    }
}

/// The value of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    Float(f32),
    Int(i64),
    Bool(bool),
    Color(Rgba),
    /// Index into the parameter's options.
    Choice(usize),
    Vec3([f32; 3]),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Float(v) => write!(f, "{v}"),
            ParamValue::Int(v) => write!(f, "{v}"),
            ParamValue::Bool(v) => write!(f, "{v}"),
            ParamValue::Color(c) => write!(f, "{c}"),
            ParamValue::Choice(i) => write!(f, "option {i}"),
            ParamValue::Vec3(v) => write!(f, "[{}, {}, {}]", v[0], v[1], v[2]),
        }
    }
}

/// What values a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    Float {
        min: f32,
        max: f32,
        default_2d: f32,
        default_3d: f32,
        logarithmic: bool,
    },
    Int {
        min: i64,
        max: i64,
        default_2d: i64,
        default_3d: i64,
    },
    Bool {
        default: bool,
    },
    Color {
        default: Rgba,
    },
    Choice {
        options: &'static [&'static str],
        default: usize,
    },
    Vec3 {
        min: f32,
        max: f32,
        default: [f32; 3],
    },
}

impl ParamKind {
    pub fn default_for(&self, dimension: Dimension) -> ParamValue {
        let three = dimension == Dimension::Three;
        match *self {
            ParamKind::Float {
                default_2d,
                default_3d,
                ..
            } => ParamValue::Float(if three { default_3d } else { default_2d }),
            ParamKind::Int {
                default_2d,
                default_3d,
                ..
            } => ParamValue::Int(if three { default_3d } else { default_2d }),
            ParamKind::Bool { default } => ParamValue::Bool(default),
            ParamKind::Color { default } => ParamValue::Color(default),
            ParamKind::Choice { default, .. } => ParamValue::Choice(default),
            ParamKind::Vec3 { default, .. } => ParamValue::Vec3(default),
        }
    }

    /// The allowed range as a user reads it.
    pub fn range_text(&self) -> String {
        match self {
            ParamKind::Float { min, max, .. } => format!("{min} to {max}"),
            ParamKind::Int { min, max, .. } => format!("{min} to {max}"),
            ParamKind::Bool { .. } => "true or false".into(),
            ParamKind::Color { .. } => "a colour \"#rrggbb\" or \"#rrggbbaa\"".into(),
            ParamKind::Choice { options, .. } => options
                .iter()
                .map(|o| format!("\"{o}\""))
                .collect::<Vec<_>>()
                .join(", "),
            ParamKind::Vec3 { min, max, .. } => format!("three numbers, each {min} to {max}"),
        }
    }

    /// Checks a value's type and range.
    pub fn check(&self, value: ParamValue) -> Result<ParamValue, ParamError> {
        let out_of_range = || ParamError::OutOfRange {
            value,
            allowed: self.range_text(),
        };
        match (*self, value) {
            (ParamKind::Float { min, max, .. }, ParamValue::Float(v)) => {
                if v.is_finite() && v >= min && v <= max {
                    Ok(value)
                } else {
                    Err(out_of_range())
                }
            }
            (ParamKind::Float { .. }, ParamValue::Int(v)) => {
                self.check(ParamValue::Float(v as f32))
            }
            (ParamKind::Int { min, max, .. }, ParamValue::Int(v)) => {
                if v >= min && v <= max {
                    Ok(value)
                } else {
                    Err(out_of_range())
                }
            }
            (ParamKind::Bool { .. }, ParamValue::Bool(_))
            | (ParamKind::Color { .. }, ParamValue::Color(_)) => Ok(value),
            (ParamKind::Choice { options, .. }, ParamValue::Choice(i)) => {
                if i < options.len() {
                    Ok(value)
                } else {
                    Err(out_of_range())
                }
            }
            (ParamKind::Vec3 { min, max, .. }, ParamValue::Vec3(v)) => {
                if v.iter().all(|c| c.is_finite() && *c >= min && *c <= max) {
                    Ok(value)
                } else {
                    Err(out_of_range())
                }
            }
            _ => Err(ParamError::WrongType {
                expected: self.range_text(),
                got: value.to_string(),
            }),
        }
    }
}

/// One row of the parameter table.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The key in presets and on the command line (`kappa_star`).
    pub key: &'static str,
    /// The label of the editor's control (`κ*`).
    pub label: &'static str,
    pub group: ParamGroup,
    /// Unit as shown to the user (`m/s`, `R`, `px`, `s`); empty when none.
    pub unit: &'static str,
    /// One line describing what the parameter does.
    pub description: &'static str,
    pub kind: ParamKind,
}

/// A parameter enum that is one of a few named options.
pub trait Choice: Copy + Sized {
    const OPTIONS: &'static [&'static str];
    fn index(self) -> usize;
    fn from_index(index: usize) -> Option<Self>;
}
