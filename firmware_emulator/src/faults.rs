//! Faults on the line, seeded (`--faults SPEC`).
//!
//! `SPEC` is a comma-separated list of `key=value`:
//!
//! | key | meaning |
//! |---|---|
//! | `corrupt=P` | each reply byte is replaced, with probability P, by a random non-ASCII byte (0x80..=0xFF), as a framing error on a noisy 8N2 line: detectable |
//! | `garble=P` | each reply byte is replaced, with probability P, by any random byte, digits included: undetectable (no checksum) |
//! | `drop=P` | each reply byte is lost with probability P |
//! | `delay=P` | each reply is held back, with probability P, by `delay_ms` |
//! | `delay_ms=MS` | how long a delayed reply is held (default 300) |
//! | `stall=MS` | now and then (probability `stall_rate` per command) the firmware stops answering for MS ms |
//! | `stall_rate=P` | the probability of a stall per command (default 0.002) |
//! | `restart=P` | per command, probability of a spontaneous reboot: the command is lost, the banner is printed, counters are zeroed |

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::error::{EmuError, Result};

/// Default hold of a delayed reply, ms.
pub const DEFAULT_DELAY_MS: u64 = 300;
/// Default stall probability per command.
pub const DEFAULT_STALL_RATE: f64 = 0.002;

/// The parsed `--faults` specification.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultSpec {
    /// Per-byte probability of a non-ASCII replacement.
    pub corrupt: f64,
    /// Per-byte probability of any-byte replacement.
    pub garble: f64,
    /// Per-byte probability of loss.
    pub drop: f64,
    /// Per-reply probability of a delay.
    pub delay: f64,
    /// Delay length, ms.
    pub delay_ms: u64,
    /// Stall length, ms (0: no stalls).
    pub stall_ms: u64,
    /// Per-command probability of a stall.
    pub stall_rate: f64,
    /// Per-command probability of a spontaneous restart.
    pub restart: f64,
}

impl FaultSpec {
    /// Parses `key=value,...` (see the module documentation).
    pub fn parse(spec: &str) -> Result<FaultSpec> {
        let fail = |problem: String| EmuError::FaultSpec {
            spec: spec.to_string(),
            problem,
        };
        let mut f = FaultSpec {
            delay_ms: DEFAULT_DELAY_MS,
            stall_rate: DEFAULT_STALL_RATE,
            ..FaultSpec::default()
        };
        let mut seen: Vec<&str> = Vec::new();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| fail(format!("{item:?} is not key=value")))?;
            if seen.contains(&key) {
                return Err(fail(format!("{key} is given twice")));
            }
            seen.push(key);
            let prob = |v: &str| -> Result<f64> {
                let p: f64 = v
                    .parse()
                    .map_err(|_| fail(format!("{key}: {v:?} is not a number")))?;
                if (0.0..=1.0).contains(&p) {
                    Ok(p)
                } else {
                    Err(fail(format!("{key}: probability {p} is not in 0..1")))
                }
            };
            let ms = |v: &str| -> Result<u64> {
                v.parse()
                    .ok()
                    .filter(|m| *m <= 600_000)
                    .ok_or_else(|| fail(format!("{key}: {v:?} is not 0..600000 ms")))
            };
            match key {
                "corrupt" => f.corrupt = prob(value)?,
                "garble" => f.garble = prob(value)?,
                "drop" => f.drop = prob(value)?,
                "delay" => f.delay = prob(value)?,
                "delay_ms" => f.delay_ms = ms(value)?,
                "stall" => f.stall_ms = ms(value)?,
                "stall_rate" => f.stall_rate = prob(value)?,
                "restart" => f.restart = prob(value)?,
                other => {
                    return Err(fail(format!(
                        "unknown key {other:?} (corrupt, garble, drop, delay, delay_ms, stall, stall_rate, restart)"
                    )))
                }
            }
        }
        Ok(f)
    }
}

/// Applies a [`FaultSpec`] with its own seeded RNG.
#[derive(Debug)]
pub struct FaultInjector {
    spec: FaultSpec,
    rng: StdRng,
}

impl FaultInjector {
    /// An injector seeded by `seed`.
    pub fn new(spec: FaultSpec, seed: u64) -> FaultInjector {
        FaultInjector {
            spec,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// True when the robot reboots instead of answering this command.
    pub fn restart_now(&mut self) -> bool {
        self.spec.restart > 0.0 && self.rng.random_bool(self.spec.restart)
    }

    /// The stall before this reply, ms (0 for none).
    pub fn stall_ms(&mut self) -> u64 {
        if self.spec.stall_ms > 0 && self.rng.random_bool(self.spec.stall_rate) {
            self.spec.stall_ms
        } else {
            0
        }
    }

    /// The delay of this reply, ms (0 for none).
    pub fn delay_ms(&mut self) -> u64 {
        if self.spec.delay > 0.0 && self.rng.random_bool(self.spec.delay) {
            self.spec.delay_ms
        } else {
            0
        }
    }

    /// The reply bytes after corruption, garbling and loss.
    pub fn mangle(&mut self, bytes: &[u8]) -> Vec<u8> {
        let s = self.spec;
        let mut out = Vec::with_capacity(bytes.len());
        for &b in bytes {
            if s.drop > 0.0 && self.rng.random_bool(s.drop) {
                continue;
            }
            if s.corrupt > 0.0 && self.rng.random_bool(s.corrupt) {
                out.push(self.rng.random_range(0x80..=0xFFu8));
            } else if s.garble > 0.0 && self.rng.random_bool(s.garble) {
                out.push(self.rng.random::<u8>());
            } else {
                out.push(b);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_or_say_why_not() {
        let f = FaultSpec::parse(
            "corrupt=0.01,garble=0.001,drop=0.005,delay=0.01,stall=200,restart=0.0001",
        )
        .unwrap();
        assert_eq!(f.stall_ms, 200);
        assert!((f.corrupt - 0.01).abs() < 1e-12 && (f.restart - 0.0001).abs() < 1e-12);
        let bad = [
            ("corrupt", "not key=value"),
            ("corrupt=2", "not in 0..1"),
            ("drop=x", "not a number"),
            ("stall=-1", "not 0..600000"),
            ("wobble=0.1", "unknown key"),
            ("corrupt=0.1,corrupt=0.2", "corrupt is given twice"),
            ("drop=NaN", "not in 0..1"),
        ];
        for (spec, want) in bad {
            let e = FaultSpec::parse(spec).unwrap_err().to_string();
            assert!(e.contains(want), "{spec}: {e}");
        }
    }

    #[test]
    fn mangling_follows_the_probabilities() {
        let line = b"n,1,2,3,4,5,6,7,8\r\n".repeat(500);
        type Check = fn(&[u8], &[u8]) -> bool;
        let cases: &[(&str, Check)] = &[
            ("corrupt=1", |i, o| {
                o.len() == i.len() && o.iter().all(|b| *b >= 0x80)
            }),
            ("drop=1", |_, o| o.is_empty()),
            ("drop=0.5", |i, o| {
                o.len() > i.len() / 3 && o.len() < i.len() * 2 / 3
            }),
            ("garble=0", |i, o| i == o),
        ];
        for (spec, ok) in cases {
            let mut f = FaultInjector::new(FaultSpec::parse(spec).unwrap(), 9);
            let out = f.mangle(&line);
            assert!(ok(&line, &out), "{spec}");
        }
    }
}
