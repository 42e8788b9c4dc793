//! Particle file formats: one module per format, one loader that picks the
//! reader by content (magic bytes) first and by extension second.

pub mod bgeo;
mod byte_reader;
mod error;
pub mod ply;
mod raw_frame;
mod sniff;
pub mod text;
pub mod vtk_legacy;
pub mod vtk_xml;

use std::path::Path;

pub use error::{FormatError, Location, ReadError, ReadErrorKind};
pub use raw_frame::{Attribute, AttributeData, RawFrame};

/// A particle file format kanagawa reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Format {
    /// Houdini classic BGEO v5 (partio), gzip or plain.
    Bgeo,
    /// Legacy VTK, ASCII or BINARY.
    VtkLegacy,
    /// VTK XML `.vtu` / `.vtp`.
    VtkXml,
    /// PLY, ASCII or binary.
    Ply,
    /// CSV / whitespace-separated text with a header.
    Text,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Bgeo => "bgeo",
            Format::VtkLegacy => "vtk",
            Format::VtkXml => "vtk-xml",
            Format::Ply => "ply",
            Format::Text => "text",
        }
    }

    /// The format a file name suggests, if any.
    pub fn from_extension(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        let ext = name.rsplit_once('.')?.1;
        Some(match ext {
            "bgeo" | "geo" => Format::Bgeo,
            "vtk" => Format::VtkLegacy,
            "vtu" | "vtp" => Format::VtkXml,
            "ply" => Format::Ply,
            "csv" | "txt" | "xyz" | "dat" | "tsv" => Format::Text,
            _ => return None,
        })
    }

    /// Detects the format from a file's first bytes (after gunzip for gzip
    /// data), falling back to the extension.
    pub fn detect(path: &Path, bytes: &[u8]) -> Option<Format> {
        if bgeo::is_gzip(bytes) || bgeo::has_bgeo_magic(bytes) {
            return Some(Format::Bgeo);
        }
        if vtk_legacy::has_magic(bytes) {
            return Some(Format::VtkLegacy);
        }
        if vtk_xml::has_magic(bytes) {
            return Some(Format::VtkXml);
        }
        if ply::has_magic(bytes) {
            return Some(Format::Ply);
        }
        if text::looks_like_text(bytes) {
            return Some(Format::Text);
        }
        Format::from_extension(path)
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The bytes of a file, decompressed first when they are gzip data.
fn gunzipped<'a>(path: &Path, bytes: &'a [u8]) -> Result<std::borrow::Cow<'a, [u8]>, ReadError> {
    if bgeo::is_gzip(bytes) {
        Ok(bgeo::gunzip(bytes).map_err(|e| e.in_file(path))?.into())
    } else {
        Ok(bytes.into())
    }
}

/// Parses a file's bytes with the reader its content (or name) calls for.
/// Gzip-compressed files of any format are decompressed first.
pub fn parse_bytes(path: &Path, bytes: &[u8]) -> Result<RawFrame, ReadError> {
    let bytes = gunzipped(path, bytes)?;
    let bytes = &bytes[..];
    if bytes.is_empty() {
        return Err(ReadError::new(
            path,
            ReadErrorKind::Malformed("the file is empty".into()),
        ));
    }
    let format = Format::detect(path, bytes)
        .ok_or_else(|| ReadError::new(path, ReadErrorKind::UnknownFormat))?;
    parse_plain_as(format, path, bytes)
}

/// Parses a file's bytes with the reader of `format`, whatever the content
/// looks like (gzip data is decompressed first). The fuzz targets use it to
/// drive one reader each; [`parse_bytes`] picks the reader by content.
pub fn parse_as(format: Format, path: &Path, bytes: &[u8]) -> Result<RawFrame, ReadError> {
    let bytes = gunzipped(path, bytes)?;
    let bytes = &bytes[..];
    parse_plain_as(format, path, bytes)
}

fn parse_plain_as(format: Format, path: &Path, bytes: &[u8]) -> Result<RawFrame, ReadError> {
    let result = match format {
        Format::Bgeo => bgeo::parse(bytes),
        Format::VtkLegacy => vtk_legacy::parse(bytes),
        Format::VtkXml => vtk_xml::parse(bytes),
        Format::Ply => ply::parse(bytes),
        Format::Text => text::parse(bytes),
    };
    let frame = result.map_err(|e| e.in_file(path))?;
    check_attribute_lengths(&frame).map_err(|e| e.in_file(path))?;
    Ok(frame)
}

/// Reads one particle file. A large file its first bytes show not to be
/// one (no known format, no magic number) is refused without reading it
/// whole.
pub fn read_file(path: &Path) -> Result<RawFrame, ReadError> {
    let bytes = sniff::read_unless_refused(path)?;
    parse_bytes(path, &bytes)
}

fn check_attribute_lengths(frame: &RawFrame) -> Result<(), FormatError> {
    for a in &frame.attributes {
        if a.components == 0 || a.data.len() != a.components * frame.positions.len() {
            return Err(FormatError::new(ReadErrorKind::CountMismatch {
                what: format!("values of attribute `{}`", a.name),
                declared: (a.components * frame.positions.len()) as u64,
                found: a.data.len() as u64,
            }));
        }
    }
    Ok(())
}
