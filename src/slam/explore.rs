//! The exploration plan (`--plan explore:SECONDS`): reactive right-hand wall following on the IR
//! readings, Braitenberg-style, that keeps the sensors busy and comes back to where it met its
//! first wall so the loop can close.
//!
//! * **Seek**: straight ahead until a front sensor (2, 3) or the front-right one (4) sees
//!   something.
//! * **Follow** (the wall on the right): blocked ahead (sensors 2/3, or 4 at the front-right) →
//!   turn left in place; the right side sensor (5) lost → curve right round the corner;
//!   otherwise forward with a differential proportional to how far sensor 5's distance is from
//!   the target ([`Explore::wall_mm`]).
//! * **Lost**: nothing seen by the front and right sensors (2..5) for [`Explore::lost_steps`] moves (it rounded a corner into open
//!   space and would circle): back to seeking straight ahead.
//! * **Leaving**: back at the point where it met this wall before `SECONDS` are up (it went round
//!   an island), it turns left away from the wall and seeks the next one.
//! * **Ending**: after `SECONDS` of motion (each move's duration estimated from the J profile),
//!   the robot keeps following the wall until its estimate is back within
//!   [`Explore::home_mm`] of the point where it met the wall (having been farther than
//!   [`Explore::away_mm`] from it), or until twice `SECONDS`.
//!
//! Every decision reads the readings the controller averaged at the end of the previous move,
//! so on a robot or the emulator alike the path is decided by what the robot sees.

use khepera_protocol::WheelProfile;

use super::grid::ir::{distance_for, IrBeams};
use super::plan::{Step, StepKind};
use super::sensor::AveragedReading;
use super::timing::profile_time;
use crate::fastslam::Pose;

/// The exploration behaviour's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Explore {
    /// Seconds of motion to explore for before heading home.
    pub seconds: f64,
    /// Forward travel per move, mm.
    pub step_mm: f64,
    /// Target distance from sensor 5 to the wall, mm.
    pub wall_mm: f64,
    /// Wheel differential per mm of distance error, mm/mm.
    pub gain: f64,
    /// Largest wheel differential, mm.
    pub max_turn_mm: f64,
    /// A front distance (sensors 2/3) below this is blocked, mm.
    pub blocked_mm: f64,
    /// A front-right distance (sensor 4) below this is blocked, mm.
    pub blocked_diagonal_mm: f64,
    /// Turn in place when blocked, degrees.
    pub turn_deg: f64,
    /// Back home: within this of the loop's start, mm.
    pub home_mm: f64,
    /// The loop counts once the robot was this far from its start, mm.
    pub away_mm: f64,
    /// Moves without any sensor seeing anything before the wall counts as lost.
    pub lost_steps: usize,
}

impl Explore {
    /// The defaults for `seconds` of exploring.
    pub fn new(seconds: f64) -> Explore {
        Explore {
            seconds,
            step_mm: 15.0,
            wall_mm: 25.0,
            gain: 0.25,
            max_turn_mm: 5.0,
            blocked_mm: 30.0,
            blocked_diagonal_mm: 22.0,
            turn_deg: 20.0,
            home_mm: 60.0,
            away_mm: 200.0,
            lost_steps: 20,
        }
    }

    /// Parses `explore:SECONDS`; `None` when `spec` is not of that form, an error when it is
    /// but the seconds are not in 1..=86400.
    pub fn parse(spec: &str) -> Option<Result<Explore, String>> {
        let secs = spec.strip_prefix("explore:")?;
        Some(match secs.parse::<f64>() {
            Ok(s) if (1.0..=86_400.0).contains(&s) => Ok(Explore::new(s)),
            _ => Err(format!(
                "explore:{secs}: the seconds must be a number in 1..=86400"
            )),
        })
    }

    /// A rough upper bound of the moves it takes (for progress bars).
    pub fn expected_steps(&self, profile: &WheelProfile, mm_per_pulse: f64) -> usize {
        let t = move_seconds(self.step_mm, profile, mm_per_pulse).max(1e-3);
        (2.0 * self.seconds / t).ceil() as usize
    }
}

/// The duration of a position move of `mm` on one wheel with `profile`, s
/// ([`profile_time`]).
fn move_seconds(mm: f64, profile: &WheelProfile, mm_per_pulse: f64) -> f64 {
    profile_time((mm.abs() / mm_per_pulse).round() as i64, *profile).as_secs_f64()
}

/// Turns of [`Explore::turn_deg`] to leave a wall (about 90°).
const LEAVE_TURNS: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Seek,
    Follow,
    /// Turning away from a wall already mapped: turns still to do.
    Leave(usize),
}

