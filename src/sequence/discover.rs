//! Finding the frames of a sequence: a folder, a pattern such as
//! `ParticleData_Fluid_{}.bgeo`, `frame_####.vtk` or `frame_%04d.ply`, or a
//! single file. Frames come in natural (numeric) order; gaps in the
//! numbering are reported.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::formats::{Format, ReadError, ReadErrorKind};

/// One frame file of a sequence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameFile {
    /// The frame number in the file name (0 when the name has none).
    pub number: i64,
    pub path: PathBuf,
}

/// The frames found for an input, with what a user should hear about them.
#[derive(Debug, Clone)]
pub struct Discovered {
    pub files: Vec<FrameFile>,
    /// The pattern the files follow, e.g. `.../ParticleData_Fluid_{}.bgeo`.
    pub pattern: String,
    /// Missing frame numbers, as inclusive ranges.
    pub gaps: Vec<(i64, i64)>,
    pub warnings: Vec<String>,
}

enum Placeholder {
    /// `{}` or `%d`: any run of digits.
    Any,
    /// `####` or `%04d`: at least this many digits (exactly, when padded).
    Padded(usize),
}

struct Pattern {
    dir: PathBuf,
    prefix: String,
    suffix: String,
    placeholder: Placeholder,
}

fn parse_pattern(input: &Path) -> Option<Pattern> {
    let name = input.file_name()?.to_str()?;
    let dir = input
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    if let Some(at) = name.find("{}") {
        return Some(Pattern {
            dir,
            prefix: name[..at].into(),
            suffix: name[at + 2..].into(),
            placeholder: Placeholder::Any,
        });
    }
    if let Some(at) = name.find('#') {
        let len = name[at..].chars().take_while(|&c| c == '#').count();
        return Some(Pattern {
            dir,
            prefix: name[..at].into(),
            suffix: name[at + len..].into(),
            placeholder: Placeholder::Padded(len),
        });
    }
    if let Some(at) = name.find('%') {
        let rest = &name[at + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if rest[digits.len()..].starts_with('d') {
            let placeholder = match digits.trim_start_matches('0').parse::<usize>() {
                Ok(width) if digits.starts_with('0') => Placeholder::Padded(width),
                _ => Placeholder::Any,
            };
            return Some(Pattern {
                dir,
                prefix: name[..at].into(),
                suffix: rest[digits.len() + 1..].into(),
                placeholder,
            });
        }
    }
    None
}

impl Pattern {
    fn matches(&self, name: &str) -> Option<i64> {
        let middle = name
            .strip_prefix(&self.prefix)?
            .strip_suffix(&self.suffix)?;
        if middle.is_empty() || !middle.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        if let Placeholder::Padded(width) = self.placeholder {
            let ok = middle.len() == width || (middle.len() > width && !middle.starts_with('0'));
            if !ok {
                return None;
            }
        }
        middle.parse().ok()
    }
}

/// Splits a file name at its last run of digits: (`{}`-pattern, number).
fn split_number(name: &str) -> (String, Option<i64>) {
    let bytes = name.as_bytes();
    let Some(end) = bytes.iter().rposition(|b| b.is_ascii_digit()) else {
        return (name.to_string(), None);
    };
    let start = bytes[..=end]
        .iter()
        .rposition(|b| !b.is_ascii_digit())
        .map_or(0, |i| i + 1);
    let number = name[start..=end].parse().ok();
    (
        format!("{}{{}}{}", &name[..start], &name[end + 1..]),
        number,
    )
}

fn is_particle_file(path: &Path) -> bool {
    path.is_file() && Format::from_extension(path).is_some()
}

fn read_dir_sorted(dir: &Path) -> Result<Vec<PathBuf>, ReadError> {
    let entries = std::fs::read_dir(dir).map_err(|e| ReadError::new(dir, ReadErrorKind::Io(e)))?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| ReadError::new(dir, ReadErrorKind::Io(e)))?;
        paths.push(entry.path());
    }
    paths.sort();
    Ok(paths)
}

fn gaps_of(numbers: &[i64]) -> Vec<(i64, i64)> {
    numbers
        .windows(2)
        .filter(|w| w[1] > w[0] + 1)
        .map(|w| (w[0] + 1, w[1] - 1))
        .collect()
}

fn finish(mut files: Vec<FrameFile>, pattern: String, mut warnings: Vec<String>) -> Discovered {
    files.sort_by(|a, b| a.number.cmp(&b.number).then_with(|| a.path.cmp(&b.path)));
    let mut deduped: Vec<FrameFile> = Vec::with_capacity(files.len());
    for file in files {
        if let Some(last) = deduped.last()
            && last.number == file.number
        {
            warnings.push(format!(
                "frame {} appears twice ({} and {}); using the first",
                file.number,
                last.path.display(),
                file.path.display()
            ));
            continue;
        }
        deduped.push(file);
    }
    let numbers: Vec<i64> = deduped.iter().map(|f| f.number).collect();
    let gaps = gaps_of(&numbers);
    for &(a, b) in &gaps {
        warnings.push(if a == b {
            format!("frame {a} is missing")
        } else {
            format!("frames {a}–{b} are missing")
        });
    }
    Discovered {
        files: deduped,
        pattern,
        gaps,
        warnings,
    }
}

