//! Plans: the sequence of wheel moves the controller commands, one FastSLAM step per move.
//!
//! The report's two paths are built in ([`Plan::builtin`]: `fig11`, `fig15`); any other path is a
//! plan file, one instruction a line:
//!
//! ```text
//! # comments start with '#'; blank lines are ignored
//! straight 10 12        # 12 steps of 10 mm on each wheel (a negative length drives backwards)
//! turn right 90 10      # a 90° turn in place, split into 10 equal steps
//! turn left             # a 90° turn to the left as one step (the angle defaults to 90, the steps to 1)
//! wheels 5 -5 3         # 3 steps of 5 mm on the left wheel and -5 mm on the right
//! ```
//!
//! `explore:SECONDS` is the reactive wall-following plan of [`super::explore`]: its steps are
//! decided from the readings while the robot moves, so [`Plan::steps`] is empty and
//! [`Plan::explore`] holds its settings.
//!
//! A turn of 90° is 41.65 mm per wheel in opposite directions (the report's value, a 53 mm wheel
//! base); other angles scale linearly. "right" is clockwise seen from above: left wheel forward.

use std::fmt;
use std::path::Path;

use thiserror::Error;

use super::explore::Explore;
use crate::input::{read_text, InputError};

/// Wheel travel per wheel for a 90° turn in place, mm (the report's value).
pub const QUARTER_TURN_MM: f64 = 41.65;

/// Largest wheel travel of a single step, mm (a plan is a sequence of small moves).
pub const MAX_STEP_MM: f64 = 1000.0;

/// Largest number of steps a plan may have.
pub const MAX_STEPS: usize = 100_000;

/// Largest plan file read, bytes.
pub const MAX_PLAN_BYTES: u64 = 1 << 20;

/// What a step does, for labels and plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StepKind {
    /// Both wheels the same way.
    Straight,
    /// In place, wheels opposite.
    Turn,
    /// Any other wheel combination.
    Wheels,
}

/// One commanded move: the travel of each wheel, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Left wheel travel, mm (positive forward).
    pub left_mm: f64,
    /// Right wheel travel, mm (positive forward).
    pub right_mm: f64,
    /// What kind of move this is.
    pub kind: StepKind,
}

impl Step {
    /// A straight step of `mm` on each wheel.
    pub fn straight(mm: f64) -> Step {
        Step {
            left_mm: mm,
            right_mm: mm,
            kind: StepKind::Straight,
        }
    }

    /// A turn in place by `degrees` (positive = left, counter-clockwise).
    pub fn turn(degrees: f64) -> Step {
        let mm = degrees / 90.0 * QUARTER_TURN_MM;
        Step {
            left_mm: -mm,
            right_mm: mm,
            kind: StepKind::Turn,
        }
    }
}

/// A named sequence of steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The plan's name (`fig11`, `fig15` or the file name).
    pub name: String,
    /// The steps, in order (empty for an exploration).
    pub steps: Vec<Step>,
    /// The exploration behaviour that decides the steps instead (`explore:SECONDS`).
    pub explore: Option<Explore>,
}

/// Why a plan could not be loaded.
#[derive(Debug, Error)]
pub enum PlanError {
    /// The file could not be read, or is larger than [`MAX_PLAN_BYTES`].
    #[error(transparent)]
    Input(#[from] InputError),
    /// A line is not a valid instruction.
    #[error("{source_name}:{line}: {message} (in {text:?}); expected 'straight MM [COUNT]', 'turn left|right [DEGREES [STEPS]]' or 'wheels LEFT_MM RIGHT_MM [COUNT]'")]
    Line {
        /// The plan's name (file name).
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// The line's text.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// The plan has no steps.
    #[error("plan {0} has no steps")]
    Empty(String),
    /// The plan has more than [`MAX_STEPS`] steps.
    #[error("plan {0} has more than {MAX_STEPS} steps")]
    TooLong(String),
    /// `explore:SECONDS` with bad seconds.
    #[error("plan {0}")]
    Explore(String),
    /// Neither a built-in name nor an existing file.
    #[error("unknown plan {0:?}: use fig11, fig15, explore:SECONDS or the path of a plan file")]
    Unknown(String),
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.explore {
            Some(e) => write!(
                f,
                "{} (wall following for {} s of motion)",
                self.name, e.seconds
            ),
            None => write!(f, "{} ({} steps)", self.name, self.steps.len()),
        }
    }
}

/// The report's figure 11 path (the simple sensor model): 12 straight steps of 10 mm, a 90° right
/// turn as 10 steps, 10 straight, turn, 12 straight, turn, 19 straight.
pub const FIG11: &str = "\
straight 10 12
turn right 90 10
straight 10 10
turn right 90 10
straight 10 12
turn right 90 10
straight 10 19
";

/// The report's figure 15 path (the look-up table): 20 straight steps of 10 mm, a 90° right turn
/// as one step, 20, turn, 20, turn, 31, turn, 33, turn, 28.
pub const FIG15: &str = "\
straight 10 20
turn right
straight 10 20
turn right
straight 10 20
turn right
straight 10 31
turn right
straight 10 33
turn right
straight 10 28
";

impl Plan {
    /// A built-in plan by name (`fig11`, `fig15`).
    pub fn builtin(name: &str) -> Option<Plan> {
        let text = match name {
            "fig11" => FIG11,
            "fig15" => FIG15,
            _ => return None,
        };
        Some(Plan::parse(name, text).expect("built-in plans are valid"))
    }

