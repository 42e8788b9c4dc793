//! Presets: TOML files with `[state]`, `[shape]` and `[look]` sections of
//! the parameter table, and `[[emitters]]` (air emitters). Missing keys take
//! their defaults; an unknown key, a key in the wrong section, a value of the
//! wrong kind or out of range is an error naming the key and what is allowed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::error::ParamError;
use super::keys::{Interpolation, Keys, Track};
use super::table::{PARAMS, Params, spec};
use super::value::{ParamGroup, ParamKind, ParamValue, Rgba};
use crate::sequence::AirEmitter;
use crate::sequence::{Dimension, ParseDimensionError};

/// A problem with a preset, naming the file (when there is one) and, in
/// its [`kind`](PresetErrorKind), the key.
#[derive(Debug, thiserror::Error)]
#[error("{}{kind}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
pub struct PresetError {
    pub path: Option<PathBuf>,
    pub kind: PresetErrorKind,
}

impl From<PresetErrorKind> for PresetError {
    fn from(kind: PresetErrorKind) -> Self {
        Self { path: None, kind }
    }
}

/// What is wrong with a preset, naming the key or section. A variant that
/// wraps another error shows it in its own message, so it does not also
/// report it as `source()` (the command line prints the whole chain).
#[derive(Debug, thiserror::Error)]
pub enum PresetErrorKind {
    #[error("cannot read: {error}")]
    Read { error: std::io::Error },
    #[error("not valid TOML: {error}")]
    Toml { error: toml::de::Error },
    #[error("`{key}` must be a string")]
    NotAString { key: &'static str },
    #[error("`dimension`: {error}")]
    Dimension { error: ParseDimensionError },
    #[error("`emitters` must be a list of [[emitters]] tables")]
    EmittersNotAList,
    /// Emitter `number` (1, 2, … in the file's order) is not accepted.
    #[error("emitter {number}: {error}")]
    Emitter {
        number: usize,
        error: Box<ParamError>,
    },
    #[error(
        "unknown key `{key}` (known: name, description, dimension, [state], [shape], [look], [keys], [[emitters]])"
    )]
    UnknownKey { key: String },
    #[error("`{section}` must be a table [{section}]")]
    SectionNotATable { section: String },
    /// `known` lists the keys of the section.
    #[error("[{section}]: unknown parameter `{key}` (known here: {known})")]
    UnknownParameter {
        section: String,
        key: String,
        known: String,
    },
    #[error("`{key}` belongs in [{belongs}], not [{section}]")]
    WrongSection {
        key: String,
        section: String,
        belongs: &'static str,
    },
    /// The value of `key` is not accepted; `allowed` is its range.
    #[error("[{section}] `{key}`: {error} (allowed: {allowed})")]
    Value {
        section: String,
        key: String,
        error: Box<ParamError>,
        allowed: String,
    },
    /// A keyframe track that is not accepted (`[keys.KEY]`: `interpolation`
    /// and frame number = value).
    #[error("[keys.{key}]: {problem}")]
    Keyframe { key: String, problem: String },
    /// `shipped` lists the shipped presets.
    #[error("no preset file `{name}` and no shipped preset of that name (shipped: {shipped})")]
    NotFound { name: String, shipped: String },
}

/// A named set of parameter values and air emitters.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    pub name: String,
    pub description: String,
    /// The dimension the preset was made for; its defaults fill missing keys.
    pub dimension: Option<Dimension>,
    /// The values the preset sets; every other parameter takes its default.
    pub values: BTreeMap<&'static str, ParamValue>,
    /// Values keyed at frames (`[keys]`).
    pub keys: Keys,
    pub emitters: Vec<AirEmitter>,
}

impl Preset {
    /// A preset holding every parameter of `params` explicitly.
    pub fn from_params(
        name: impl Into<String>,
        params: &Params,
        dimension: Option<Dimension>,
        emitters: Vec<AirEmitter>,
    ) -> Self {
        let values = PARAMS
            .iter()
            .map(|s| (s.key, params.get(s.key).expect("table key")))
            .collect();
        Self {
            name: name.into(),
            description: String::new(),
            dimension,
            values,
            keys: params.keys.clone(),
            emitters,
        }
    }

    /// The full parameter set: the defaults of `dimension` (or the preset's
    /// own) with the preset's values on top.
    pub fn params(&self, dimension: Dimension) -> Params {
        let mut p = Params::defaults(self.dimension.unwrap_or(dimension));
        for (key, value) in &self.values {
            p.set(key, *value)
                .expect("preset values were checked when parsed");
        }
        p.keys = self.keys.clone();
        p
    }