/// The running behaviour: one [`Step`] per call from the latest reading.
#[derive(Debug, Clone)]
pub struct Explorer {
    cfg: Explore,
    ir: IrBeams,
    profile: WheelProfile,
    mm_per_pulse: f64,
    phase: Phase,
    elapsed_s: f64,
    loop_start: Option<(f64, f64)>,
    went_away: bool,
    unseen: usize,
}

impl Explorer {
    /// A behaviour for a robot moving with `profile`.
    pub fn new(cfg: Explore, profile: WheelProfile, mm_per_pulse: f64) -> Explorer {
        Explorer {
            cfg,
            ir: IrBeams::default(),
            profile,
            mm_per_pulse,
            phase: Phase::Seek,
            elapsed_s: 0.0,
            loop_start: None,
            went_away: false,
            unseen: 0,
        }
    }

    /// Seconds of motion so far.
    pub fn elapsed_s(&self) -> f64 {
        self.elapsed_s
    }

    /// Distance a sensor's reading stands for, mm (the range when nothing is seen).
    fn distance(&self, reading: &AveragedReading, i: usize) -> f64 {
        let s = (reading.values[i] - self.ir.residual) / (1023.0 - self.ir.residual);
        let detect = self.ir.detect_counts / (1023.0 - self.ir.residual);
        if s < detect {
            self.ir.range_mm
        } else {
            distance_for(s)
        }
    }

    /// The next move from the latest `reading` and the pose `estimate`, or `None` when done.
    pub fn next(&mut self, reading: Option<&AveragedReading>, estimate: &Pose) -> Option<Step> {
        let c = self.cfg;
        if self.elapsed_s >= 2.0 * c.seconds {
            return None;
        }
        if let Some(home) = self.loop_start {
            let d = (estimate.x - home.0).hypot(estimate.y - home.1);
            self.went_away |= d > c.away_mm;
            if self.went_away && d < c.home_mm {
                if self.elapsed_s >= c.seconds {
                    return None;
                }
                self.phase = Phase::Leave(LEAVE_TURNS);
                self.loop_start = None;
                self.went_away = false;
            }
        }
        let step = match reading {
            None => Step::straight(c.step_mm),
            Some(r) => self.decide(r, estimate),
        };
        let longest = step.left_mm.abs().max(step.right_mm.abs());
        self.elapsed_s += move_seconds(longest, &self.profile, self.mm_per_pulse);
        Some(step)
    }

