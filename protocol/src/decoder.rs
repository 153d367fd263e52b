//! [`LineDecoder`]: bytes in, complete lines out, bounded and resynchronising.

use std::collections::VecDeque;

use crate::error::LineError;

/// The default maximum line length: longer than any reply of the protocol (an `n,…` line is at
/// most 42 characters, a `t,…` line about 140), short enough to bound memory.
pub const DEFAULT_MAX_LINE: usize = 256;

/// Splits a byte stream into lines, for either end of the wire.
///
/// CR, LF and CR LF all end a line; empty lines are skipped. A line longer than the limit is
/// discarded up to its terminator and reported once as [`LineError::TooLong`]; a line holding a
/// byte outside printable ASCII (0x20..=0x7e; tabs and other control bytes included) is reported
/// as [`LineError::NotAscii`]. Decoding then resumes at
/// the next line: one bad line never costs the following ones.
///
/// ```
/// use khepera_protocol::LineDecoder;
///
/// let mut decoder = LineDecoder::new(64);
/// decoder.push(b"h,12,-3\r\nd\r");
/// assert_eq!(decoder.next_line(), Some(Ok("h,12,-3".to_string())));
/// assert_eq!(decoder.next_line(), Some(Ok("d".to_string())));
/// assert_eq!(decoder.next_line(), None);
/// ```
#[derive(Debug, Clone)]
pub struct LineDecoder {
    max_line: usize,
    input: VecDeque<u8>,
    line: Vec<u8>,
    length: usize,
    bad_byte: Option<(u8, usize)>,
}

impl Default for LineDecoder {
    fn default() -> Self {
        LineDecoder::new(DEFAULT_MAX_LINE)
    }
}

impl LineDecoder {
    /// A decoder whose lines hold at most `max_line` bytes (at least 1).
    pub fn new(max_line: usize) -> LineDecoder {
        let max_line = max_line.max(1);
        LineDecoder {
            max_line,
            input: VecDeque::new(),
            // Not `with_capacity(max_line)`: a huge limit must not allocate (or abort) up front.
            line: Vec::new(),
            length: 0,
            bad_byte: None,
        }
    }

    /// The maximum line length.
    pub fn max_line(&self) -> usize {
        self.max_line
    }

    /// Appends received bytes. They are decoded lazily by [`LineDecoder::next_line`]; memory is
    /// bounded by what was pushed and not yet pulled plus one line of at most `max_line` bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.input.extend(bytes);
    }

    /// True when a line has started but not ended, or input awaits decoding.
    pub fn has_partial(&self) -> bool {
        self.length > 0 || !self.input.is_empty()
    }

    /// Forgets everything buffered, as after draining a line to resynchronise.
    pub fn clear(&mut self) {
        self.input.clear();
        self.reset_line();
    }

    fn reset_line(&mut self) {
        self.line.clear();
        self.length = 0;
        self.bad_byte = None;
    }

    /// The next complete line, its error, or `None` when more bytes are needed.
    pub fn next_line(&mut self) -> Option<Result<String, LineError>> {
        while let Some(byte) = self.input.pop_front() {
            if byte == b'\r' || byte == b'\n' {
                if self.length == 0 {
                    continue;
                }
                let result = if self.length > self.max_line {
                    Err(LineError::TooLong {
                        limit: self.max_line,
                        length: self.length,
                    })
                } else if let Some((byte, offset)) = self.bad_byte {
                    Err(LineError::NotAscii { byte, offset })
                } else {
                    Ok(self.line.iter().map(|&b| char::from(b)).collect())
                };
                self.reset_line();
                return Some(result);
            }
            if !(0x20..=0x7e).contains(&byte) && self.bad_byte.is_none() {
                self.bad_byte = Some((byte, self.length));
            }
            if self.length < self.max_line {
                self.line.push(byte);
            }
            self.length = self.length.saturating_add(1);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(decoder: &mut LineDecoder) -> Vec<Result<String, LineError>> {
        std::iter::from_fn(|| decoder.next_line()).collect()
    }

    #[test]
    fn terminators_and_empty_lines() {
        let cases: &[(&[u8], &[&str])] = &[
            (b"a\r\n", &["a"]),
            (b"a\n", &["a"]),
            (b"a\r", &["a"]),
            (b"a\n\rb\r\r\n\nc", &["a", "b"]),
            (b"\r\n\r\n", &[]),
        ];
        for (input, want) in cases {
            let mut d = LineDecoder::new(16);
            d.push(input);
            let got: Vec<String> = all(&mut d)
                .into_iter()
                .map(|r| r.expect("ok line"))
                .collect();
            assert_eq!(&got, want, "{input:?}");
        }
    }

    #[test]
    fn overlong_line_is_reported_once_and_decoding_resumes() {
        let mut d = LineDecoder::new(4);
        d.push(b"abcdefghij\r\nok\r\n");
        assert_eq!(
            all(&mut d),
            vec![
                Err(LineError::TooLong {
                    limit: 4,
                    length: 10
                }),
                Ok("ok".to_string())
            ]
        );
    }

    #[test]
    fn non_ascii_is_an_error_for_that_line_only() {
        let mut d = LineDecoder::new(16);
        d.push(b"h,1\xff2\r\nh,3,4\r\n");
        assert_eq!(
            all(&mut d),
            vec![
                Err(LineError::NotAscii {
                    byte: 0xff,
                    offset: 3
                }),
                Ok("h,3,4".to_string())
            ]
        );
    }

    #[test]
    fn bytes_split_anywhere_give_the_same_lines() {
        let stream = b"b,5.01,5.00\r\nn,1,2,3,4,5,6,7,8\r\nd\r\n";
        for chunk in 1..stream.len() {
            let mut d = LineDecoder::new(64);
            let mut got = Vec::new();
            for piece in stream.chunks(chunk) {
                d.push(piece);
                got.extend(all(&mut d));
            }
            assert_eq!(got.len(), 3, "chunk size {chunk}");
            assert!(got.iter().all(Result::is_ok), "chunk size {chunk}");
        }
    }
}
