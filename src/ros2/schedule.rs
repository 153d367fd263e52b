//! Which queries each cycle sends, so that `odom` keeps its rate on a slow link.
//!
//! Every cycle reads the counters (H, for `odom`, `tf` and `joint_states`), then the slow
//! readings (N for the IR topics, O for the light topics) in turn: at least one per cycle, and
//! the other too when its estimated round trip still fits in the period. At 9600 baud and 20 Hz
//! a cycle is H + N or H + O (≈ 75 ms: odom ≈ 13 Hz, IR and light ≈ 6.5 Hz each); from 38400
//! baud all three fit in 50 ms. The estimates are the wire time at the baud rate plus 3 ms, not
//! measured round trips, so the sequence of commands depends only on the rate and the baud rate
//! (a session log recorded with `--log` replays through `replay:`).

use std::time::Duration;

/// One kind of read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Query {
    /// `H`: the position counters.
    Odometry,
    /// `N`: the proximity readings.
    Proximity,
    /// `O`: the ambient readings.
    Ambient,
}

impl Query {
    /// Characters of the request and of a typical reply (both ways on the wire).
    fn typical_chars(self) -> u64 {
        match self {
            Query::Odometry => 2 + 16,
            Query::Proximity | Query::Ambient => 2 + 34,
        }
    }

    fn index(self) -> usize {
        match self {
            Query::Odometry => 0,
            Query::Proximity => 1,
            Query::Ambient => 2,
        }
    }
}

/// The schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    period: Duration,
    next_slow: usize,
    cost: [f64; 3],
}

const SLOW: [Query; 2] = [Query::Proximity, Query::Ambient];

impl Schedule {
    /// A schedule of `rate_hz` cycles a second on a link at `baud`.
    pub fn new(rate_hz: f64, baud: u32) -> Schedule {
        let bits = 10.0 / f64::from(baud.max(1));
        let initial = |q: Query| q.typical_chars() as f64 * bits + 0.003;
        Schedule {
            period: Duration::from_secs_f64(1.0 / rate_hz),
            next_slow: 0,
            cost: [
                initial(Query::Odometry),
                initial(Query::Proximity),
                initial(Query::Ambient),
            ],
        }
    }

    /// The cycle period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// The estimated round trip of `q`, s.
    pub fn cost(&self, q: Query) -> f64 {
        self.cost[q.index()]
    }

    /// The queries of the next cycle: H, then one or both slow reads.
    pub fn next_cycle(&mut self) -> Vec<Query> {
        let mut plan = vec![Query::Odometry];
        let mut used = self.cost(Query::Odometry);
        for k in 0..SLOW.len() {
            let q = SLOW[(self.next_slow + k) % SLOW.len()];
            if k > 0 && used + self.cost(q) > self.period.as_secs_f64() {
                break;
            }
            used += self.cost(q);
            plan.push(q);
        }
        self.next_slow = (self.next_slow + plan.len() - 1) % SLOW.len();
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts each query over `cycles` cycles.
    fn counts(rate: f64, baud: u32, cycles: usize) -> [usize; 3] {
        let mut s = Schedule::new(rate, baud);
        let mut n = [0; 3];
        for _ in 0..cycles {
            for q in s.next_cycle() {
                n[q.index()] += 1;
            }
        }
        n
    }

    #[test]
    fn slow_links_interleave_fast_links_read_everything() {
        // (rate, baud) → (H, N, O) per 100 cycles.
        let cases = [
            (20.0, 9600, [100, 50, 50]),
            (20.0, 38400, [100, 100, 100]),
            (20.0, 115200, [100, 100, 100]),
            (5.0, 9600, [100, 100, 100]),
        ];
        for (rate, baud, want) in cases {
            assert_eq!(counts(rate, baud, 100), want, "{rate} Hz at {baud}");
        }
    }

    #[test]
    fn a_9600_cycle_fits_ten_hertz() {
        let s = Schedule::new(20.0, 9600);
        let cycle = s.cost(Query::Odometry) + s.cost(Query::Proximity);
        assert!(cycle < 0.1, "{cycle}");
    }
}