    fn decide(&mut self, r: &AveragedReading, estimate: &Pose) -> Step {
        let c = self.cfg;
        let front = self.distance(r, 2).min(self.distance(r, 3));
        let diagonal = self.distance(r, 4);
        let side = self.distance(r, 5);
        let range = self.ir.range_mm;
        if let Phase::Leave(turns) = self.phase {
            self.phase = if turns > 1 {
                Phase::Leave(turns - 1)
            } else {
                Phase::Seek
            };
            return Step::turn(c.turn_deg);
        }
        if self.phase == Phase::Seek {
            // Leaving, the wall just left is still on the right: only what is ahead counts.
            let ahead = front.min(diagonal);
            if ahead < range {
                self.phase = Phase::Follow;
                self.loop_start = Some((estimate.x, estimate.y));
            } else {
                return Step::straight(c.step_mm);
            }
        }
        // The wall is on the right: what the left sensors see does not keep the robot following.
        let anything = (2..6).any(|i| self.distance(r, i) < range);
        self.unseen = if anything { 0 } else { self.unseen + 1 };
        if self.unseen >= c.lost_steps {
            self.phase = Phase::Seek;
            self.loop_start = None;
            self.went_away = false;
            self.unseen = 0;
            return Step::straight(c.step_mm);
        }
        if front < c.blocked_mm || diagonal < c.blocked_diagonal_mm {
            return Step::turn(c.turn_deg);
        }
        let turn = if side >= range && diagonal >= range {
            // The wall fell away: round the corner to the right.
            -c.max_turn_mm
        } else {
            let d = side.min(diagonal * std::f64::consts::FRAC_1_SQRT_2 + 10.0);
            (-(d - c.wall_mm) * c.gain).clamp(-c.max_turn_mm, c.max_turn_mm)
        };
        Step {
            left_mm: c.step_mm - turn,
            right_mm: c.step_mm + turn,
            kind: StepKind::Wheels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PROFILE: WheelProfile = WheelProfile {
        max_speed: 40,
        acceleration: 96,
    };

    fn reading(front: f64, diagonal: f64, side: f64) -> AveragedReading {
        let mut v = [30.0; 8];
        v[2] = front;
        v[3] = front;
        v[4] = diagonal;
        v[5] = side;
        AveragedReading::from_values(v, 1)
    }

    #[test]
    fn parses_and_times() {
        assert!(Explore::parse("fig11").is_none());
        assert_eq!(Explore::parse("explore:60").unwrap().unwrap().seconds, 60.0);
        for bad in ["explore:", "explore:0", "explore:x", "explore:1e9"] {
            assert!(Explore::parse(bad).unwrap().is_err(), "{bad}");
        }
        // Each move is timed by the J profile.
        let t = move_seconds(20.0, &PROFILE, 0.08);
        assert!(
            (t - profile_time(250, PROFILE).as_secs_f64()).abs() < 1e-9,
            "{t}"
        );
    }

    #[test]
    fn reacts_to_what_it_sees() {
        let pose = Pose::new(0.0, 0.0, 0.0);
        let mut e = Explorer::new(Explore::new(10.0), PROFILE, 0.08);
        let nothing = reading(30.0, 30.0, 30.0);
        // (reading, expected: left wheel minus right wheel sign; 0 = straight)
        let s = e.next(Some(&nothing), &pose).unwrap();
        assert_eq!(s.kind, StepKind::Straight, "seeks straight");
        let wall_ahead = reading(600.0, 100.0, 30.0);
        let s = e.next(Some(&wall_ahead), &pose).unwrap();
        assert!(
            s.kind == StepKind::Turn && s.right_mm > 0.0,
            "turns left: {s:?}"
        );
        let close_right = reading(30.0, 30.0, 700.0);
        let s = e.next(Some(&close_right), &pose).unwrap();
        assert!(
            s.right_mm > s.left_mm,
            "steers away from a close wall: {s:?}"
        );
        let far_right = reading(30.0, 30.0, 80.0);
        let s = e.next(Some(&far_right), &pose).unwrap();
        assert!(s.left_mm > s.right_mm, "steers towards a far wall: {s:?}");
        let lost = reading(30.0, 30.0, 30.0);
        let s = e.next(Some(&lost), &pose).unwrap();
        assert!(s.left_mm - s.right_mm > 9.0, "rounds a corner: {s:?}");
        // Open space all round: after a while it stops circling and seeks straight ahead.
        let kinds: Vec<StepKind> = (0..Explore::new(10.0).lost_steps)
            .map(|_| e.next(Some(&lost), &pose).unwrap().kind)
            .collect();
        assert_eq!(kinds.last(), Some(&StepKind::Straight), "{kinds:?}");
    }

    #[test]
    fn ends_back_near_where_it_met_the_wall() {
        let mut e = Explorer::new(Explore::new(5.0), PROFILE, 0.08);
        let corner = reading(30.0, 200.0, 300.0);
        assert!(e.next(Some(&corner), &Pose::new(0.0, 0.0, 0.0)).is_some());
        let wall = reading(30.0, 30.0, 300.0);
        let mut steps = 1;
        // Away and back, the time spent: done near the start, not far from it.
        while e.next(Some(&wall), &Pose::new(300.0, 0.0, 0.0)).is_some() && e.elapsed_s() < 5.0 {
            steps += 1;
        }
        assert!(e.next(Some(&wall), &Pose::new(100.0, 0.0, 0.0)).is_some());
        assert!(e.next(Some(&wall), &Pose::new(20.0, 0.0, 0.0)).is_none());
        assert!(steps > 5);
        // Back early (an island): it leaves, turning left, then seeks straight.
        let mut e = Explorer::new(Explore::new(60.0), PROFILE, 0.08);
        e.next(Some(&corner), &Pose::new(0.0, 0.0, 0.0));
        e.next(Some(&wall), &Pose::new(300.0, 0.0, 0.0));
        let turns: Vec<Step> = (0..LEAVE_TURNS)
            .map(|_| e.next(Some(&wall), &Pose::new(10.0, 0.0, 0.0)).unwrap())
            .collect();
        assert!(
            turns
                .iter()
                .all(|s| s.kind == StepKind::Turn && s.right_mm > 0.0),
            "{turns:?}"
        );
        let seek = e.next(Some(&wall), &Pose::new(10.0, 0.0, 0.0)).unwrap();
        assert_eq!(seek.kind, StepKind::Straight);
        // Never back: stops at twice the time.
        let mut e = Explorer::new(Explore::new(5.0), PROFILE, 0.08);
        assert!(e.next(Some(&corner), &Pose::new(0.0, 0.0, 0.0)).is_some());
        let mut n = 0;
        while e.next(Some(&wall), &Pose::new(500.0, 0.0, 0.0)).is_some() {
            n += 1;
            assert!(n < 10_000);
        }
        assert!((e.elapsed_s() - 10.0).abs() < 1.0, "{}", e.elapsed_s());
    }
}
