//! Conformance vectors: exchanges between host and robot, as data shared by the codec's tests,
//! the emulator's tests and the client's `khepera conformance` run.
//!
//! The files live in `protocol/tests/data/*.vectors` and are built into this crate as
//! [`BUILTIN`]. [`parse`] turns one file into a [`VectorFile`] of [`Case`]s; each case is a
//! sequence of [`Step`]s: bytes the host sends, and the reply lines the robot must answer with,
//! either exactly or as a [`Shape`] when the values depend on the robot's state.
//!
//! # The format
//!
//! Line-oriented text. `#` starts a comment line; blank lines are ignored; leading spaces are
//! ignored (indent cases as you like). The first other line is `source <text>`: where the cases
//! come from (spec section or table). Then cases:
//!
//! ```text
//! source khepera-protocol.md §2.4 (example exchanges)
//!
//! case D_spin
//!   about D,5,-5 spins on the spot (§2.4)
//!   flags moves
//!   send "D,5,-5\n"
//!   reply "d\r\n"
//!   send "H\n"
//!   shape "h,<i32>,<i32>\r\n"
//!   example "h,1234,5678\r\n"
//!   send "D,0,0\n"
//!   reply "d\r\n"
//! ```
//!
//! | Line | Meaning |
//! |---|---|
//! | `case <name>` | starts a case; names are `[A-Za-z0-9_.-]+`, unique in the file |
//! | `about <text>` | what the case checks (optional) |
//! | `flags <flag>…` | space-separated [`Flag`]s (optional) |
//! | `send "<bytes>"` | bytes the host writes, terminator included |
//! | `reply "<line>\r\n"` | the exact reply, which must end in CR LF |
//! | `shape "<pattern>\r\n"…` | a reply matching one of the given [`Shape`] patterns |
//! | `example "<line>\r\n"` | a concrete reply the preceding `shape` accepts (the codec test parses it) |
//! | `any-lines` | the next `reply`/`shape` may be preceded by any number of other lines (multi-line tool output, the banner) |
//!
//! Strings are in double quotes with the escapes `\r`, `\n`, `\t`, `\\`, `\"` and `\xHH`.
//!
//! # Running a case
//!
//! Take the steps in order: write the bytes of a `send`; for an expectation, read reply lines
//! (a [`crate::LineDecoder`] strips the CR LF) and feed them to [`Expect::accept`] until it says
//! [`Accept::Matched`]. Commands are answered strictly in order (spec 7), so a case that lists
//! several `send`s before their replies tests pipelining. Empty lines get no reply: a case proves
//! it by expecting only the reply of the next command. Every case leaves the robot stopped.
//!
//! ```
//! use khepera_protocol::vectors::{self, Accept, Step};
//!
//! let file = vectors::parse(
//!     "source example\ncase h\n  send \"H\\n\"\n  shape \"h,<i32>,<i32>\\r\\n\"\n",
//! )
//! .unwrap();
//! let case = &file.cases[0];
//! assert_eq!(case.sent_bytes(), b"H\n");
//! let Step::Expect(expect) = &case.steps[1] else { unreachable!() };
//! assert_eq!(expect.accept("h,12,-4"), Accept::Matched);
//! assert_eq!(expect.accept("h,12"), Accept::Mismatch);
//! ```

mod parse;
mod shape;

use thiserror::Error;

pub use parse::{parse, VectorError};
pub use shape::{Shape, ShapeError};

/// The vector files built into the crate: (file name, text).
pub const BUILTIN: [(&str, &str); 4] = [
    (
        "commands.vectors",
        include_str!("../../tests/data/commands.vectors"),
    ),
    (
        "errors.vectors",
        include_str!("../../tests/data/errors.vectors"),
    ),
    (
        "framing.vectors",
        include_str!("../../tests/data/framing.vectors"),
    ),
    (
        "tools.vectors",
        include_str!("../../tests/data/tools.vectors"),
    ),
];

/// The most lines an `any-lines` expectation may skip before a runner should give up
/// (the banner and the help texts are well below it).
pub const MAX_SKIPPED_LINES: usize = 100;

/// A property of a case that a runner may use to skip it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Flag {
    /// `moves`: the wheels turn (the case stops them again at its end).
    Moves,
    /// `config`: changes controller settings or the position counters (PID gains, profile,
    /// counters, PWM mode).
    Config,
    /// `reset`: restarts the firmware (`restart`).
    Reset,
    /// `baud`: switches the line's baud rate (`serial`).
    Baud,
    /// `extension`: touches the extension bus or a turret.
    Extension,
    /// `clamped`: the host line holds a value beyond the protocol's range; the firmware accepts
    /// and clamps it, the client library refuses to encode it ([`crate::Command::validate`]).
    Clamped,
    /// `lenient`: the host line is a non-canonical spelling (spaces, `+` signs, leading zeros)
    /// that the firmware accepts; re-encoding gives the canonical line.
    Lenient,
    /// `decision`: the expected reply is fixed by this project's decisions (spec 7), not by the
    /// K-Team manuals; a real robot may answer otherwise.
    Decision,
}

