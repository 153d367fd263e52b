//! The conformance suite `khepera conformance` runs against any port, emulator or real robot:
//! the protocol's vectors (`protocol/tests/data/*.vectors`, built into the codec) played byte for
//! byte, then behaviour through the client: a `C` move reaches its target and `K` reports it, `K`
//! modes after `D`/`C`/`P`, pipelining, resynchronisation after garbage, local range refusal.
//!
//! Each exchange of a vector, and each behaviour check, is run again when it fails (up to the
//! client's retries), so a line with rare corrupted bytes still passes while a robot that
//! answers wrongly every time fails.

use std::time::Duration;

use khepera_protocol::vectors::{self, Accept, Case, Flag, Step, MAX_SKIPPED_LINES};
use khepera_protocol::{Command, ControlMode, Profile, WheelProfile};

use super::error::ClientError;
use super::sync::Client;
use super::transport::Transport;

/// How to run the suite.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Skip everything that moves the robot, restarts it, changes its baud rate or touches the
    /// extension bus.
    pub safe: bool,
    /// Runs per check before it fails (1 = no rerun).
    pub attempts: u32,
    /// How long a `C,1000,1000` move may take before the move check fails.
    pub move_limit: Duration,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            safe: false,
            attempts: 4,
            move_limit: Duration::from_secs(20),
        }
    }
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckResult {
    /// `vectors/<file>/<case>` or `behaviour/<name>`.
    pub name: String,
    /// True when it passed.
    pub passed: bool,
    /// Runs it took (the last one is the one reported).
    pub attempts: u32,
    /// What was checked, or what went wrong.
    pub detail: String,
}

impl CheckResult {
    /// The one-line form: `PASS name (detail)` or `FAIL name: detail`.
    pub fn line(&self) -> String {
        let retries = if self.attempts > 1 {
            format!(" [{} runs]", self.attempts)
        } else {
            String::new()
        };
        if self.passed {
            format!("PASS {}{retries}", self.name)
        } else {
            format!("FAIL {}{retries}: {}", self.name, self.detail)
        }
    }

    /// The JSON form, one object.
    pub fn json(&self) -> String {
        format!(
            "{{\"check\":{},\"pass\":{},\"attempts\":{},\"detail\":{}}}",
            json_string(&self.name),
            self.passed,
            self.attempts,
            json_string(&self.detail)
        )
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

type Check<T> = fn(&mut Client<T>, &Options) -> Result<String, String>;

fn err(e: ClientError) -> String {
    e.to_string()
}

/// Splits a case into exchanges: one or more sends, then the replies they get.
fn exchanges(case: &Case) -> Vec<&[Step]> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..case.steps.len() {
        if matches!(case.steps[i], Step::Send(_)) && matches!(case.steps[i - 1], Step::Expect(_)) {
            out.push(&case.steps[start..i]);
            start = i;
        }
    }
    if start < case.steps.len() {
        out.push(&case.steps[start..]);
    }
    out
}

/// Plays one exchange: writes its sends, reads its replies; `Err` with the first mismatch.
fn play_exchange<T: Transport>(client: &mut Client<T>, steps: &[Step]) -> Result<usize, String> {
    let line_timeout = client.config().timeout_for(&Command::ReadProximity);
    let tool_timeout = client.config().tool_timeout;
    let mut checked = 0;
    for step in steps {
        match step {
            Step::Send(bytes) => client.send_bytes(bytes).map_err(err)?,
            Step::Expect(expect) => {
                let mut skipped = 0;
                loop {
                    // Multi-line output may take a while to start; once it flows, each line
                    // comes within an ordinary line timeout.
                    let timeout = if expect.after_any_lines && skipped == 0 {
                        tool_timeout
                    } else {
                        line_timeout
                    };
                    let line = match client.read_line(timeout).map_err(err)? {
                        None => return Err(format!("expected {expect}, got nothing")),
                        Some(Err(e)) => format!("<{e}>"),
                        Some(Ok(line)) => line,
                    };
                    match expect.accept(&line) {
                        Accept::Matched => break,
                        Accept::Skipped if skipped < MAX_SKIPPED_LINES => skipped += 1,
                        _ => return Err(format!("expected {expect}, got {line:?}")),
                    }
                }
                checked += 1;
            }
        }
    }
    Ok(checked)
}

/// Plays one vector case, each exchange retried (after a drain) up to `attempts` times, so a
/// line with rare corrupted bytes passes while a robot that answers wrongly every time fails.
/// Returns the summary and the most runs an exchange needed.
fn play_case<T: Transport>(
    client: &mut Client<T>,
    case: &Case,
    attempts: u32,
) -> (Result<String, String>, u32) {
    let mut checked = 0;
    let mut most = 1;
    for (index, steps) in exchanges(case).into_iter().enumerate() {
        let mut outcome = Err(String::new());
        for attempt in 1..=attempts.max(1) {
            // Stale input can only be there at the start of a case or after a failed attempt.
            if index == 0 || attempt > 1 {
                if let Err(e) = client.discard_input() {
                    return (Err(err(e)), attempt);
                }
            }
            outcome = play_exchange(client, steps);
            most = most.max(attempt);
            if outcome.is_ok() {
                break;
            }
        }
        match outcome {
            Ok(n) => checked += n,
            Err(e) => return (Err(e), most),
        }
    }
    (Ok(format!("{checked} replies")), most)
}

fn skip_reason(case: &Case, options: &Options, baud: u32) -> Option<&'static str> {
    if options.safe && (!case.is_safe() || case.has(Flag::Extension)) {
        return Some("--safe");
    }
    if case.has(Flag::Baud) && baud != 9600 {
        return Some("changes the baud rate (runs at 9600 only)");
    }
    None
}

