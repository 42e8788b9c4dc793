//! Refusing a file from its first bytes: a large file that is no particle
//! file (a video, an archive, random bytes) is rejected after reading
//! [`HEAD`] bytes, never read into memory whole. The error is the one the
//! whole file would give: only what the first bytes already decide is
//! refused here.

use std::io::Read;
use std::path::Path;

use super::{Format, ReadError, ReadErrorKind, bgeo, parse_bytes, ply, vtk_legacy};

/// How much of a file is read before deciding whether to read the rest.
pub(crate) const HEAD: usize = 64 * 1024;

/// The bytes of `path`, unless its first [`HEAD`] bytes already show it
/// cannot be read: then that error.
pub(crate) fn read_unless_refused(path: &Path) -> Result<Vec<u8>, ReadError> {
    let io = |e| ReadError::new(path, ReadErrorKind::Io(e));
    let mut file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len <= HEAD as u64 {
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        return Ok(bytes);
    }
    let mut head = vec![0; HEAD];
    file.read_exact(&mut head).map_err(io)?;
    if let Some(error) = refuse_from_head(path, &head) {
        return Err(error);
    }
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(usize::try_from(len).unwrap_or(usize::MAX))
        .map_err(|_| {
            ReadError::new(
                path,
                ReadErrorKind::Malformed(format!("the file ({len} bytes) does not fit in memory")),
            )
        })?;
    bytes.extend_from_slice(&head);
    file.read_to_end(&mut bytes).map_err(io)?;
    Ok(bytes)
}

/// The error the whole file would give when its first bytes decide it: no
/// known format; a BGEO, legacy VTK or PLY file without its magic bytes
/// (each reader checks them first); a text file whose first bytes are not
/// UTF-8. `None`: read the whole file.
pub(crate) fn refuse_from_head(path: &Path, head: &[u8]) -> Option<ReadError> {
    if bgeo::is_gzip(head) {
        return None;
    }
    let Some(format) = Format::detect(path, head) else {
        return Some(ReadError::new(path, ReadErrorKind::UnknownFormat));
    };
    let decided = match format {
        // A classic BGEO magic: the rest decides. (The newer JSON BGEO is
        // refused at byte 0, as a wrong magic is.)
        Format::Bgeo => !head.starts_with(b"Bgeo"),
        Format::VtkLegacy => !vtk_legacy::has_magic(head),
        Format::Ply => !ply::has_magic(head),
        Format::Text => std::str::from_utf8(head).is_err_and(|e| e.error_len().is_some()),
        Format::VtkXml => false,
    };
    if decided {
        parse_bytes(path, head).err()
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file larger than [`HEAD`] that its first bytes decide gives the
    /// error the whole file gives, without being read whole.
    #[test]
    fn a_large_file_its_first_bytes_decide_gives_the_whole_files_error() {
        let dir = tempfile::tempdir().unwrap();
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let noise: Vec<u8> = (0..3 * HEAD)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        for name in [
            "noise.bin",
            "noise.bgeo",
            "noise.ply",
            "noise.vtk",
            "noise.csv",
        ] {
            let path = dir.path().join(name);
            std::fs::write(&path, &noise).unwrap();
            let head = refuse_from_head(&path, &noise[..HEAD])
                .unwrap_or_else(|| panic!("{name} is not refused from its first bytes"));
            let whole = parse_bytes(&path, &noise).unwrap_err();
            assert_eq!(head.to_string(), whole.to_string(), "{name}");
            assert_eq!(
                super::super::read_file(&path).unwrap_err().to_string(),
                whole.to_string()
            );
        }
        // A real magic (or gzip) leaves the decision to the whole file.
        let mut bgeo = b"Bgeo".to_vec();
        bgeo.extend_from_slice(&noise);
        assert!(refuse_from_head(Path::new("a.bgeo"), &bgeo[..HEAD]).is_none());
        let mut gz = vec![0x1f, 0x8b];
        gz.extend_from_slice(&noise);
        assert!(refuse_from_head(Path::new("a.bgeo.gz"), &gz[..HEAD]).is_none());
    }
}