impl Flag {
    /// All flags.
    pub const ALL: [Flag; 8] = [
        Flag::Moves,
        Flag::Config,
        Flag::Reset,
        Flag::Baud,
        Flag::Extension,
        Flag::Clamped,
        Flag::Lenient,
        Flag::Decision,
    ];

    /// The flag's name in a vector file.
    pub fn name(self) -> &'static str {
        match self {
            Flag::Moves => "moves",
            Flag::Config => "config",
            Flag::Reset => "reset",
            Flag::Baud => "baud",
            Flag::Extension => "extension",
            Flag::Clamped => "clamped",
            Flag::Lenient => "lenient",
            Flag::Decision => "decision",
        }
    }

    /// The flag of a name.
    pub fn from_name(name: &str) -> Option<Flag> {
        Flag::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// What a reply line must be.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// Exactly this line (the file writes it with its CR LF; stored without).
    Exact(String),
    /// A line matching one of the shapes; `examples` are concrete lines that match.
    Shape {
        /// The alternatives.
        shapes: Vec<Shape>,
        /// Example lines (without CR LF) from the spec, for the codec's tests.
        examples: Vec<String>,
    },
}

/// How a received line fares against an [`Expect`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accept {
    /// The line is the expected reply: go on with the next step.
    Matched,
    /// The line is one of the "any lines" allowed before the reply: read another.
    Skipped,
    /// The line is not what the robot should have answered.
    Mismatch,
}

/// One expected reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expect {
    /// The reply.
    pub reply: Reply,
    /// True when other lines (up to [`MAX_SKIPPED_LINES`]) may come before it (`any-lines`).
    pub after_any_lines: bool,
    /// The line number in the vector file.
    pub line: usize,
}

impl Expect {
    /// True when `line` (without its terminator) is the expected reply.
    pub fn matches(&self, line: &str) -> bool {
        match &self.reply {
            Reply::Exact(text) => line == text,
            Reply::Shape { shapes, .. } => shapes.iter().any(|s| s.matches(line)),
        }
    }

    /// True when `bytes` are exactly the expected reply with its CR LF terminator.
    pub fn matches_bytes(&self, bytes: &[u8]) -> bool {
        match bytes.strip_suffix(b"\r\n") {
            Some(body) if !body.contains(&b'\r') && !body.contains(&b'\n') => {
                std::str::from_utf8(body).is_ok_and(|line| self.matches(line))
            }
            _ => false,
        }
    }

    /// Judges one received line (without its terminator).
    pub fn accept(&self, line: &str) -> Accept {
        if self.matches(line) {
            Accept::Matched
        } else if self.after_any_lines {
            Accept::Skipped
        } else {
            Accept::Mismatch
        }
    }

    /// The exact line, for a [`Reply::Exact`].
    pub fn exact(&self) -> Option<&str> {
        match &self.reply {
            Reply::Exact(text) => Some(text),
            Reply::Shape { .. } => None,
        }
    }
}

impl std::fmt::Display for Expect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.after_any_lines {
            f.write_str("(any lines, then) ")?;
        }
        match &self.reply {
            Reply::Exact(text) => write!(f, "{text:?}"),
            Reply::Shape { shapes, .. } => {
                for (i, s) in shapes.iter().enumerate() {
                    if i > 0 {
                        f.write_str(" or ")?;
                    }
                    write!(f, "{:?}", s.as_str())?;
                }
                Ok(())
            }
        }
    }
}

/// One step of a case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// Bytes the host writes.
    Send(Vec<u8>),
    /// A reply the robot must give.
    Expect(Expect),
}

/// One exchange (or sequence of exchanges) between host and robot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Case {
    /// The case's name, unique in its file.
    pub name: String,
    /// What the case checks (empty when the file says nothing).
    pub about: String,
    /// Its flags.
    pub flags: Vec<Flag>,
    /// Its steps, in order.
    pub steps: Vec<Step>,
    /// The line number of its `case` line.
    pub line: usize,
}

impl Case {
    /// True when the case carries `flag`.
    pub fn has(&self, flag: Flag) -> bool {
        self.flags.contains(&flag)
    }

    /// True when a `--safe` run may play the case on a real robot: it neither moves the robot,
    /// restarts it, nor changes the baud rate.
    pub fn is_safe(&self) -> bool {
        !(self.has(Flag::Moves) || self.has(Flag::Reset) || self.has(Flag::Baud))
    }

    /// All the bytes the host sends, in order.
    pub fn sent_bytes(&self) -> Vec<u8> {
        self.steps
            .iter()
            .filter_map(|s| match s {
                Step::Send(bytes) => Some(bytes.as_slice()),
                Step::Expect(_) => None,
            })
            .flatten()
            .copied()
            .collect()
    }

    /// The expected replies, in order.
    pub fn expectations(&self) -> impl Iterator<Item = &Expect> {
        self.steps.iter().filter_map(|s| match s {
            Step::Expect(e) => Some(e),
            Step::Send(_) => None,
        })
    }
}