fn move_reaches_target<T: Transport>(c: &mut Client<T>, o: &Options) -> Result<String, String> {
    c.set_speed(0, 0).map_err(err)?;
    c.set_position_counters(0, 0).map_err(err)?;
    c.set_profile(Profile::PerWheel {
        left: WheelProfile::RESET,
        right: WheelProfile::RESET,
    })
    .map_err(err)?;
    c.move_to(1000, 1000).map_err(err)?;
    let status = c
        .wait_on_target(o.move_limit, Duration::from_millis(20))
        .map_err(err)?;
    let h = c.read_position().map_err(err)?;
    c.set_speed(0, 0).map_err(err)?;
    let modes = [status.left.mode, status.right.mode];
    if modes != [ControlMode::Position; 2] {
        return Err(format!("K modes {modes:?} after C, expected position"));
    }
    if (h.left - 1000).abs() > 10 || (h.right - 1000).abs() > 10 {
        return Err(format!("H = {},{} after C,1000,1000", h.left, h.right));
    }
    Ok(format!("C,1000,1000 on target, H = {},{}", h.left, h.right))
}

fn modes_follow_commands<T: Transport>(c: &mut Client<T>, _: &Options) -> Result<String, String> {
    let steps: [(Command, ControlMode); 4] = [
        (Command::SetSpeed { left: 3, right: 3 }, ControlMode::Speed),
        (
            Command::SetPwm {
                left: 40,
                right: 40,
            },
            ControlMode::Pwm,
        ),
        (
            Command::SetPositionTarget { left: 0, right: 0 },
            ControlMode::Position,
        ),
        (Command::SetSpeed { left: 0, right: 0 }, ControlMode::Speed),
    ];
    let mut seen = Vec::new();
    for (command, want) in steps {
        c.execute(&command).map_err(err)?;
        let k = c.motion_status().map_err(err)?;
        let line = command.to_line().unwrap_or_default();
        if k.left.mode != want || k.right.mode != want {
            let _ = c.stop();
            return Err(format!(
                "after {line}: K modes {:?}/{:?}, expected {want:?}",
                k.left.mode, k.right.mode
            ));
        }
        seen.push(line);
    }
    Ok(format!("K modes right after {}", seen.join(", ")))
}

fn pipelining<T: Transport>(c: &mut Client<T>, _: &Options) -> Result<String, String> {
    let commands = [
        Command::ReadVersion,
        Command::ReadSpeed,
        Command::ReadPosition,
        Command::ReadMotionStatus,
        Command::ReadProximity,
        Command::ReadAmbient,
    ];
    let results = c.pipeline_once(&commands);
    for (command, result) in commands.iter().zip(&results) {
        if let Err(e) = result {
            return Err(format!("{}: {e}", command.to_line().unwrap_or_default()));
        }
    }
    Ok(format!(
        "{} commands sent back to back, answered in order",
        commands.len()
    ))
}