    /// Parses preset text.
    pub fn parse(text: &str) -> Result<Self, PresetError> {
        let table: toml::Table =
            toml::from_str(text).map_err(|error| PresetErrorKind::Toml { error })?;
        let mut preset = Preset {
            name: String::new(),
            description: String::new(),
            dimension: None,
            values: BTreeMap::new(),
            keys: Keys::default(),
            emitters: Vec::new(),
        };
        for (key, value) in &table {
            match key.as_str() {
                "name" => preset.name = string(value, "name")?,
                "description" => preset.description = string(value, "description")?,
                "dimension" => {
                    preset.dimension = Some(
                        string(value, "dimension")?
                            .parse()
                            .map_err(|error| PresetErrorKind::Dimension { error })?,
                    )
                }
                "keys" => preset.keys = parse_keys(value)?,
                "emitters" => {
                    let list = value.as_array().ok_or(PresetErrorKind::EmittersNotAList)?;
                    for (i, item) in list.iter().enumerate() {
                        preset.emitters.push(parse_emitter(item).map_err(|error| {
                            PresetErrorKind::Emitter {
                                number: i + 1,
                                error: Box::new(error),
                            }
                        })?);
                    }
                }
                section => {
                    let group = ParamGroup::ALL
                        .into_iter()
                        .find(|g| g.key() == section)
                        .ok_or_else(|| PresetErrorKind::UnknownKey {
                            key: section.to_string(),
                        })?;
                    let entries =
                        value
                            .as_table()
                            .ok_or_else(|| PresetErrorKind::SectionNotATable {
                                section: section.to_string(),
                            })?;
                    for (key, value) in entries {
                        let spec = spec(key).ok_or_else(|| {
                            let known: Vec<&str> = PARAMS
                                .iter()
                                .filter(|s| s.group == group)
                                .map(|s| s.key)
                                .collect();
                            PresetErrorKind::UnknownParameter {
                                section: section.to_string(),
                                key: key.clone(),
                                known: known.join(", "),
                            }
                        })?;
                        if spec.group != group {
                            return Err(PresetErrorKind::WrongSection {
                                key: key.clone(),
                                section: section.to_string(),
                                belongs: spec.group.key(),
                            }
                            .into());
                        }
                        let parsed = toml_to_value(value, &spec.kind)
                            .and_then(|v| spec.kind.check(v))
                            .map_err(|error| PresetErrorKind::Value {
                                section: section.to_string(),
                                key: key.clone(),
                                error: Box::new(error),
                                allowed: spec.kind.range_text(),
                            })?;
                        let parsed = match (spec.kind, parsed) {
                            (ParamKind::Float { .. }, ParamValue::Int(i)) => {
                                ParamValue::Float(i as f32)
                            }
                            (_, v) => v,
                        };
                        preset.values.insert(spec.key, parsed);
                    }
                }
            }
        }
        Ok(preset)
    }

    /// Reads a preset file.
    pub fn load(path: &Path) -> Result<Self, PresetError> {
        let text = std::fs::read_to_string(path).map_err(|error| PresetError {
            path: Some(path.to_path_buf()),
            kind: PresetErrorKind::Read { error },
        })?;
        let mut preset = Self::parse(&text).map_err(|e| PresetError {
            path: Some(path.to_path_buf()),
            ..e
        })?;
        if preset.name.is_empty() {
            preset.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(preset)
    }

    /// The preset as TOML text (every value it holds, grouped by section).
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        out += &format!("name = {}\n", quote(&self.name));
        if !self.description.is_empty() {
            out += &format!("description = {}\n", quote(&self.description));
        }
        if let Some(d) = self.dimension {
            out += &format!("dimension = \"{}\"\n", d.name());
        }
        for group in ParamGroup::ALL {
            let rows: Vec<_> = PARAMS
                .iter()
                .filter(|s| s.group == group)
                .filter_map(|s| self.values.get(s.key).map(|v| (s, v)))
                .collect();
            if rows.is_empty() {
                continue;
            }
            out += &format!("\n[{}]\n", group.key());
            for (spec, value) in rows {
                out += &format!("{} = {}\n", spec.key, value_to_toml(value, &spec.kind));
            }
        }
        for (key, track) in self.keys.tracks() {
            let Some(spec) = spec(key) else { continue };
            out += &format!(
                "\n[keys.{key}]\ninterpolation = \"{}\"\n",
                track.interpolation.name()
            );
            for (frame, value) in &track.keys {
                out += &format!("{frame} = {}\n", value_to_toml(value, &spec.kind));
            }
        }
        for e in &self.emitters {
            out += "\n[[emitters]]\n";
            out += &format!(
                "center = [{}, {}, {}]\n",
                float(e.center.x),
                float(e.center.y),
                float(e.center.z)
            );
            out += &format!(
                "radius = {}\nrate = {}\nair = {}\nstart = {}\n",
                float(e.radius),
                float(e.rate),
                float(e.air),
                float(e.start)
            );
            if e.end < f32::MAX {
                out += &format!("end = {}\n", float(e.end));
            }
        }
        out
    }
}

