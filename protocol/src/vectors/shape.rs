//! [`Shape`]: the pattern of a reply whose values depend on the robot's state.

use std::fmt;

use thiserror::Error;

/// Why a shape pattern could not be understood.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("shape {pattern:?}: {problem}")]
pub struct ShapeError {
    /// The pattern as written.
    pub pattern: String,
    /// What is wrong with it.
    pub problem: String,
}

/// One piece of a shape.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    /// Text that must appear as written.
    Literal(String),
    /// A decimal integer (optional `-`) within `min..=max`.
    Int { min: i64, max: i64 },
    /// A version text: one or more of `[A-Za-z0-9._-]`.
    Version,
    /// Any printable ASCII up to the end of the line (possibly empty); only last.
    Text,
}

/// The pattern of a reply line whose values depend on the robot's state, e.g. `h,<i32>,<i32>` or
/// `n,<0..1023>x8`.
///
/// Literal characters match themselves; a placeholder in angle brackets matches one field:
///
/// | Placeholder | Matches |
/// |---|---|
/// | `<i32>` | a decimal integer (optional `-`) that fits 32 signed bits |
/// | `<u8>` | an integer 0..=255 |
/// | `<MIN..MAX>` | an integer in `MIN..=MAX` (either bound may be negative) |
/// | `<version>` | one or more of `A-Z a-z 0-9 . _ -` |
/// | `<text>` | the rest of the line, any printable ASCII, possibly empty (last piece only) |
///
/// A placeholder followed by `xN` stands for N copies separated by commas: `<0..1023>x8` is
/// `<0..1023>,<0..1023>,…` eight times. `<` always opens a placeholder. Placeholders match
/// greedily, so a literal after `<i32>` may not start with a digit (nor one after `<version>` with
/// a version character); the parser refuses such patterns.
///
/// ```
/// use khepera_protocol::vectors::Shape;
///
/// let shape = Shape::parse("n,<0..1023>x8").unwrap();
/// assert!(shape.matches("n,0,12,1023,5,6,7,8,9"));
/// assert!(!shape.matches("n,0,12,1024,5,6,7,8,9"));
/// assert!(!shape.matches("n,1,2,3"));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shape {
    pattern: String,
    pieces: Vec<Piece>,
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.pattern)
    }
}

fn is_version_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"._-".contains(&b)
}

fn placeholder(name: &str) -> Option<Piece> {
    Some(match name {
        "i32" => Piece::Int {
            min: i32::MIN.into(),
            max: i32::MAX.into(),
        },
        "u8" => Piece::Int { min: 0, max: 255 },
        "version" => Piece::Version,
        "text" => Piece::Text,
        range => {
            let (min, max) = range.split_once("..")?;
            let (min, max) = (min.parse().ok()?, max.parse().ok()?);
            if min > max {
                return None;
            }
            Piece::Int { min, max }
        }
    })
}

impl Shape {
    /// Parses a pattern (without the line terminator).
    pub fn parse(pattern: &str) -> Result<Shape, ShapeError> {
        let error = |problem: String| ShapeError {
            pattern: pattern.to_string(),
            problem,
        };
        if !pattern.bytes().all(|b| (0x20..=0x7e).contains(&b)) {
            return Err(error("holds a byte outside printable ASCII".into()));
        }
        let mut pieces: Vec<Piece> = Vec::new();
        let mut rest = pattern;
        while !rest.is_empty() {
            if let Some(after) = rest.strip_prefix('<') {
                let (name, tail) = after
                    .split_once('>')
                    .ok_or_else(|| error("a '<' without its '>'".into()))?;
                let piece = placeholder(name)
                    .ok_or_else(|| error(format!("unknown placeholder <{name}>")))?;
                let digits = tail
                    .strip_prefix('x')
                    .map(|t| t.bytes().take_while(u8::is_ascii_digit).count())
                    .unwrap_or(0);
                let (count, tail) = if digits > 0 {
                    let count: usize = tail[1..=digits]
                        .parse()
                        .map_err(|_| error("bad repeat count".into()))?;
                    if !(1..=64).contains(&count) {
                        return Err(error(format!("repeat count {count} is not in 1..=64")));
                    }
                    (count, &tail[1 + digits..])
                } else {
                    (1, tail)
                };
                for i in 0..count {
                    if i > 0 {
                        pieces.push(Piece::Literal(",".into()));
                    }
                    pieces.push(piece.clone());
                }
                rest = tail;
            } else {
                let end = rest.find('<').unwrap_or(rest.len());
                match pieces.last_mut() {
                    Some(Piece::Literal(text)) => text.push_str(&rest[..end]),
                    _ => pieces.push(Piece::Literal(rest[..end].to_string())),
                }
                rest = &rest[end..];
            }
        }
        for pair in pieces.windows(2) {
            let clash = match (&pair[0], &pair[1]) {
                (Piece::Text, _) => Some("<text> must be the last piece"),
                (Piece::Int { .. }, Piece::Literal(l))
                    if l.starts_with(|c: char| c.is_ascii_digit()) =>
                {
                    Some("a digit right after an integer placeholder")
                }
                (Piece::Version, Piece::Literal(l))
                    if l.bytes().next().is_some_and(is_version_byte) =>
                {
                    Some("a version character right after <version>")
                }
                (Piece::Literal(_), Piece::Literal(_)) => None,
                (Piece::Literal(_), _) => None,
                (_, Piece::Literal(_)) => None,
                _ => Some("two placeholders with nothing between them"),
            };
            if let Some(problem) = clash {
                return Err(error(problem.into()));
            }
        }
        Ok(Shape {
            pattern: pattern.to_string(),
            pieces,
        })
    }