    /// A built-in name, `explore:SECONDS` or the path of a plan file.
    pub fn load(spec: &str) -> Result<Plan, PlanError> {
        if let Some(plan) = Plan::builtin(spec) {
            return Ok(plan);
        }
        if let Some(explore) = Explore::parse(spec) {
            return Ok(Plan {
                name: spec.to_string(),
                steps: Vec::new(),
                explore: Some(explore.map_err(PlanError::Explore)?),
            });
        }
        let path = Path::new(spec);
        if !path.exists() {
            return Err(PlanError::Unknown(spec.to_string()));
        }
        Plan::from_file(path)
    }

    /// Reads a plan file.
    pub fn from_file(path: &Path) -> Result<Plan, PlanError> {
        let text = read_text(path, MAX_PLAN_BYTES, "plan files")?;
        Plan::parse(&path.display().to_string(), &text)
    }

    /// Parses plan text; `name` names the source in errors.
    pub fn parse(name: &str, text: &str) -> Result<Plan, PlanError> {
        let mut steps = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let err = |message: String| PlanError::Line {
                source_name: name.to_string(),
                line: i + 1,
                text: raw.trim().to_string(),
                message,
            };
            let (step, count) = parse_line(content).map_err(err)?;
            if steps.len() + count > MAX_STEPS {
                return Err(PlanError::TooLong(name.to_string()));
            }
            steps.extend(std::iter::repeat_n(step, count));
        }
        if steps.is_empty() {
            return Err(PlanError::Empty(name.to_string()));
        }
        Ok(Plan {
            name: name.to_string(),
            steps,
            explore: None,
        })
    }

    /// The plan as text in the file format (one line per step).
    pub fn to_text(&self) -> String {
        self.steps
            .iter()
            .map(|s| format!("wheels {} {}\n", s.left_mm, s.right_mm))
            .collect()
    }
}

fn number(word: Option<&str>, what: &str) -> Result<Option<f64>, String> {
    match word {
        None => Ok(None),
        Some(w) => match w.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(format!("{what} {w:?} is not a number")),
        },
    }
}

fn count(word: Option<&str>, what: &str) -> Result<usize, String> {
    match word {
        None => Ok(1),
        Some(w) => match w.parse::<usize>() {
            Ok(n) if (1..=MAX_STEPS).contains(&n) => Ok(n),
            _ => Err(format!(
                "{what} {w:?} is not a whole number in 1..={MAX_STEPS}"
            )),
        },
    }
}

fn check_mm(mm: f64, what: &str) -> Result<f64, String> {
    if mm.abs() > MAX_STEP_MM {
        Err(format!(
            "{what} {mm} mm is beyond ±{MAX_STEP_MM} mm per step"
        ))
    } else {
        Ok(mm)
    }
}