/// Why received replies do not satisfy a case ([`Case::check_replies`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CaseMismatch {
    /// A line is not the expected reply.
    #[error("line {line} of the vectors expects {expected}, got {got:?}")]
    Wrong {
        /// The expectation's line in the vector file.
        line: usize,
        /// The expectation, as text.
        expected: String,
        /// The line received.
        got: String,
    },
    /// The replies ended before this expectation was met.
    #[error("line {line} of the vectors expects {expected}, but no more replies came")]
    Missing {
        /// The expectation's line in the vector file.
        line: usize,
        /// The expectation, as text.
        expected: String,
    },
    /// More lines came than the case expects.
    #[error("an extra reply {got:?} after the last expected one")]
    Extra {
        /// The first extra line.
        got: String,
    },
    /// More than [`MAX_SKIPPED_LINES`] lines came before an `any-lines` reply.
    #[error("line {line} of the vectors: more than {MAX_SKIPPED_LINES} lines before {expected}")]
    TooManySkipped {
        /// The expectation's line in the vector file.
        line: usize,
        /// The expectation, as text.
        expected: String,
    },
}

impl Case {
    /// Checks the complete list of reply lines (terminators stripped) received for this case,
    /// e.g. from an in-process firmware handler: every expectation met in order, at most
    /// [`MAX_SKIPPED_LINES`] extra lines before each `any-lines` one, nothing left over.
    pub fn check_replies<S: AsRef<str>>(&self, received: &[S]) -> Result<(), CaseMismatch> {
        let mut lines = received.iter().map(AsRef::as_ref);
        for expect in self.expectations() {
            let mut skipped = 0;
            loop {
                let Some(line) = lines.next() else {
                    return Err(CaseMismatch::Missing {
                        line: expect.line,
                        expected: expect.to_string(),
                    });
                };
                match expect.accept(line) {
                    Accept::Matched => break,
                    Accept::Skipped if skipped < MAX_SKIPPED_LINES => skipped += 1,
                    Accept::Skipped => {
                        return Err(CaseMismatch::TooManySkipped {
                            line: expect.line,
                            expected: expect.to_string(),
                        })
                    }
                    Accept::Mismatch => {
                        return Err(CaseMismatch::Wrong {
                            line: expect.line,
                            expected: expect.to_string(),
                            got: line.to_string(),
                        })
                    }
                }
            }
        }
        match lines.next() {
            Some(extra) => Err(CaseMismatch::Extra {
                got: extra.to_string(),
            }),
            None => Ok(()),
        }
    }
}

/// A parsed vector file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VectorFile {
    /// Where the cases come from (the `source` line).
    pub source: String,
    /// The cases, in file order.
    pub cases: Vec<Case>,
}

/// Parses every file of [`BUILTIN`]: (file name, parsed file).
pub fn builtin() -> Result<Vec<(&'static str, VectorFile)>, VectorError> {
    BUILTIN
        .iter()
        .map(|(name, text)| {
            parse(text)
                .map(|file| (*name, file))
                .map_err(|e| VectorError {
                    line: e.line,
                    message: format!("{name}: {}", e.message),
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_replies_follows_the_expectations() {
        let file = parse(
            "source s\ncase a\nsend \"D,0,0\\nlist\\nH\\n\"\nreply \"d\\r\\n\"\nany-lines\nshape \"h,<i32>,<i32>\\r\\n\"\n",
        )
        .unwrap();
        let case = &file.cases[0];
        let many: Vec<String> = (0..=MAX_SKIPPED_LINES)
            .map(|i| format!("module {i}"))
            .collect();
        let too_many: Vec<&str> = std::iter::once("d")
            .chain(many.iter().map(String::as_str))
            .chain(["h,1,2"])
            .collect();
        let cases: &[(&[&str], Option<&str>)] = &[
            (&["d", "h,1,2"], None),
            (&["d", "list of", "modules", "h,1,2"], None),
            (&["e", "h,1,2"], Some("wrong")),
            (&["d"], Some("missing")),
            (&["d", "h,1,2", "d"], Some("extra")),
            (&too_many, Some("too many")),
        ];
        for (received, want) in cases {
            let got = case.check_replies(received).err().map(|e| match e {
                CaseMismatch::Wrong { .. } => "wrong",
                CaseMismatch::Missing { .. } => "missing",
                CaseMismatch::Extra { .. } => "extra",
                CaseMismatch::TooManySkipped { .. } => "too many",
            });
            assert_eq!(got, *want, "{received:?}");
        }
    }

    #[test]
    fn any_lines_skips_until_the_reply() {
        let file = parse("source s\ncase a\nsend \"help\\nB\\n\"\nany-lines\nshape \"b,<version>,<version>\\r\\n\"\n")
            .unwrap();
        let expect = file.cases[0].expectations().next().unwrap();
        assert_eq!(expect.accept("Help text"), Accept::Skipped);
        assert_eq!(expect.accept("b,1,2"), Accept::Matched);
        assert!(expect.matches_bytes(b"b,1,2\r\n"));
        assert!(!expect.matches_bytes(b"b,1,2\n"));
        assert!(!expect.matches_bytes(b"b,1,2\r\nb,1,2\r\n"));
    }
}