    /// The pattern as written.
    pub fn as_str(&self) -> &str {
        &self.pattern
    }

    /// True when `line` (without its terminator) has this shape.
    pub fn matches(&self, line: &str) -> bool {
        let mut rest = line.as_bytes();
        for piece in &self.pieces {
            match piece {
                Piece::Literal(text) => match rest.strip_prefix(text.as_bytes()) {
                    Some(tail) => rest = tail,
                    None => return false,
                },
                Piece::Int { min, max } => {
                    let sign = usize::from(rest.first() == Some(&b'-'));
                    let digits = rest[sign..]
                        .iter()
                        .take_while(|b| b.is_ascii_digit())
                        .count();
                    if digits == 0 || digits > 18 {
                        return false;
                    }
                    let (number, tail) = rest.split_at(sign + digits);
                    let value = std::str::from_utf8(number)
                        .ok()
                        .and_then(|t| t.parse::<i64>().ok());
                    match value {
                        Some(v) if (*min..=*max).contains(&v) => rest = tail,
                        _ => return false,
                    }
                }
                Piece::Version => {
                    let n = rest.iter().take_while(|b| is_version_byte(**b)).count();
                    if n == 0 || n > 32 {
                        return false;
                    }
                    rest = &rest[n..];
                }
                Piece::Text => {
                    if !rest.iter().all(|b| (0x20..=0x7e).contains(b)) {
                        return false;
                    }
                    rest = &[];
                }
            }
        }
        rest.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_match_what_they_should() {
        let cases: &[(&str, &str, bool)] = &[
            ("h,<i32>,<i32>", "h,1234,-5678", true),
            ("h,<i32>,<i32>", "h,2147483647,-2147483648", true),
            ("h,<i32>,<i32>", "h,2147483648,0", false),
            ("h,<i32>,<i32>", "h,1,2,3", false),
            ("h,<i32>,<i32>", "h,1", false),
            ("h,<i32>,<i32>", "h,,1", false),
            ("h,<i32>,<i32>", "h,+1,2", false),
            ("h,<i32>,<i32>", "h,1 ,2", false),
            ("i,<0..1023>", "i,1023", true),
            ("i,<0..1023>", "i,-1", false),
            ("i,<0..1023>", "i,1024", false),
            ("r,<u8>", "r,255", true),
            ("r,<u8>", "r,256", false),
            ("k,<0..1>,1,<i32>,<0..1>,1,<i32>", "k,1,1,0,0,1,-3", true),
            ("k,<0..1>,1,<i32>,<0..1>,1,<i32>", "k,1,0,0,0,1,-3", false),
            ("n,<0..1023>x8", "n,1,2,3,4,5,6,7,8", true),
            ("n,<0..1023>x8", "n,1,2,3,4,5,6,7", false),
            ("n,<0..1023>x8", "n,1,2,3,4,5,6,7,8,9", false),
            ("n,<0..1023>x8", "o,1,2,3,4,5,6,7,8", false),
            ("b,<version>,<version>", "b,5.01,5.00", true),
            ("b,<version>,<version>", "b,5.01", false),
            ("b,<version>,<version>", "b,5.01,", false),
            ("b,<version>,<version>", "b,5 01,5.00", false),
            ("t,1,<text>", "t,1,b,1,0", true),
            ("t,1,<text>", "t,1,", true),
            ("t,1,<text>", "t,2,b", false),
            ("z,<text>", "z,Protocol error", true),
            ("<-5..5>", "-5", true),
            ("<-5..5>", "-6", false),
            ("d", "d", true),
            ("d", "d ", false),
        ];
        for (pattern, line, want) in cases {
            let shape = Shape::parse(pattern).expect(pattern);
            assert_eq!(shape.matches(line), *want, "{pattern} vs {line:?}");
        }
    }

    #[test]
    fn bad_patterns_are_refused() {
        for pattern in [
            "h,<i32",
            "h,<int>",
            "<5..1>",
            "<i32>1",
            "<version>a",
            "<text>,x",
            "<i32><i32>",
            "n,<u8>x0",
            "n,<u8>x65",
            "é",
        ] {
            assert!(Shape::parse(pattern).is_err(), "{pattern}");
        }
    }
}