/// Parses `key=value` as the command line gives it (`--set`), with the
/// value's syntax that of the preset files (`2.5`, `true`, `#2b5c9e`,
/// `opposing`, `[0, -9.81, 0]`; strings need no quotes).
pub fn parse_assignment(text: &str) -> Result<(&'static str, ParamValue), ParamError> {
    let (key, value) = text.split_once('=').ok_or(ParamError::NotAnAssignment)?;
    let key = key.trim();
    let spec = spec(key).ok_or_else(|| ParamError::UnknownKey {
        key: key.to_string(),
        hint: " (see `kanagawa params`)",
    })?;
    let value = value.trim();
    let toml_value: toml::Value = match spec.kind {
        ParamKind::Color { .. } | ParamKind::Choice { .. } => {
            toml::Value::String(value.trim_matches('"').to_string())
        }
        _ => toml::from_str::<toml::Table>(&format!("v = {value}"))
            .map_err(|_| ParamError::NotAValue {
                key: key.to_string(),
                text: value.to_string(),
                allowed: spec.kind.range_text(),
            })?
            .remove("v")
            .ok_or_else(|| ParamError::NoValue {
                key: key.to_string(),
            })?,
    };
    let parsed = toml_to_value(&toml_value, &spec.kind)
        .and_then(|v| spec.kind.check(v))
        .map_err(|e| ParamError::Assignment {
            key: key.to_string(),
            error: Box::new(e),
            allowed: spec.kind.range_text(),
        })?;
    let parsed = match (spec.kind, parsed) {
        (ParamKind::Float { .. }, ParamValue::Int(i)) => ParamValue::Float(i as f32),
        (_, v) => v,
    };
    Ok((spec.key, parsed))
}

