//! Runs every conformance vector (tests/data/*.vectors) through the codec both ways: the host
//! bytes decode into lines that parse to commands re-encoding to the same line (or are refused
//! as the expected reply says), and the expected replies parse to responses re-encoding
//! identically and answering their command. The vectors must also cover the whole protocol.

use std::collections::{BTreeSet, HashSet};

use khepera_protocol::vectors::{self, Accept, Case, Expect, Flag, Reply, Step};
use khepera_protocol::{
    AckKind, Command, CommandKind, CommandParseError, Eol, LineDecoder, Profile, Response, Tool,
};

/// What the vectors exercised, to check that they cover the protocol.
#[derive(Default)]
struct Coverage {
    kinds: HashSet<CommandKind>,
    forms: BTreeSet<&'static str>,
    eols: HashSet<Eol>,
    replies: BTreeSet<String>,
    flags: HashSet<Flag>,
}

fn reply_form(r: &Response) -> String {
    match r {
        Response::Ack(kind) => format!("ack {}", kind.letter()),
        Response::Version { .. } => "version".into(),
        Response::Speed { .. } => "speed".into(),
        Response::Position { .. } => "position".into(),
        Response::Analog(_) => "analog".into(),
        Response::MotionStatus { .. } => "motion status".into(),
        Response::Proximity(_) => "proximity".into(),
        Response::Ambient(_) => "ambient".into(),
        Response::BusByte(_) => "bus byte".into(),
        Response::Turret { .. } => "turret".into(),
        Response::CommandNotFound => "command not found".into(),
        Response::Error(m) if m == "Protocol error" => "protocol error".into(),
        Response::Error(_) => "other error".into(),
    }
}

fn command_form(c: &Command) -> Option<&'static str> {
    Some(match c {
        Command::SetProfile(Profile::Both(_)) => "J with 2 arguments",
        Command::SetProfile(Profile::PerWheel { .. }) => "J with 4 arguments",
        Command::Tool(Tool::Restart) => "restart",
        Command::Tool(Tool::Help(None)) => "help",
        Command::Tool(Tool::Help(Some(_))) => "help <module>",
        Command::Tool(Tool::List) => "list",
        Command::Tool(Tool::Serial(_)) => "serial <baud>",
        _ => return None,
    })
}

fn moves(c: &Command) -> bool {
    match *c {
        Command::SetSpeed { left, right } | Command::SetPwm { left, right } => {
            left != 0 || right != 0
        }
        Command::SetPositionTarget { .. } => true,
        _ => false,
    }
}

fn eol_of(bytes: &[u8]) -> Option<(Eol, &[u8])> {
    let (eol, body) = if let Some(body) = bytes.strip_suffix(b"\r\n") {
        (Eol::CrLf, body)
    } else if let Some(body) = bytes.strip_suffix(b"\n") {
        (Eol::Lf, body)
    } else {
        (Eol::Cr, bytes.strip_suffix(b"\r")?)
    };
    (!body.is_empty() && !body.iter().any(|b| *b == b'\r' || *b == b'\n')).then_some((eol, body))
}

/// Checks one reply line the spec fixes (an exact reply or a shape's example) against the
/// command it answers.
fn check_reply(text: &str, command: &Command, cov: &mut Coverage) -> Result<(), String> {
    let reply = Response::parse(text).map_err(|e| format!("reply {text:?} does not parse: {e}"))?;
    let again = reply
        .to_line()
        .map_err(|e| format!("reply {text:?} does not re-encode: {e}"))?;
    if again != text {
        return Err(format!("reply {text:?} re-encodes as {again:?}"));
    }
    let error = matches!(reply, Response::Error(_) | Response::CommandNotFound);
    if !error && !reply.answers(command) {
        return Err(format!("reply {text:?} does not answer {command:?}"));
    }
    cov.replies.insert(reply_form(&reply));
    Ok(())
}