fn resynchronises<T: Transport>(c: &mut Client<T>, _: &Options) -> Result<String, String> {
    let garbage: [&[u8]; 3] = [b"\xff\xfe\x01garbage\n", &[b'Q'; 300], b"D,1,2,3,4,5\n"];
    for bytes in garbage {
        c.send_bytes(bytes).map_err(err)?;
        c.send_bytes(b"\n").map_err(err)?;
        c.discard_input().map_err(err)?;
        c.version()
            .map_err(|e| format!("after {:?}: {e}", bytes.escape_ascii().to_string()))?;
    }
    Ok("B answers after non-ASCII bytes, an overlong line and a malformed command".into())
}

fn refuses_out_of_range<T: Transport>(c: &mut Client<T>, _: &Options) -> Result<String, String> {
    let refused = [
        c.set_speed(128, 0).is_err(),
        c.set_pwm(0, -256).is_err(),
        c.read_analog(7).is_err(),
        c.read_bus(64).is_err(),
    ];
    if refused.iter().all(|r| *r) {
        Ok("D 128, P -256, I 7, R 64 refused before sending".into())
    } else {
        Err(format!("not all refused: {refused:?}"))
    }
}

fn behaviour_checks<T: Transport>(safe: bool) -> Vec<(&'static str, bool, Check<T>)> {
    let all: Vec<(&'static str, bool, Check<T>)> = vec![
        ("pipelining", false, pipelining::<T>),
        ("resynchronisation", false, resynchronises::<T>),
        ("range_refused_locally", false, refuses_out_of_range::<T>),
        (
            "c_reaches_target_and_k_reports_it",
            true,
            move_reaches_target::<T>,
        ),
        ("k_modes_after_d_p_c", true, modes_follow_commands::<T>),
    ];
    all.into_iter()
        .filter(|(_, moves, _)| !(safe && *moves))
        .collect()
}

fn rerun(attempts: u32, mut check: impl FnMut() -> Result<String, String>) -> (bool, u32, String) {
    let mut last = String::new();
    for attempt in 1..=attempts.max(1) {
        match check() {
            Ok(detail) => return (true, attempt, detail),
            Err(detail) => last = detail,
        }
    }
    (false, attempts.max(1), last)
}

/// Runs the suite; `report` sees each result as it is known. Returns every result.
pub fn run<T: Transport>(
    client: &mut Client<T>,
    options: &Options,
    mut report: impl FnMut(&CheckResult),
) -> Vec<CheckResult> {
    let mut results = Vec::new();
    let mut push = |r: CheckResult, results: &mut Vec<CheckResult>| {
        report(&r);
        results.push(r);
    };
    let baud = client.config().baud;
    match vectors::builtin() {
        Err(e) => push(
            CheckResult {
                name: "vectors".into(),
                passed: false,
                attempts: 1,
                detail: format!("the built-in vectors do not parse: {e}"),
            },
            &mut results,
        ),
        Ok(files) => {
            for (file, parsed) in files {
                let file = file.trim_end_matches(".vectors");
                for case in &parsed.cases {
                    if let Some(why) = skip_reason(case, options, baud) {
                        log::info!("skipped vectors/{file}/{}: {why}", case.name);
                        continue;
                    }
                    let (outcome, attempts) = play_case(client, case, options.attempts);
                    let passed = outcome.is_ok();
                    let detail = match outcome {
                        Ok(summary) => summary,
                        Err(e) if case.has(Flag::Decision) => format!(
                            "{e} (the expected reply is a project decision, spec 7: a real \
                             robot may answer otherwise)"
                        ),
                        Err(e) => e,
                    };
                    push(
                        CheckResult {
                            name: format!("vectors/{file}/{}", case.name),
                            passed,
                            attempts,
                            detail,
                        },
                        &mut results,
                    );
                }
            }
        }
    }
    for (name, _, check) in behaviour_checks::<T>(options.safe) {
        let (passed, attempts, detail) = rerun(options.attempts, || check(client, options));
        push(
            CheckResult {
                name: format!("behaviour/{name}"),
                passed,
                attempts,
                detail,
            },
            &mut results,
        );
    }
    if !options.safe {
        let _ = client.stop();
    }
    results
}
