//! A cursor over a byte slice that turns every short read into a
//! [`FormatError`] naming the byte offset and what was being read.

use super::error::{FormatError, ReadErrorKind};

pub(crate) struct ByteReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    pub fn offset(&self) -> usize {
        self.pos
    }
    pub fn remaining(&self) -> &'a [u8] {
        &self.data[self.pos..]
    }
    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], FormatError> {
        let available = self.data.len() - self.pos;
        if n > available {
            return Err(FormatError::at_byte(
                self.pos,
                ReadErrorKind::Truncated {
                    what: what.to_string(),
                    needed: (n - available) as u64,
                },
            ));
        }
        let bytes = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(bytes)
    }
    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], FormatError> {
        let bytes = self.take(N, what)?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        Ok(out)
    }
    pub fn be_u16(&mut self, what: &str) -> Result<u16, FormatError> {
        Ok(u16::from_be_bytes(self.array(what)?))
    }
    pub fn be_i32(&mut self, what: &str) -> Result<i32, FormatError> {
        Ok(i32::from_be_bytes(self.array(what)?))
    }
    /// A big-endian i32 that must not be negative, e.g. a count.
    pub fn be_count(&mut self, what: &str) -> Result<usize, FormatError> {
        let at = self.pos;
        let value = self.be_i32(what)?;
        usize::try_from(value).map_err(|_| {
            FormatError::malformed_at_byte(at, format!("{what} is negative ({value})"))
        })
    }
    /// `n` bytes that must be valid UTF-8.
    pub fn string(&mut self, n: usize, what: &str) -> Result<String, FormatError> {
        let at = self.pos;
        let bytes = self.take(n, what)?;
        String::from_utf8(bytes.to_vec())
            .map_err(|_| FormatError::malformed_at_byte(at, format!("{what} is not valid UTF-8")))
    }
}

/// Scalar types that appear in binary particle files, with their decoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ScalarType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Endian {
    Little,
    Big,
}

/// A decoded scalar: integers stay integers so that ids survive exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Scalar {
    Int(i64),
    Float(f64),
}

impl Scalar {
    pub fn as_f64(self) -> f64 {
        match self {
            Scalar::Int(v) => v as f64,
            Scalar::Float(v) => v,
        }
    }
}

impl ScalarType {
    pub fn size(self) -> usize {
        match self {
            ScalarType::I8 | ScalarType::U8 => 1,
            ScalarType::I16 | ScalarType::U16 => 2,
            ScalarType::I32 | ScalarType::U32 | ScalarType::F32 => 4,
            ScalarType::I64 | ScalarType::U64 | ScalarType::F64 => 8,
        }
    }
    pub fn is_float(self) -> bool {
        matches!(self, ScalarType::F32 | ScalarType::F64)
    }
    /// Decodes one value from exactly `self.size()` bytes.
    pub fn decode(self, bytes: &[u8], endian: Endian) -> Scalar {
        macro_rules! get {
            ($t:ty) => {{
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(&bytes[..std::mem::size_of::<$t>()]);
                match endian {
                    Endian::Little => <$t>::from_le_bytes(a),
                    Endian::Big => <$t>::from_be_bytes(a),
                }
            }};
        }
        match self {
            ScalarType::I8 => Scalar::Int(bytes[0] as i8 as i64),
            ScalarType::U8 => Scalar::Int(bytes[0] as i64),
            ScalarType::I16 => Scalar::Int(get!(i16) as i64),
            ScalarType::U16 => Scalar::Int(get!(u16) as i64),
            ScalarType::I32 => Scalar::Int(get!(i32) as i64),
            ScalarType::U32 => Scalar::Int(get!(u32) as i64),
            ScalarType::I64 => Scalar::Int(get!(i64)),
            ScalarType::U64 => Scalar::Int(get!(u64) as i64),
            ScalarType::F32 => Scalar::Float(get!(f32) as f64),
            ScalarType::F64 => Scalar::Float(get!(f64)),
        }
    }
    /// Parses one value from an ASCII token.
    pub fn parse(self, token: &str) -> Option<Scalar> {
        if self.is_float() {
            token.parse::<f64>().ok().map(Scalar::Float)
        } else {
            token.parse::<i64>().ok().map(Scalar::Int).or_else(|| {
                // Some writers put integral values as "3.0".
                let f = token.parse::<f64>().ok()?;
                (f.fract() == 0.0 && f.abs() < 9.0e15).then_some(Scalar::Int(f as i64))
            })
        }
    }
}

/// Collects decoded scalars of one attribute, keeping integers as integers.
pub(crate) enum ScalarColumn {
    Float(Vec<f32>),
    Int(Vec<i64>),
}

impl ScalarColumn {
    pub fn for_type(ty: ScalarType, capacity: usize) -> Self {
        if ty.is_float() {
            ScalarColumn::Float(Vec::with_capacity(capacity))
        } else {
            ScalarColumn::Int(Vec::with_capacity(capacity))
        }
    }
    pub fn len(&self) -> usize {
        match self {
            ScalarColumn::Float(v) => v.len(),
            ScalarColumn::Int(v) => v.len(),
        }
    }
    pub fn push(&mut self, value: Scalar) {
        match (self, value) {
            (ScalarColumn::Float(v), s) => v.push(s.as_f64() as f32),
            (ScalarColumn::Int(v), Scalar::Int(i)) => v.push(i),
            (ScalarColumn::Int(v), Scalar::Float(f)) => v.push(f as i64),
        }
    }
    pub fn into_data(self) -> super::AttributeData {
        match self {
            ScalarColumn::Float(v) => super::AttributeData::Float(v),
            ScalarColumn::Int(v) => super::AttributeData::Int(v),
        }
    }
}
