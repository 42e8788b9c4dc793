//! The frames chosen by the numbers in the file names, resolved to the
//! indices of a sequence: what `--frames` and the export dialog pick — a
//! range (`A..B`, `A..`, `..B`, `A`), a range with a step (`1..100:5`: 1,
//! 6, 11, …) or a list of numbers (`3,7,12`).

/// Frames of a sequence, by index (0 = its first file), in order: every
/// `step`-th of `first..=last`, or the listed ones.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameRange {
    /// The first and the last frame chosen.
    pub first: usize,
    pub last: usize,
    pick: Pick,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Pick {
    /// first, first + step, … up to last.
    Every(usize),
    /// These indices, ascending, without repeats.
    List(Vec<usize>),
}

/// Why a frame range does not fit a sequence.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameRangeError {
    #[error("`{0}` is not a frame number")]
    NotANumber(String),
    #[error("`{0}` is not a step (a whole number of at least 1)")]
    NotAStep(String),
    #[error("the first frame is after the last")]
    Reversed,
    #[error("the sequence has frames {first}–{last} only")]
    Outside { first: i64, last: i64 },
    #[error("the sequence has no frame {number} (its frames are {first}–{last})")]
    NoSuchFrame { number: i64, first: i64, last: i64 },
    #[error("the sequence has no frames")]
    Empty,
}

impl FrameRange {
    /// Every frame of a sequence of `len` frames (`len` ≥ 1).
    pub fn all(len: usize) -> Self {
        Self::span(0, len.saturating_sub(1))
    }

    /// Frames `first..=last` by index.
    pub fn span(first: usize, last: usize) -> Self {
        Self {
            first,
            last: last.max(first),
            pick: Pick::Every(1),
        }
    }

    /// The frames whose numbers lie in `from..=to` (an open end: the
    /// sequence's first or last frame), among the sorted frame `numbers`.
    pub fn by_numbers(
        numbers: &[i64],
        from: Option<i64>,
        to: Option<i64>,
    ) -> Result<Self, FrameRangeError> {
        let (Some(&lowest), Some(&highest)) = (numbers.first(), numbers.last()) else {
            return Err(FrameRangeError::Empty);
        };
        let (a, b) = (from.unwrap_or(lowest), to.unwrap_or(highest));
        if a > b {
            return Err(FrameRangeError::Reversed);
        }
        let first = numbers.iter().position(|&n| n >= a);
        let last = numbers.iter().rposition(|&n| n <= b);
        match (first, last) {
            (Some(first), Some(last)) if first <= last => Ok(Self::span(first, last)),
            _ => Err(FrameRangeError::Outside {
                first: lowest,
                last: highest,
            }),
        }
    }

    /// Parses `A..B` (inclusive; `A..=B` too), `A..`, `..B` or `A`, each
    /// optionally with a step (`A..B:S`: every S-th file from A), or a
    /// list `A,B,C` (each a frame number of the sequence), against the
    /// sorted frame `numbers`.
    pub fn parse(text: &str, numbers: &[i64]) -> Result<Self, FrameRangeError> {
        let (Some(&lowest), Some(&highest)) = (numbers.first(), numbers.last()) else {
            return Err(FrameRangeError::Empty);
        };
        if text.contains(',') {
            let mut list = Vec::new();
            for part in text.split(',') {
                let part = part.trim();
                let number: i64 = part
                    .parse()
                    .map_err(|_| FrameRangeError::NotANumber(part.to_string()))?;
                let index =
                    numbers
                        .binary_search(&number)
                        .map_err(|_| FrameRangeError::NoSuchFrame {
                            number,
                            first: lowest,
                            last: highest,
                        })?;
                list.push(index);
            }
            list.sort_unstable();
            list.dedup();
            return Ok(Self {
                first: list[0],
                last: *list.last().expect("at least one"),
                pick: Pick::List(list),
            });
        }
        let (range, step) = match text.rsplit_once(':') {
            Some((range, step)) => {
                let step = step.trim();
                let s: usize = step
                    .parse()
                    .ok()
                    .filter(|&s| s >= 1)
                    .ok_or_else(|| FrameRangeError::NotAStep(step.to_string()))?;
                (range, s)
            }
            None => (text, 1),
        };
        let (from, to) = parse_bounds(range)?;
        let mut r = Self::by_numbers(numbers, from, to)?;
        r.pick = Pick::Every(step);
        // The last frame chosen is the last one the step reaches.
        r.last = r.first + (r.last - r.first) / step * step;
        Ok(r)
    }

