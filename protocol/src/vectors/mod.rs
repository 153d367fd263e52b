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

mod shape;

use thiserror::Error;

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

/// A parsed vector file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VectorFile {
    /// Where the cases come from (the `source` line).
    pub source: String,
    /// The cases, in file order.
    pub cases: Vec<Case>,
}

/// A vector file that could not be parsed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}: {message}")]
pub struct VectorError {
    /// The 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Reads one double-quoted string with escapes from the start of `text`; returns the bytes and
/// what follows the closing quote.
fn quoted(text: &str) -> Result<(Vec<u8>, &str), String> {
    let body = text
        .strip_prefix('"')
        .ok_or_else(|| format!("expected a double-quoted string, found {text:?}"))?;
    let mut out = Vec::new();
    let mut chars = body.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => return Ok((out, &body[i + 1..])),
            '\\' => {
                let (_, e) = chars.next().ok_or("a '\\' at the end of the line")?;
                match e {
                    'r' => out.push(b'\r'),
                    'n' => out.push(b'\n'),
                    't' => out.push(b'\t'),
                    '\\' => out.push(b'\\'),
                    '"' => out.push(b'"'),
                    'x' => {
                        let hex: String = (0..2)
                            .filter_map(|_| chars.next().map(|(_, h)| h))
                            .collect();
                        let byte = u8::from_str_radix(&hex, 16)
                            .ok()
                            .filter(|_| hex.len() == 2)
                            .ok_or_else(|| format!("bad escape \\x{hex}"))?;
                        out.push(byte);
                    }
                    other => return Err(format!("unknown escape \\{other}")),
                }
            }
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c as u8),
            c => return Err(format!("{c:?} in a string: write it as an escape")),
        }
    }
    Err("a string without its closing quote".into())
}

/// Reads a reply string: printable ASCII ending in CR LF; returns the line without it.
fn reply_line(text: &str) -> Result<(String, &str), String> {
    let (bytes, rest) = quoted(text)?;
    let body = bytes
        .strip_suffix(b"\r\n")
        .ok_or("a reply must end in \\r\\n (spec 1.3)")?;
    if !body.iter().all(|b| (0x20..=0x7e).contains(b)) {
        return Err("a reply line must be printable ASCII before its \\r\\n".into());
    }
    Ok((body.iter().map(|&b| char::from(b)).collect(), rest))
}

fn no_more(rest: &str) -> Result<(), String> {
    if rest.trim().is_empty() {
        Ok(())
    } else {
        Err(format!(
            "unexpected text after the string: {:?}",
            rest.trim()
        ))
    }
}

struct Builder {
    cases: Vec<Case>,
    any_lines_pending: Option<usize>,
}

impl Builder {
    fn current(&mut self, keyword: &str) -> Result<&mut Case, String> {
        self.cases
            .last_mut()
            .ok_or_else(|| format!("'{keyword}' before the first 'case'"))
    }

