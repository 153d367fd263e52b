//! The vector file parser: text in, [`VectorFile`] out (the format is in the module docs).

use thiserror::Error;

use super::{Case, Expect, Flag, Reply, Shape, Step, VectorFile};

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
}