    /// The indices chosen, in order.
    pub fn indices(&self) -> Vec<usize> {
        match &self.pick {
            Pick::Every(step) => (self.first..=self.last).step_by(*step).collect(),
            Pick::List(list) => list.clone(),
        }
    }

    /// How many frames are chosen.
    pub fn len(&self) -> usize {
        match &self.pick {
            Pick::Every(step) => (self.last - self.first) / step + 1,
            Pick::List(list) => list.len(),
        }
    }

    /// Never true: a range holds at least one frame.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The two ends of `A..B`, `A..`, `..B` or `A`.
fn parse_bounds(text: &str) -> Result<(Option<i64>, Option<i64>), FrameRangeError> {
    let parse = |s: &str| -> Result<Option<i64>, FrameRangeError> {
        let s = s.trim();
        if s.is_empty() {
            Ok(None)
        } else {
            s.parse::<i64>()
                .map(Some)
                .map_err(|_| FrameRangeError::NotANumber(s.to_string()))
        }
    };
    match text.split_once("..") {
        Some((a, b)) => Ok((parse(a)?, parse(b.trim_start_matches('='))?)),
        None => {
            let n = parse(text)?;
            Ok((n, n))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NUMBERS: [i64; 5] = [1, 2, 3, 5, 8];

    #[test]
    fn numbers_resolve_to_indices() {
        let r = |t: &str| FrameRange::parse(t, &NUMBERS);
        assert_eq!(r("2..5"), Ok(FrameRange::span(1, 3)));
        assert_eq!(r("2..=5"), Ok(FrameRange::span(1, 3)));
        assert_eq!(r("4.."), Ok(FrameRange::span(3, 4)));
        assert_eq!(r("..2"), Ok(FrameRange::span(0, 1)));
        assert_eq!(r("8"), Ok(FrameRange::span(4, 4)));
        // A gap in the numbers: 4 is between files 3 and 5.
        assert_eq!(r("4"), Err(FrameRangeError::Outside { first: 1, last: 8 }));
        assert_eq!(
            r("9..12"),
            Err(FrameRangeError::Outside { first: 1, last: 8 })
        );
        assert_eq!(r("5..2"), Err(FrameRangeError::Reversed));
        assert_eq!(r("x..3"), Err(FrameRangeError::NotANumber("x".into())));
        assert_eq!(FrameRange::parse("1", &[]), Err(FrameRangeError::Empty));
        assert_eq!(r("2..5").unwrap().len(), 3);
        assert_eq!(FrameRange::all(5).indices(), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn steps_and_lists_pick_frames_by_number() {
        let numbers: Vec<i64> = (1..=100).collect();
        let r = FrameRange::parse("1..100:5", &numbers).unwrap();
        assert_eq!(r.indices(), (0..100).step_by(5).collect::<Vec<_>>());
        assert_eq!((r.first, r.last, r.len()), (0, 95, 20));
        let r = FrameRange::parse("..10:4", &numbers).unwrap();
        assert_eq!(r.indices(), vec![0, 4, 8]);
        let r = FrameRange::parse("12, 3,7,7", &numbers).unwrap();
        assert_eq!(r.indices(), vec![2, 6, 11]);
        assert_eq!((r.first, r.last, r.len()), (2, 11, 3));
        // The numbers with a gap: 4 is not a frame.
        assert_eq!(
            FrameRange::parse("3,4", &NUMBERS),
            Err(FrameRangeError::NoSuchFrame {
                number: 4,
                first: 1,
                last: 8
            })
        );
        assert_eq!(
            FrameRange::parse("1..8:0", &NUMBERS),
            Err(FrameRangeError::NotAStep("0".into()))
        );
        assert_eq!(
            FrameRange::parse("1..8:x", &NUMBERS),
            Err(FrameRangeError::NotAStep("x".into()))
        );
        assert_eq!(
            FrameRange::parse("3,x", &NUMBERS),
            Err(FrameRangeError::NotANumber("x".into()))
        );
    }
}
