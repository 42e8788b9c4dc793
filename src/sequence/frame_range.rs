//! A range of frames chosen by the numbers in the file names, resolved to
//! the indices of a sequence: what `--frames` and the export dialog pick.

/// Frames `first..=last` of a sequence, by index (0 = its first file).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    pub first: usize,
    pub last: usize,
}

/// Why a frame range does not fit a sequence.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameRangeError {
    #[error("`{0}` is not a frame number")]
    NotANumber(String),
    #[error("the first frame is after the last")]
    Reversed,
    #[error("the sequence has frames {first}–{last} only")]
    Outside { first: i64, last: i64 },
    #[error("the sequence has no frames")]
    Empty,
}

impl FrameRange {
    /// Every frame of a sequence of `len` frames (`len` ≥ 1).
    pub fn all(len: usize) -> Self {
        Self {
            first: 0,
            last: len.saturating_sub(1),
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
            (Some(first), Some(last)) if first <= last => Ok(Self { first, last }),
            _ => Err(FrameRangeError::Outside {
                first: lowest,
                last: highest,
            }),
        }
    }

    /// Parses `A..B` (inclusive; `A..=B` too), `A..`, `..B` or `A` against
    /// the sorted frame `numbers`.
    pub fn parse(text: &str, numbers: &[i64]) -> Result<Self, FrameRangeError> {
        let (from, to) = parse_bounds(text)?;
        Self::by_numbers(numbers, from, to)
    }

    /// The indices of the range, in order.
    pub fn indices(&self) -> std::ops::RangeInclusive<usize> {
        self.first..=self.last
    }

    /// How many frames the range holds.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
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
        assert_eq!(r("2..5"), Ok(FrameRange { first: 1, last: 3 }));
        assert_eq!(r("2..=5"), Ok(FrameRange { first: 1, last: 3 }));
        assert_eq!(r("4.."), Ok(FrameRange { first: 3, last: 4 }));
        assert_eq!(r("..2"), Ok(FrameRange { first: 0, last: 1 }));
        assert_eq!(r("8"), Ok(FrameRange { first: 4, last: 4 }));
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
        assert_eq!(FrameRange::all(5).indices(), 0..=4);
    }
}