/// Scans a folder for the largest group of numbered particle files.
fn discover_folder(dir: &Path, depth: usize) -> Result<Discovered, ReadError> {
    let paths = read_dir_sorted(dir)?;
    let mut groups: BTreeMap<String, Vec<FrameFile>> = BTreeMap::new();
    for path in paths.iter().filter(|p| is_particle_file(p)) {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (key, number) = split_number(&name);
        groups.entry(key).or_default().push(FrameFile {
            number: number.unwrap_or(0),
            path: path.clone(),
        });
    }
    if groups.is_empty() {
        if depth == 0 {
            // SPlisHSPlasH writes into output/partio and output/vtk: look one level down.
            let mut subdirs: Vec<&PathBuf> = paths.iter().filter(|p| p.is_dir()).collect();
            let rank = |p: &PathBuf| match p.file_name().and_then(|n| n.to_str()) {
                Some("partio") => 0,
                Some("vtk") => 1,
                _ => 2,
            };
            subdirs.sort_by_key(|p| rank(p));
            for sub in subdirs {
                if let Ok(mut found) = discover_folder(sub, depth + 1) {
                    found
                        .warnings
                        .insert(0, format!("using the frames in {}", sub.display()));
                    return Ok(found);
                }
            }
        }
        return Err(ReadError::new(dir, ReadErrorKind::EmptyFolder));
    }
    let (best_key, _) = groups
        .iter()
        .max_by(|a, b| a.1.len().cmp(&b.1.len()).then_with(|| b.0.cmp(a.0)))
        .map(|(k, v)| (k.clone(), v.len()))
        .expect("groups is not empty");
    let mut warnings = Vec::new();
    for (key, files) in &groups {
        if *key != best_key {
            warnings.push(format!(
                "ignoring {} other file(s) named like {key}",
                files.len()
            ));
        }
    }
    let files = groups.remove(&best_key).expect("best group exists");
    Ok(finish(
        files,
        dir.join(&best_key).display().to_string(),
        warnings,
    ))
}

/// Finds the frames for an input: a folder, a pattern, or one file.
pub fn discover(input: &Path) -> Result<Discovered, ReadError> {
    if input.is_dir() {
        return discover_folder(input, 0);
    }
    if input.is_file() {
        let name = input
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (_, number) = split_number(&name);
        let files = vec![FrameFile {
            number: number.unwrap_or(0),
            path: input.to_path_buf(),
        }];
        return Ok(finish(files, input.display().to_string(), Vec::new()));
    }
    if let Some(pattern) = parse_pattern(input) {
        if !pattern.dir.is_dir() {
            let e = std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "the folder of the pattern does not exist",
            );
            return Err(ReadError::new(&pattern.dir, ReadErrorKind::Io(e)));
        }
        let mut files = Vec::new();
        for path in read_dir_sorted(&pattern.dir)? {
            let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
                continue;
            };
            if let Some(number) = pattern.matches(name)
                && path.is_file()
            {
                files.push(FrameFile { number, path });
            }
        }
        if files.is_empty() {
            return Err(ReadError::new(input, ReadErrorKind::NoMatch));
        }
        return Ok(finish(files, input.display().to_string(), Vec::new()));
    }
    let e = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or folder");
    Err(ReadError::new(input, ReadErrorKind::Io(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_the_last_number() {
        assert_eq!(
            split_number("ParticleData_Fluid_12.bgeo"),
            ("ParticleData_Fluid_{}.bgeo".into(), Some(12))
        );
        assert_eq!(
            split_number("frame_0007.vtk"),
            ("frame_{}.vtk".into(), Some(7))
        );
        assert_eq!(
            split_number("particles.ply"),
            ("particles.ply".into(), None)
        );
    }

    #[test]
    fn patterns_match_their_numbers() {
        let p = parse_pattern(Path::new("out/ParticleData_Fluid_{}.bgeo")).unwrap();
        assert_eq!(p.matches("ParticleData_Fluid_12.bgeo"), Some(12));
        assert_eq!(p.matches("ParticleData_Fluid_.bgeo"), None);
        assert_eq!(p.matches("ParticleData_Fluid2_12.bgeo"), None);
        let p = parse_pattern(Path::new("frame_####.vtk")).unwrap();
        assert_eq!(p.matches("frame_0042.vtk"), Some(42));
        assert_eq!(p.matches("frame_12345.vtk"), Some(12345));
        assert_eq!(p.matches("frame_42.vtk"), None);
        let p = parse_pattern(Path::new("f_%03d.ply")).unwrap();
        assert_eq!(p.matches("f_007.ply"), Some(7));
        let p = parse_pattern(Path::new("f_%d.ply")).unwrap();
        assert_eq!(p.matches("f_7.ply"), Some(7));
    }

    #[test]
    fn gaps_are_ranges() {
        assert_eq!(gaps_of(&[1, 2, 5, 6, 8]), vec![(3, 4), (7, 7)]);
        assert!(gaps_of(&[3, 4, 5]).is_empty());
    }
}