fn parse_line(content: &str) -> Result<(Step, usize), String> {
    let mut words = content.split_whitespace();
    let keyword = words.next().unwrap_or("").to_ascii_lowercase();
    let result = match keyword.as_str() {
        "straight" => {
            let mm = number(words.next(), "length")?.ok_or("missing the length in mm")?;
            let n = count(words.next(), "count")?;
            (Step::straight(check_mm(mm, "length")?), n)
        }
        "turn" => {
            let sign = match words.next().map(str::to_ascii_lowercase).as_deref() {
                Some("left") => 1.0,
                Some("right") => -1.0,
                Some(other) => {
                    return Err(format!("turn direction {other:?} is not left or right"))
                }
                None => return Err("missing the turn direction (left or right)".into()),
            };
            let degrees = number(words.next(), "angle")?.unwrap_or(90.0);
            if !(degrees > 0.0 && degrees <= 360.0) {
                return Err(format!("angle {degrees} is not in (0, 360] degrees"));
            }
            let n = count(words.next(), "step count")?;
            let step = Step::turn(sign * degrees / n as f64);
            check_mm(step.left_mm, "wheel travel")?;
            (step, n)
        }
        "wheels" => {
            let l = number(words.next(), "left travel")?
                .ok_or("missing the left wheel travel in mm")?;
            let r = number(words.next(), "right travel")?
                .ok_or("missing the right wheel travel in mm")?;
            let n = count(words.next(), "count")?;
            let kind = if (l - r).abs() < 1e-9 {
                StepKind::Straight
            } else if (l + r).abs() < 1e-9 {
                StepKind::Turn
            } else {
                StepKind::Wheels
            };
            let step = Step {
                left_mm: check_mm(l, "left travel")?,
                right_mm: check_mm(r, "right travel")?,
                kind,
            };
            (step, n)
        }
        other => return Err(format!("unknown instruction {other:?}")),
    };
    if let Some(extra) = words.next() {
        return Err(format!("unexpected {extra:?} at the end"));
    }
    if result.0.left_mm.abs() < 1e-9 && result.0.right_mm.abs() < 1e-9 {
        return Err("a step must move at least one wheel".into());
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn builtin_plans_follow_the_report() {
        // (name, steps, straight steps, turn steps, total left-wheel turn travel)
        let cases = [
            ("fig11", 83, 53, 30, 3.0 * QUARTER_TURN_MM),
            ("fig15", 157, 152, 5, 5.0 * QUARTER_TURN_MM),
        ];
        for (name, n, straight, turns, turn_mm) in cases {
            let plan = Plan::builtin(name).unwrap();
            assert_eq!(plan.steps.len(), n, "{name}");
            let s: Vec<_> = plan
                .steps
                .iter()
                .filter(|s| s.kind == StepKind::Straight)
                .collect();
            let t: Vec<_> = plan
                .steps
                .iter()
                .filter(|s| s.kind == StepKind::Turn)
                .collect();
            assert_eq!((s.len(), t.len()), (straight, turns), "{name}");
            assert!(s
                .iter()
                .all(|s| close(s.left_mm, 10.0) && close(s.right_mm, 10.0)));
            // right turns: left wheel forward, right wheel backward
            assert!(t
                .iter()
                .all(|s| s.left_mm > 0.0 && close(s.left_mm, -s.right_mm)));
            assert!(
                close(t.iter().map(|s| s.left_mm).sum::<f64>(), turn_mm),
                "{name}"
            );
        }
        let fig11 = Plan::builtin("fig11").unwrap();
        assert!(close(fig11.steps[12].left_mm, 4.165));
        assert!(close(
            Plan::builtin("fig15").unwrap().steps[20].left_mm,
            41.65
        ));
        assert!(Plan::builtin("fig12").is_none());
    }

    #[test]
    fn plan_file_forms() {
        let text = "# a plan\n\nstraight 10 2 # two steps\nturn left 90 3\nturn right\nwheels 5 -2\nSTRAIGHT -5\n";
        let plan = Plan::parse("p.txt", text).unwrap();
        let want = [
            (10.0, 10.0, StepKind::Straight),
            (10.0, 10.0, StepKind::Straight),
            (
                -QUARTER_TURN_MM / 3.0,
                QUARTER_TURN_MM / 3.0,
                StepKind::Turn,
            ),
            (
                -QUARTER_TURN_MM / 3.0,
                QUARTER_TURN_MM / 3.0,
                StepKind::Turn,
            ),
            (
                -QUARTER_TURN_MM / 3.0,
                QUARTER_TURN_MM / 3.0,
                StepKind::Turn,
            ),
            (QUARTER_TURN_MM, -QUARTER_TURN_MM, StepKind::Turn),
            (5.0, -2.0, StepKind::Wheels),
            (-5.0, -5.0, StepKind::Straight),
        ];
        assert_eq!(plan.steps.len(), want.len());
        for (s, (l, r, k)) in plan.steps.iter().zip(want) {
            assert!(
                close(s.left_mm, l) && close(s.right_mm, r) && s.kind == k,
                "{s:?}"
            );
        }
        let again = Plan::parse("again", &plan.to_text()).unwrap();
        assert_eq!(again.steps.len(), plan.steps.len());
    }

    #[test]
    fn bad_plans_name_the_line() {
        let cases = [
            ("straight 10\njump 3\n", 2, "unknown instruction"),
            ("straight\n", 1, "missing the length"),
            ("straight ten\n", 1, "not a number"),
            ("straight 10 0\n", 1, "whole number"),
            ("straight 10 2.5\n", 1, "whole number"),
            ("\n\nturn up\n", 3, "not left or right"),
            ("turn left 400\n", 1, "not in (0, 360]"),
            ("turn\n", 1, "missing the turn direction"),
            ("wheels 1\n", 1, "missing the right wheel"),
            ("straight 10 1 extra\n", 1, "unexpected"),
            ("straight 5000\n", 1, "beyond"),
            ("wheels 0 0\n", 1, "at least one wheel"),
            ("straight nan\n", 1, "not a number"),
        ];
        for (text, line, fragment) in cases {
            let err = Plan::parse("bad.plan", text).unwrap_err();
            let msg = err.to_string();
            assert!(
                matches!(err, PlanError::Line { line: l, .. } if l == line),
                "{text:?}: {msg}"
            );
            assert!(
                msg.contains(fragment) && msg.contains(&format!("bad.plan:{line}")),
                "{text:?}: {msg}"
            );
        }
        assert!(matches!(
            Plan::parse("e", "# nothing\n"),
            Err(PlanError::Empty(_))
        ));
        assert!(matches!(
            Plan::parse("l", "straight 1 100000\nstraight 1\n"),
            Err(PlanError::TooLong(_))
        ));
        assert!(matches!(
            Plan::load("/nonexistent/plan"),
            Err(PlanError::Unknown(_))
        ));
        assert!(matches!(
            Plan::load("explore:-3"),
            Err(PlanError::Explore(_))
        ));
        let e = Plan::load("explore:90").unwrap();
        assert!(e.steps.is_empty() && e.explore.is_some_and(|x| x.seconds == 90.0));
    }
}