/// True when the expectation is the last line of a tool's output (a banner line), not a reply.
fn is_tool_output(e: &Expect) -> bool {
    e.after_any_lines && e.exact().is_some_and(|t| Response::parse(t).is_err())
}

fn check_case(case: &Case, cov: &mut Coverage) -> Result<(), String> {
    for step in &case.steps {
        if let Step::Send(bytes) = step {
            if let Some((eol, body)) = eol_of(bytes) {
                cov.eols.insert(eol);
                let line = String::from_utf8_lossy(body);
                if let Ok(c) = Command::parse(&line) {
                    if c.to_line().is_ok_and(|l| l == line) && c.encode(eol).unwrap() != *bytes {
                        return Err(format!("{c:?} with {eol:?} does not encode as {bytes:?}"));
                    }
                }
            }
        }
    }
    let mut decoder = LineDecoder::default();
    decoder.push(&case.sent_bytes());
    let lines: Vec<String> = std::iter::from_fn(|| decoder.next_line())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("host bytes do not decode: {e}"))?;
    if decoder.has_partial() {
        return Err("host bytes end in an unterminated line".into());
    }
    let mut expects = case.expectations().peekable();
    let (mut moved, mut clamped, mut lenient, mut last) = (false, false, false, None);
    let mut tool_pending = false;
    let mut extension = false;
    for line in &lines {
        let parsed = Command::parse(line);
        if let Ok(c @ Command::Tool(tool)) = &parsed {
            cov.forms.extend(command_form(c));
            tool_pending = true;
            let flag = match tool {
                Tool::Restart => Some(Flag::Reset),
                Tool::Serial(_) => Some(Flag::Baud),
                _ => None,
            };
            if let Some(flag) = flag.filter(|f| !case.has(*f)) {
                return Err(format!("{line:?} needs the flag {}", flag.name()));
            }
            if expects.peek().is_some_and(|e| is_tool_output(e)) {
                expects.next();
                tool_pending = false;
            }
            continue;
        }
        let expect = expects
            .next()
            .ok_or_else(|| format!("no reply expected for {line:?}"))?;
        if expect.after_any_lines != tool_pending {
            return Err(format!(
                "line {}: any-lines must come exactly after a tool's line",
                expect.line
            ));
        }
        tool_pending = false;
        match (expect.exact(), &parsed) {
            (Some("Command not found"), Err(CommandParseError::Unknown(_))) => {}
            (Some("z,Protocol error"), Err(CommandParseError::Malformed { .. })) => {}
            (_, Err(e)) => {
                return Err(format!(
                    "{line:?} is refused ({e}, unknown: {}) but the robot answers {expect}",
                    e.is_unknown()
                ))
            }
            (Some(text @ ("Command not found" | "z,Protocol error")), Ok(c)) => {
                return Err(format!(
                    "{line:?} parses as {c:?} but the robot answers {text:?}"
                ))
            }
            (_, Ok(c)) => {
                cov.kinds.extend(c.kind());
                cov.forms.extend(command_form(c));
                moved |= moves(c);
                extension |= matches!(
                    c.kind(),
                    Some(CommandKind::ReadBus | CommandKind::WriteBus | CommandKind::Turret)
                );
                last = Some(c.clone());
                match c.to_line() {
                    Err(e) if case.has(Flag::Clamped) => {
                        clamped = true;
                        let _ = e;
                    }
                    Err(e) => return Err(format!("{line:?} parses but does not encode: {e}")),
                    Ok(l) if l == *line => {}
                    Ok(l) if case.has(Flag::Lenient) => {
                        lenient = true;
                        if Command::parse(&l).as_ref() != Ok(c) {
                            return Err(format!("{line:?} re-encodes as {l:?}, which differs"));
                        }
                    }
                    Ok(l) => return Err(format!("{line:?} re-encodes as {l:?}")),
                }
            }
        }
        let cmd = parsed.as_ref().ok();
        let texts: Vec<&str> = match &expect.reply {
            Reply::Exact(text) => vec![text.as_str()],
            Reply::Shape { examples, .. } => examples.iter().map(String::as_str).collect(),
        };
        for text in texts {
            if expect.accept(text) != Accept::Matched {
                return Err(format!("{text:?} does not match its own expectation"));
            }
            match cmd {
                Some(c) => check_reply(text, c, cov)?,
                None => {
                    let r = Response::parse(text).map_err(|e| format!("{text:?}: {e}"))?;
                    if r.to_line().as_deref() != Ok(text) {
                        return Err(format!("{text:?} does not re-encode identically"));
                    }
                    cov.replies.insert(reply_form(&r));
                }
            }
        }
    }
    if let Some(e) = expects.next() {
        return Err(format!(
            "line {}: expected {e}, but nothing was sent for it",
            e.line
        ));
    }
    if tool_pending {
        return Err("a tool's output is never closed by an expectation".into());
    }
    let checks = [
        (Flag::Moves, moved, "moves the robot"),
        (Flag::Extension, extension, "uses R, W or T"),
    ];
    for (flag, seen, what) in checks {
        if case.has(flag) != seen {
            return Err(format!(
                "flag {} but the case {} = {seen}",
                flag.name(),
                what
            ));
        }
    }
    if moved && last != Some(Command::SetSpeed { left: 0, right: 0 }) {
        return Err("a case that moves the robot must end with D,0,0".into());
    }
    if case.has(Flag::Clamped) && !clamped {
        return Err("flag clamped but no line is out of range".into());
    }
    if case.has(Flag::Lenient) && !lenient {
        return Err("flag lenient but every line is canonical".into());
    }
    cov.flags.extend(case.flags.iter().copied());
    Ok(())
}

