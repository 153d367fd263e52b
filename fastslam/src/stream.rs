//! Time-ordered stepping of timed data: merging a control stream with a measurement stream, and
//! holding each control until the next one (cut into prediction steps).
//!
//! ```
//! use khepera_fastslam::{merge_by_time, Event, TimedControl, VelocityControl, ZeroOrderHold};
//!
//! let controls = [(0.0, VelocityControl { v: 1.0, omega: 0.0, dt: 0.0 }), (1.0, VelocityControl { v: 2.0, omega: 0.0, dt: 0.0 })];
//! let scans = [(0.5, "scan a"), (1.25, "scan b")];
//! let mut hold = ZeroOrderHold::new(0.0, controls[0].1, 0.1, 10.0);
//! let mut travelled = 0.0;
//! for (t, event) in merge_by_time(controls, scans) {
//!     hold.advance_to(t, |u| travelled += u.v * u.dt());
//!     if let Event::Control(u) = event {
//!         hold.set(u);
//!     }
//! }
//! assert!((travelled - (1.0 + 0.25 * 2.0)).abs() < 1e-12);
//! ```

use std::iter::Peekable;

use super::vehicle::TimedControl;

/// One item of a merged stream.
#[derive(Debug, Clone, PartialEq)]
pub enum Event<C, Z> {
    /// A new control, in force from its time until the next control.
    Control(C),
    /// A measurement (for example one scan's observations).
    Measurement(Z),
}

/// The iterator of [`merge_by_time`].
pub struct MergeByTime<I: Iterator, J: Iterator> {
    controls: Peekable<I>,
    measurements: Peekable<J>,
}

/// Merges a control stream and a measurement stream, each `(time, item)` sorted by time, into
/// one stream in time order. On equal times the measurement comes first: it sees the state at
/// that time, and the control starting then acts after it. Unsorted input is not detected here
/// (check it where the data is read); the output then follows the order of the inputs.
pub fn merge_by_time<C, Z, I, J>(
    controls: I,
    measurements: J,
) -> MergeByTime<I::IntoIter, J::IntoIter>
where
    I: IntoIterator<Item = (f64, C)>,
    J: IntoIterator<Item = (f64, Z)>,
{
    MergeByTime {
        controls: controls.into_iter().peekable(),
        measurements: measurements.into_iter().peekable(),
    }
}

impl<C, Z, I, J> Iterator for MergeByTime<I, J>
where
    I: Iterator<Item = (f64, C)>,
    J: Iterator<Item = (f64, Z)>,
{
    type Item = (f64, Event<C, Z>);

    fn next(&mut self) -> Option<Self::Item> {
        let control_first = match (self.controls.peek(), self.measurements.peek()) {
            (None, None) => return None,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (Some((tc, _)), Some((tm, _))) => tc < tm,
        };
        if control_first {
            let (t, c) = self.controls.next()?;
            Some((t, Event::Control(c)))
        } else {
            let (t, z) = self.measurements.next()?;
            Some((t, Event::Measurement(z)))
        }
    }
}

/// Holds the latest control until the next one and cuts the time between events into
/// prediction steps of at most `max_step` seconds; a gap longer than `max_gap` seconds (a hole
/// in the recording) is bridged by `max_gap` seconds of motion.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroOrderHold<C> {
    control: C,
    time: f64,
    max_step: f64,
    max_gap: f64,
}

impl<C: TimedControl> ZeroOrderHold<C> {
    /// Holds `control` from time `start`.
    pub fn new(start: f64, control: C, max_step: f64, max_gap: f64) -> Self {
        Self {
            control,
            time: start,
            max_step,
            max_gap,
        }
    }

    /// The time reached so far, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The control in force.
    pub fn control(&self) -> &C {
        &self.control
    }

    /// Moves the time on to `t`, calling `predict` with the held control for each step (its
    /// `dt` set to the step's length). A time before the current one does nothing.
    pub fn advance_to(&mut self, t: f64, mut predict: impl FnMut(&C)) {
        let mut left = (t - self.time).min(self.max_gap);
        let step = if self.max_step > 0.0 {
            self.max_step
        } else {
            f64::INFINITY
        };
        while left > 1e-9 {
            let dt = left.min(step);
            predict(&self.control.with_dt(dt));
            left -= dt;
        }
        if t > self.time {
            self.time = t;
        }
    }

    /// Replaces the control in force from the current time on.
    pub fn set(&mut self, control: C) {
        self.control = control;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VelocityControl;

    fn u(v: f64) -> VelocityControl {
        VelocityControl {
            v,
            omega: 0.0,
            dt: 0.0,
        }
    }

    #[test]
    fn merge_orders_by_time_with_measurements_first_on_ties() {
        let merged: Vec<(f64, Event<i32, char>)> = merge_by_time(
            [(0.0, 1), (2.0, 2), (3.0, 3)],
            [(1.0, 'a'), (2.0, 'b'), (5.0, 'c')],
        )
        .collect();
        let want = [
            (0.0, Event::Control(1)),
            (1.0, Event::Measurement('a')),
            (2.0, Event::Measurement('b')),
            (2.0, Event::Control(2)),
            (3.0, Event::Control(3)),
            (5.0, Event::Measurement('c')),
        ];
        assert_eq!(merged, want);
    }

    #[test]
    fn hold_cuts_steps_and_bridges_gaps() {
        // (from, to, max_step, max_gap, expected step lengths)
        let cases: [(f64, f64, f64, f64, &[f64]); 4] = [
            (0.0, 0.25, 0.1, 10.0, &[0.1, 0.1, 0.05]),
            (0.0, 0.0, 0.1, 10.0, &[]),
            (1.0, 0.5, 0.1, 10.0, &[]),
            (0.0, 100.0, 0.0, 3.0, &[3.0]),
        ];
        for (from, to, max_step, max_gap, want) in cases {
            let mut hold = ZeroOrderHold::new(from, u(1.0), max_step, max_gap);
            let mut got = Vec::new();
            hold.advance_to(to, |c| got.push(c.dt));
            assert_eq!(got.len(), want.len(), "{from}->{to}: {got:?}");
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-12, "{from}->{to}: {got:?}");
            }
            assert!((hold.time() - to.max(from)).abs() < 1e-12);
        }
    }
}