    fn finish_case(&mut self) -> Result<(), (usize, String)> {
        if let Some(line) = self.any_lines_pending.take() {
            return Err((
                line,
                "'any-lines' must be followed by a reply or shape".into(),
            ));
        }
        if let Some(case) = self.cases.last() {
            let first_send = case.steps.iter().position(|s| matches!(s, Step::Send(_)));
            let first_expect = case.steps.iter().position(|s| matches!(s, Step::Expect(_)));
            match (first_send, first_expect) {
                (None, _) => return Err((case.line, format!("case {} sends nothing", case.name))),
                (Some(s), Some(e)) if e < s => {
                    return Err((
                        case.line,
                        format!("case {} expects a reply before sending", case.name),
                    ))
                }
                (_, None) => {
                    return Err((case.line, format!("case {} expects no reply", case.name)))
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn line(&mut self, number: usize, keyword: &str, rest: &str) -> Result<(), String> {
        match keyword {
            "case" => {
                let name = rest.trim();
                if name.is_empty()
                    || !name
                        .bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b"_.-".contains(&b))
                {
                    return Err(format!("bad case name {name:?} (use [A-Za-z0-9_.-])"));
                }
                if self.cases.iter().any(|c| c.name == name) {
                    return Err(format!("case {name} defined twice"));
                }
                self.cases.push(Case {
                    name: name.to_string(),
                    about: String::new(),
                    flags: Vec::new(),
                    steps: Vec::new(),
                    line: number,
                });
            }
            "about" => {
                let case = self.current(keyword)?;
                if !case.about.is_empty() {
                    case.about.push(' ');
                }
                case.about.push_str(rest.trim());
            }
            "flags" => {
                let case = self.current(keyword)?;
                for name in rest.split_whitespace() {
                    let flag =
                        Flag::from_name(name).ok_or_else(|| format!("unknown flag {name:?}"))?;
                    if !case.flags.contains(&flag) {
                        case.flags.push(flag);
                    }
                }
            }
            "send" => {
                let (bytes, tail) = quoted(rest)?;
                no_more(tail)?;
                if bytes.is_empty() {
                    return Err("an empty send".into());
                }
                self.current(keyword)?.steps.push(Step::Send(bytes));
            }
            "reply" => {
                let (line, tail) = reply_line(rest)?;
                no_more(tail)?;
                let after_any_lines = self.any_lines_pending.take().is_some();
                self.current(keyword)?.steps.push(Step::Expect(Expect {
                    reply: Reply::Exact(line),
                    after_any_lines,
                    line: number,
                }));
            }
            "shape" => {
                let mut shapes = Vec::new();
                let mut tail = rest.trim_start();
                while !tail.is_empty() {
                    let (pattern, next) = reply_line(tail)?;
                    shapes.push(Shape::parse(&pattern).map_err(|e| e.to_string())?);
                    tail = next.trim_start();
                }
                if shapes.is_empty() {
                    return Err("a shape needs at least one pattern".into());
                }
                let after_any_lines = self.any_lines_pending.take().is_some();
                self.current(keyword)?.steps.push(Step::Expect(Expect {
                    reply: Reply::Shape {
                        shapes,
                        examples: Vec::new(),
                    },
                    after_any_lines,
                    line: number,
                }));
            }
            "example" => {
                let (line, tail) = reply_line(rest)?;
                no_more(tail)?;
                let case = self.current(keyword)?;
                match case.steps.last_mut() {
                    Some(Step::Expect(Expect {
                        reply: Reply::Shape { shapes, examples },
                        ..
                    })) => {
                        if !shapes.iter().any(|s| s.matches(&line)) {
                            return Err(format!("example {line:?} matches none of the shapes"));
                        }
                        examples.push(line);
                    }
                    _ => return Err("'example' must follow a 'shape'".into()),
                }
            }
            "any-lines" => {
                no_more(rest)?;
                self.current(keyword)?;
                if self.any_lines_pending.replace(number).is_some() {
                    return Err("'any-lines' twice in a row".into());
                }
            }
            other => return Err(format!("unknown keyword {other:?}")),
        }
        Ok(())
    }
}

/// Parses one vector file.
pub fn parse(text: &str) -> Result<VectorFile, VectorError> {
    let mut source = None;
    let mut builder = Builder {
        cases: Vec::new(),
        any_lines_pending: None,
    };
    for (index, raw) in text.lines().enumerate() {
        let number = index + 1;
        let error = |message: String| VectorError {
            line: number,
            message,
        };
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (keyword, rest) = line.split_once(' ').unwrap_or((line, ""));
        if source.is_none() {
            if keyword != "source" || rest.trim().is_empty() {
                return Err(error(
                    "the file must start with 'source <where the cases come from>'".into(),
                ));
            }
            source = Some(rest.trim().to_string());
            continue;
        }
        if keyword == "case" {
            builder
                .finish_case()
                .map_err(|(line, message)| VectorError { line, message })?;
        }
        builder.line(number, keyword, rest).map_err(error)?;
    }
    builder
        .finish_case()
        .map_err(|(line, message)| VectorError { line, message })?;
    let source = source.ok_or(VectorError {
        line: 1,
        message: "empty file: it must start with 'source …'".into(),
    })?;
    Ok(VectorFile {
        source,
        cases: builder.cases,
    })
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
    fn escapes() {
        let cases: &[(&str, &[u8])] = &[
            (r#""D,1,2\n""#, b"D,1,2\n"),
            (r#""\r\n\t\\\"""#, b"\r\n\t\\\""),
            (r#""\xff\x00""#, b"\xff\x00"),
        ];
        for (text, want) in cases {
            assert_eq!(quoted(text).unwrap().0, *want, "{text}");
        }
        for bad in [
            r#""abc"#,
            r#""\q""#,
            r#""\x4""#,
            r#""\xzz""#,
            "abc",
            "\"é\"",
        ] {
            assert!(quoted(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn bad_files_are_refused_with_their_line() {
        let cases: &[(&str, usize)] = &[
            ("case a\n", 1),
            ("source s\nsend \"B\\n\"\n", 2),
            ("source s\ncase a\nsend \"B\\n\"\nreply \"b\"\n", 4),
            ("source s\ncase a\nsend \"B\\n\"\nreply \"b\\r\\n\" x\n", 4),
            ("source s\ncase a\nreply \"b\\r\\n\"\nsend \"B\\n\"\n", 2),
            ("source s\ncase a\nsend \"B\\n\"\n", 2),
            ("source s\ncase a\nsend \"B\\n\"\nany-lines\ncase b\n", 4),
            ("source s\ncase a\nsend \"B\\n\"\nexample \"b\\r\\n\"\n", 4),
            (
                "source s\ncase a\nsend \"H\\n\"\nshape \"h,<i32>\\r\\n\"\nexample \"h,x\\r\\n\"\n",
                5,
            ),
            ("source s\ncase a\nflags fast\n", 3),
            (
                "source s\ncase a\nsend \"B\\n\"\nreply \"b\\r\\n\"\ncase a\n",
                5,
            ),
            ("source s\ncase a b\n", 2),
            ("source s\ncase a\nfrobnicate\n", 3),
        ];
        for (text, line) in cases {
            let err = parse(text).expect_err(text);
            assert_eq!(err.line, *line, "{text:?}: {err}");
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