#[test]
fn every_vector_passes_through_the_codec_both_ways() {
    let files = vectors::builtin().expect("the built-in vector files parse");
    let mut cov = Coverage::default();
    let mut names = HashSet::new();
    let mut failures = Vec::new();
    for (file, vectors) in &files {
        assert!(!vectors.source.is_empty(), "{file}: no source line");
        for case in &vectors.cases {
            assert!(names.insert(case.name.clone()), "case {} twice", case.name);
            if let Err(e) = check_case(case, &mut cov) {
                failures.push(format!("{file}:{} case {}: {e}", case.line, case.name));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "failing vectors:\n{}",
        failures.join("\n")
    );

    let missing: Vec<_> = CommandKind::ALL
        .iter()
        .filter(|k| !cov.kinds.contains(k))
        .collect();
    assert!(missing.is_empty(), "commands without a vector: {missing:?}");
    let forms: BTreeSet<&str> = [
        "J with 2 arguments",
        "J with 4 arguments",
        "restart",
        "help",
        "help <module>",
        "list",
        "serial <baud>",
    ]
    .into();
    assert_eq!(cov.forms, forms, "argument forms and tools covered");
    for eol in [Eol::Lf, Eol::Cr, Eol::CrLf] {
        assert!(
            cov.eols.contains(&eol),
            "no vector ends a command with {eol:?}"
        );
    }
    let mut replies: BTreeSet<String> = AckKind::ALL
        .iter()
        .map(|a| format!("ack {}", a.letter()))
        .collect();
    for form in [
        "version",
        "speed",
        "position",
        "analog",
        "motion status",
        "proximity",
        "ambient",
        "bus byte",
        "turret",
        "command not found",
        "protocol error",
        "other error",
    ] {
        replies.insert(form.into());
    }
    assert_eq!(cov.replies, replies, "reply forms covered");
    let unused: Vec<_> = Flag::ALL
        .iter()
        .filter(|f| !cov.flags.contains(f))
        .collect();
    assert!(unused.is_empty(), "flags no case uses: {unused:?}");
}

#[test]
fn every_data_file_is_built_in() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .expect("tests/data")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vectors"))
        .collect();
    on_disk.sort();
    let mut built_in: Vec<String> = vectors::BUILTIN
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    built_in.sort();
    assert_eq!(on_disk, built_in);
    for (name, text) in vectors::BUILTIN {
        let disk = std::fs::read_to_string(format!("{dir}/{name}")).expect("read");
        assert_eq!(disk, text, "{name}");
    }
}

/// The checker itself must catch wrong vectors.
#[test]
fn wrong_vectors_are_caught() {
    let cases = [
        ("malformed acknowledged", "send \"D,5\\n\"\nreply \"d\\r\\n\""),
        ("unknown as protocol error", "send \"M\\n\"\nreply \"z,Protocol error\\r\\n\""),
        ("malformed as unknown", "send \"D,5\\n\"\nreply \"Command not found\\r\\n\""),
        ("valid refused", "send \"B\\n\"\nreply \"Command not found\\r\\n\""),
        ("wrong reply letter", "send \"D,0,0\\n\"\nreply \"e\\r\\n\""),
        ("reply count", "send \"D,0,0\\n\"\nreply \"d\\r\\n\"\nreply \"d\\r\\n\""),
        ("moves unflagged", "send \"D,1,1\\n\"\nreply \"d\\r\\n\"\nsend \"D,0,0\\n\"\nreply \"d\\r\\n\""),
        ("moves without stop", "flags moves\nsend \"D,1,1\\n\"\nreply \"d\\r\\n\""),
        ("non-canonical unflagged", "send \"D, 0,0\\n\"\nreply \"d\\r\\n\""),
        ("clamped unflagged", "flags moves\nsend \"D,500,0\\n\"\nreply \"d\\r\\n\"\nsend \"D,0,0\\n\"\nreply \"d\\r\\n\""),
        ("bad example", "send \"H\\n\"\nshape \"h,<i32>,<i32>\\r\\n\" \"e,<i32>,<i32>\\r\\n\"\nexample \"e,1,2\\r\\n\""),
        ("tool without any-lines", "send \"list\\nB\\n\"\nshape \"b,<version>,<version>\\r\\n\""),
        ("reset unflagged", "send \"restart\\nB\\n\"\nany-lines\nshape \"b,<version>,<version>\\r\\n\""),
        ("unterminated", "send \"B\"\nshape \"b,<version>,<version>\\r\\n\""),
    ];
    for (what, body) in cases {
        let text = format!("source test\ncase c\n{body}\n");
        let file = vectors::parse(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
        let result = check_case(&file.cases[0], &mut Coverage::default());
        assert!(
            result.is_err(),
            "{what}: the checker accepted a wrong vector"
        );
    }
}

/// The replies the spec writes down (exact lines, first examples) satisfy their own case, and a
/// transcript missing its last reply or carrying one more does not.
#[test]
fn spec_transcripts_satisfy_their_cases() {
    let mut checked = 0;
    for (file, vectors) in vectors::builtin().expect("built-in vectors") {
        for case in &vectors.cases {
            let transcript: Option<Vec<&str>> = case
                .expectations()
                .map(|e| match &e.reply {
                    Reply::Exact(text) => Some(text.as_str()),
                    Reply::Shape { examples, .. } => examples.first().map(String::as_str),
                })
                .collect();
            let Some(mut transcript) = transcript else {
                continue;
            };
            let name = format!("{file} {}", case.name);
            assert_eq!(case.check_replies(&transcript), Ok(()), "{name}");
            let last = transcript.pop().expect("every case expects a reply");
            assert!(
                case.check_replies(&transcript).is_err(),
                "{name}: missing reply"
            );
            transcript.extend([last, last]);
            assert!(
                case.check_replies(&transcript).is_err(),
                "{name}: extra reply"
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 30,
        "only {checked} cases have a full spec transcript"
    );
}
