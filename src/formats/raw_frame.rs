//! One frame of particles as a file holds it: positions plus named
//! attributes, before ids, velocities and densities are resolved.

use glam::Vec3;

use super::Format;

/// Values of one per-particle attribute, `components` values per particle.
#[derive(Debug, Clone, PartialEq)]
pub enum AttributeData {
    Float(Vec<f32>),
    Int(Vec<i64>),
}

impl AttributeData {
    pub fn len(&self) -> usize {
        match self {
            AttributeData::Float(v) => v.len(),
            AttributeData::Int(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The value at `index` as a float.
    pub fn get_f32(&self, index: usize) -> f32 {
        match self {
            AttributeData::Float(v) => v[index],
            AttributeData::Int(v) => v[index] as f32,
        }
    }
    pub fn type_name(&self) -> &'static str {
        match self {
            AttributeData::Float(_) => "float",
            AttributeData::Int(_) => "int",
        }
    }
}

/// A named per-particle attribute (`velocity`, `density`, `id`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Attribute {
    pub name: String,
    pub components: usize,
    pub data: AttributeData,
}

impl Attribute {
    pub fn float(name: impl Into<String>, components: usize, data: Vec<f32>) -> Self {
        Self {
            name: name.into(),
            components,
            data: AttributeData::Float(data),
        }
    }
    pub fn int(name: impl Into<String>, components: usize, data: Vec<i64>) -> Self {
        Self {
            name: name.into(),
            components,
            data: AttributeData::Int(data),
        }
    }
    /// Number of particles this attribute has values for.
    pub fn particle_count(&self) -> usize {
        self.data.len() / self.components.max(1)
    }
    /// A short description such as `velocity (float×3)`.
    pub fn describe(&self) -> String {
        if self.components == 1 {
            format!("{} ({})", self.name, self.data.type_name())
        } else {
            format!(
                "{} ({}×{})",
                self.name,
                self.data.type_name(),
                self.components
            )
        }
    }
}

/// Particles of one frame as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    pub format: Format,
    pub positions: Vec<Vec3>,
    pub attributes: Vec<Attribute>,
}

impl RawFrame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// The attribute with one of the given names (case-insensitive), first match wins.
    pub fn attribute(&self, names: &[&str]) -> Option<&Attribute> {
        names.iter().find_map(|wanted| {
            self.attributes
                .iter()
                .find(|a| a.name.eq_ignore_ascii_case(wanted))
        })
    }
    /// Approximate heap size in bytes, for cache budgeting.
    pub fn heap_bytes(&self) -> usize {
        self.positions.len() * std::mem::size_of::<Vec3>()
            + self
                .attributes
                .iter()
                .map(|a| match &a.data {
                    AttributeData::Float(v) => v.len() * 4,
                    AttributeData::Int(v) => v.len() * 8,
                })
                .sum::<usize>()
    }
}