fn quote(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn float(v: f32) -> String {
    // Shortest text that reads back as the same f32.
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn value_to_toml(value: &ParamValue, kind: &ParamKind) -> String {
    match (value, kind) {
        (ParamValue::Float(v), _) => float(*v),
        (ParamValue::Int(v), _) => v.to_string(),
        (ParamValue::Bool(v), _) => v.to_string(),
        (ParamValue::Color(c), _) => quote(&c.to_hex()),
        (ParamValue::Choice(i), ParamKind::Choice { options, .. }) => quote(options[*i]),
        (ParamValue::Choice(i), _) => i.to_string(),
        (ParamValue::Vec3(v), _) => format!("[{}, {}, {}]", float(v[0]), float(v[1]), float(v[2])),
    }
}

fn string(value: &toml::Value, key: &'static str) -> Result<String, PresetErrorKind> {
    value
        .as_str()
        .map(str::to_string)
        .ok_or(PresetErrorKind::NotAString { key })
}

fn number(value: &toml::Value) -> Option<f64> {
    value
        .as_float()
        .or_else(|| value.as_integer().map(|i| i as f64))
}

fn wrong_type(expected: impl Into<String>, got: &toml::Value) -> ParamError {
    ParamError::WrongType {
        expected: expected.into(),
        got: got.to_string(),
    }
}

fn toml_to_value(value: &toml::Value, kind: &ParamKind) -> Result<ParamValue, ParamError> {
    match kind {
        ParamKind::Float { .. } => number(value)
            .map(|v| ParamValue::Float(v as f32))
            .ok_or_else(|| wrong_type("a number", value)),
        ParamKind::Int { .. } => value
            .as_integer()
            .map(ParamValue::Int)
            .ok_or_else(|| wrong_type("a whole number", value)),
        ParamKind::Bool { .. } => value
            .as_bool()
            .map(ParamValue::Bool)
            .ok_or_else(|| wrong_type("true or false", value)),
        ParamKind::Color { .. } => value
            .as_str()
            .and_then(Rgba::parse_hex)
            .map(ParamValue::Color)
            .ok_or_else(|| wrong_type("a colour like \"#2b5c9e\"", value)),
        ParamKind::Choice { options, .. } => value
            .as_str()
            .and_then(|s| options.iter().position(|o| *o == s))
            .map(ParamValue::Choice)
            .ok_or_else(|| wrong_type(format!("one of {}", kind.range_text()), value)),
        ParamKind::Vec3 { .. } => vec3(value).map(|v| ParamValue::Vec3(v.to_array())),
    }
}

fn vec3(value: &toml::Value) -> Result<Vec3, ParamError> {
    let items = value
        .as_array()
        .filter(|a| a.len() == 3 || a.len() == 2)
        .ok_or_else(|| wrong_type("[x, y, z]", value))?;
    let mut v = [0.0f32; 3];
    for (i, item) in items.iter().enumerate() {
        v[i] = number(item).ok_or_else(|| wrong_type("numbers in [x, y, z]", item))? as f32;
    }
    Ok(Vec3::from_array(v))
}

/// The `[keys]` table: a `[keys.KEY]` table per keyed parameter, with
/// `interpolation` (constant, linear or smooth; linear when missing) and
/// its keys as frame number = value.
fn parse_keys(value: &toml::Value) -> Result<Keys, PresetErrorKind> {
    let table = value
        .as_table()
        .ok_or_else(|| PresetErrorKind::SectionNotATable {
            section: "keys".into(),
        })?;
    let mut keys = Keys::default();
    for (key, entries) in table {
        let problem = |problem: String| PresetErrorKind::Keyframe {
            key: key.clone(),
            problem,
        };
        let spec = spec(key)
            .ok_or_else(|| problem("no parameter of that name (see `kanagawa params`)".into()))?;
        let entries = entries
            .as_table()
            .ok_or_else(|| problem("must be a table of frame = value".into()))?;
        let mut track = Track::default();
        for (name, value) in entries {
            if name == "interpolation" {
                track.interpolation = value
                    .as_str()
                    .and_then(Interpolation::parse)
                    .ok_or_else(|| {
                        problem(format!(
                            "interpolation {value} is not one of \"constant\", \"linear\", \"smooth\""
                        ))
                    })?;
                continue;
            }
            let frame: i64 = name.parse().map_err(|_| {
                problem(format!(
                    "`{name}` is neither `interpolation` nor a frame number"
                ))
            })?;
            let parsed = toml_to_value(value, &spec.kind)
                .and_then(|v| spec.kind.check(v))
                .map_err(|e| {
                    problem(format!(
                        "frame {frame}: {e} (allowed: {})",
                        spec.kind.range_text()
                    ))
                })?;
            let parsed = match (spec.kind, parsed) {
                (ParamKind::Float { .. }, ParamValue::Int(i)) => ParamValue::Float(i as f32),
                (_, v) => v,
            };
            track.keys.insert(frame, parsed);
        }
        if track.keys.is_empty() {
            return Err(problem("has no keys (frame = value)".into()));
        }
        keys.insert_track(spec.key, track);
    }
    Ok(keys)
}

fn parse_emitter(value: &toml::Value) -> Result<AirEmitter, ParamError> {
    let e: AirEmitter = value
        .clone()
        .try_into()
        .map_err(ParamError::EmitterSyntax)?;
    e.validate()?;
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_assignments_use_the_table() {
        assert_eq!(
            parse_assignment("kappa_star=2").unwrap(),
            ("kappa_star", ParamValue::Float(2.0))
        );
        assert_eq!(
            parse_assignment("water_fill=#102030").unwrap(),
            ("water_fill", ParamValue::Color(Rgba::rgb(16, 32, 48)))
        );
        assert_eq!(
            parse_assignment("bubble_blend=max").unwrap(),
            ("bubble_blend", ParamValue::Choice(1))
        );
        assert_eq!(
            parse_assignment("gravity=[0, -3, 0]").unwrap(),
            ("gravity", ParamValue::Vec3([0.0, -3.0, 0.0]))
        );
        assert_eq!(
            parse_assignment("droplet_tails=false").unwrap(),
            ("droplet_tails", ParamValue::Bool(false))
        );
        assert!(
            parse_assignment("kappa_star=99")
                .unwrap_err()
                .to_string()
                .contains("0 to 20")
        );
        assert!(
            parse_assignment("nope=1")
                .unwrap_err()
                .to_string()
                .contains("unknown")
        );
    }

    #[test]
    fn missing_keys_take_defaults() {
        let p = Preset::parse("name = \"x\"\n[state]\nkappa_star = 2.0\n").unwrap();
        let params = p.params(Dimension::Two);
        assert_eq!(params.kappa_star, 2.0);
        assert_eq!(
            params.tail_mid_tangent,
            Params::defaults(Dimension::Two).tail_mid_tangent
        );
        assert_eq!(p.params(Dimension::Three).vdiff_threshold, 1.0);
    }

    #[test]
    fn errors_name_the_key_and_the_range() {
        let e = Preset::parse("[shape]\ntail_mid_tangent = 7.0\n").unwrap_err();
        assert!(
            e.to_string().contains("tail_mid_tangent") && e.to_string().contains("0 to 2"),
            "{e}"
        );
        let e = Preset::parse("[shape]\ntail_mid_tangnt = 0.5\n").unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown parameter `tail_mid_tangnt`"),
            "{e}"
        );
        let e = Preset::parse("[look]\nkappa_star = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("belongs in [state]"), "{e}");
        let e = Preset::parse("[look]\nwater_fill = \"blue\"\n").unwrap_err();
        assert!(e.to_string().contains("water_fill"), "{e}");
        let e = Preset::parse("colour = 1\n").unwrap_err();
        assert!(e.to_string().contains("unknown key `colour`"), "{e}");
        let e = Preset::parse("[[emitters]]\ncenter = [0, 0]\nradus = 1\n").unwrap_err();
        assert!(
            e.to_string().contains("emitter 1") && e.to_string().contains("radus"),
            "an unknown key is an error: {e}"
        );
        let p = Preset::parse("[[emitters]]\ncenter = [1, 2]\nrate = 3\n").unwrap();
        assert_eq!(p.emitters[0].center, Vec3::new(1.0, 2.0, 0.0));
        assert_eq!(p.emitters[0].rate, 3.0);
        assert_eq!(p.emitters[0].end, f32::MAX);
        let e = Preset::parse("[[emitters]]\ncenter = [0, 0, 0]\nradius = -1\n").unwrap_err();
        assert!(
            e.to_string().contains("emitter 1") && e.to_string().contains("radius"),
            "{e}"
        );
    }

    #[test]
    fn every_parameter_round_trips_through_toml() {
        let mut params = Params::defaults(Dimension::Two);
        params.kappa_star = 1.2345678;
        params.water_fill = Rgba::with_alpha(1, 2, 3, 4);
        params.bubble_blend = super::super::table::BubbleBlend::Max;
        params.gravity = [0.1, -3.0, 0.25];
        params.history_frames = 9;
        params.droplet_tails = false;
        let emitter = AirEmitter {
            center: Vec3::new(0.5, 0.1, 0.0),
            radius: 0.07,
            rate: 3.5,
            air: 0.6,
            start: 0.2,
            end: 1.5,
        };
        let preset = Preset::from_params("mine", &params, Some(Dimension::Two), vec![emitter]);
        let text = preset.to_toml();
        let back = Preset::parse(&text).unwrap();
        assert_eq!(back, preset, "{text}");
        assert_eq!(back.params(Dimension::Three), params);
    }

    #[test]
    fn keys_round_trip_and_bad_keys_name_the_key_and_frame() {
        let text = r##"
[state]
kappa_star = 4.0

[keys.kappa_star]
interpolation = "smooth"
1 = 2.0
41 = 8

[keys.water_fill]
interpolation = "constant"
10 = "#102030"
"##;
        let preset = Preset::parse(text).unwrap();
        let p = preset.params(Dimension::Two);
        assert_eq!(p.kappa_star, 4.0, "the unkeyed value stays");
        assert_eq!(p.at_frame(1).kappa_star, 2.0);
        assert_eq!(p.at_frame(41).kappa_star, 8.0);
        assert_eq!(p.at_frame(21).kappa_star, 5.0);
        assert_eq!(p.at_frame(3).water_fill, Rgba::rgb(0x10, 0x20, 0x30));
        let track = p.keys.track("kappa_star").unwrap();
        assert_eq!(track.interpolation, Interpolation::Smooth);
        let back = Preset::parse(&preset.to_toml()).unwrap();
        assert_eq!(back, preset, "{}", preset.to_toml());
        for (bad, words) in [
            ("[keys.kappa]\n1 = 2.0", vec!["keys.kappa", "no parameter"]),
            (
                "[keys.kappa_star]\n7 = 99.0",
                vec!["keys.kappa_star", "frame 7", "0 to 20"],
            ),
            ("[keys.kappa_star]\nx = 1.0", vec!["`x`", "frame number"]),
            (
                "[keys.kappa_star]\ninterpolation = \"cubic\"\n1 = 1.0",
                vec!["cubic"],
            ),
            (
                "[keys.kappa_star]\ninterpolation = \"linear\"",
                vec!["no keys"],
            ),
            ("keys = 3", vec!["[keys]"]),
        ] {
            let e = Preset::parse(bad).unwrap_err().to_string();
            for w in words {
                assert!(e.contains(w), "{bad}: {e}");
            }
        }
    }
}
