//! One wheel's motion controller: speed mode with motor lag, position mode with J's
//! trapezoid, PWM mode open loop (spec 2.1, 3 and 7). Units: pulses and pulses per 10 ms tick.

use khepera_protocol::{ControlMode, WheelProfile};

/// Motor dynamics parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Time constant of the speed loop's response to a `D` step, s (E lags D by a few ticks).
    pub speed_tau_s: f64,
    /// Time constant of the open-loop PWM response, s.
    pub pwm_tau_s: f64,
    /// Steady-state speed at PWM 255, pulses per 10 ms.
    pub pwm_full_speed: f64,
    /// The control period, s (10 ms).
    pub tick_s: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        MotorParams {
            speed_tau_s: 0.02,
            pwm_tau_s: 0.05,
            pwm_full_speed: 127.0,
            tick_s: 0.01,
        }
    }
}

/// What the wheel's controller is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Speed mode: reach `target` pulses per tick.
    Speed {
        /// The commanded speed.
        target: f64,
    },
    /// Position mode: reach counter value `target` along a trapezoid.
    Position {
        /// The absolute target, pulses (unwrapped counter units).
        target: f64,
    },
    /// PWM mode: open loop.
    Pwm {
        /// −255..255.
        pwm: f64,
    },
}

/// One wheel: controller, motor speed and encoder counter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// The controller's mode and set point.
    pub drive: Drive,
    /// The position-mode profile (J).
    pub profile: WheelProfile,
    /// The motor's speed: the commanded wheel rotation per tick, pulses.
    pub speed: f64,
    /// The encoder counter, pulses, unwrapped (reported modulo 2^32).
    pub counter: f64,
    /// The encoder increment of the last tick (the measured speed), pulses.
    pub measured: f64,
    /// The wheel rotation this tick will make, set by [`Wheel::plan`].
    planned: f64,
    /// True when the plan ends exactly on the position target.
    lands: bool,
}

impl Default for Wheel {
    fn default() -> Self {
        Wheel {
            drive: Drive::Speed { target: 0.0 },
            profile: WheelProfile::RESET,
            speed: 0.0,
            counter: 0.0,
            measured: 0.0,
            planned: 0.0,
            lands: false,
        }
    }
}

impl Wheel {
    /// The mode K reports.
    pub fn mode(&self) -> ControlMode {
        match self.drive {
            Drive::Speed { .. } => ControlMode::Speed,
            Drive::Position { .. } => ControlMode::Position,
            Drive::Pwm { .. } => ControlMode::Pwm,
        }
    }

    /// The counter as the firmware reports it: signed 32 bits, wrapping.
    pub fn reported_counter(&self) -> i32 {
        self.counter.round() as i64 as i32
    }

    /// Sets the counter to a reported (32-bit) value; a position target is kept relative.
    pub fn set_counter(&mut self, value: i32) {
        self.counter = f64::from(value);
        self.measured = 0.0;
        if let Drive::Position { .. } = self.drive {
            self.drive = Drive::Position {
                target: self.counter,
            };
        }
    }

    /// A position target given as a 32-bit counter value: the wheel moves by the wrapped
    /// difference from the reported counter.
    pub fn set_target(&mut self, target: i32) {
        let delta = target.wrapping_sub(self.reported_counter());
        self.drive = Drive::Position {
            target: self.counter.round() + f64::from(delta),
        };
    }

    /// K's T flag: position mode on target, speed mode at the commanded speed, PWM always.
    pub fn on_target(&self) -> bool {
        match self.drive {
            Drive::Position { target } => {
                (target - self.counter).abs() < 0.5 && self.speed.abs() < 1e-9
            }
            Drive::Speed { target } => (target - self.measured).abs() < 0.5,
            Drive::Pwm { .. } => true,
        }
    }

    /// K's E value: position error (target − counter) or speed error (command − measured).
    pub fn error(&self) -> i32 {
        let e = match self.drive {
            Drive::Position { target } => target - self.counter,
            Drive::Speed { target } => target - self.measured,
            Drive::Pwm { .. } => 0.0,
        };
        e.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }

    /// True when the wheel will not move again without a new command and its measured speed
    /// reads 0. The control loop keeps running until both hold: a loop that stopped on the
    /// tick a wheel landed would leave E reporting that tick's last increment (`e,1,-1`) and
    /// K a speed error of ±1 for as long as the robot stays still.
    pub fn at_rest(&self) -> bool {
        self.speed == 0.0
            && self.measured == 0.0
            && match self.drive {
                Drive::Speed { target } => target == 0.0,
                Drive::Position { target } => target == self.counter,
                Drive::Pwm { pwm } => pwm == 0.0,
            }
    }

    /// Computes this tick's wheel rotation (pulses) from the controller; returns it.
    pub fn plan(&mut self, p: &MotorParams) -> f64 {
        self.lands = false;
        match self.drive {
            Drive::Speed { target } => {
                let alpha = 1.0 - (-p.tick_s / p.speed_tau_s).exp();
                self.speed += (target - self.speed) * alpha;
                if (target - self.speed).abs() < 1e-3 {
                    self.speed = target;
                }
            }
            Drive::Pwm { pwm } => {
                let alpha = 1.0 - (-p.tick_s / p.pwm_tau_s).exp();
                let goal = pwm / 255.0 * p.pwm_full_speed;
                self.speed += (goal - self.speed) * alpha;
                if (goal - self.speed).abs() < 1e-3 {
                    self.speed = goal;
                }
            }
            Drive::Position { target } => {
                let vmax = f64::from(self.profile.max_speed.clamp(0, 127));
                let acc = f64::from(self.profile.acceleration.clamp(1, 255)) / 256.0;
                let remaining = target - self.counter;
                let dir = remaining.signum();
                let stop_speed = (2.0 * acc * remaining.abs()).sqrt();
                let desired = dir * vmax.min(stop_speed);
                let v = desired.clamp(self.speed - acc, self.speed + acc);
                if remaining == 0.0 {
                    self.speed = 0.0;
                } else if v * dir >= remaining.abs() || (remaining.abs() < 0.5 && v.abs() <= acc) {
                    self.speed = remaining;
                    self.lands = true;
                } else {
                    self.speed = v;
                }
            }
        }
        self.planned = self.speed;
        self.planned
    }

    /// Applies the tick: the encoder counts `counted` pulses of the planned rotation (less than
    /// planned when the wheel slips against a wall).
    pub fn apply(&mut self, counted: f64) {
        let full = (counted - self.planned).abs() < 1e-12;
        if self.lands && full {
            if let Drive::Position { target } = self.drive {
                self.counter = target;
                self.measured = counted;
                self.speed = 0.0;
                return;
            }
        }
        if self.lands {
            self.speed = 0.0;
        }
        self.counter += counted;
        self.measured = counted;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(wheel: &mut Wheel, ticks: usize) -> Vec<f64> {
        let p = MotorParams::default();
        (0..ticks)
            .map(|_| {
                let v = wheel.plan(&p);
                wheel.apply(v);
                wheel.measured
            })
            .collect()
    }

    #[test]
    fn speed_mode_lags_then_settles() {
        let mut w = Wheel {
            drive: Drive::Speed { target: 10.0 },
            ..Wheel::default()
        };
        let e = run(&mut w, 30);
        assert!(e[0] > 0.0 && e[0] < 6.0, "first tick {}", e[0]);
        assert!((e[29] - 10.0).abs() < 1e-9);
        assert!(w.on_target());
    }

    #[test]
    fn position_mode_lands_exactly_on_target() {
        let cases: &[(f64, i32, i32, i32)] = &[
            (1000.0, 20, 64, 1000),
            (-520.0, 20, 64, -520),
            (3.0, 20, 64, 3),
            (125.0, 40, 96, 125),
            (52.0, 40, 96, 52),
        ];
        for &(target, vmax, acc, want) in cases {
            let mut w = Wheel {
                profile: WheelProfile {
                    max_speed: vmax,
                    acceleration: acc,
                },
                ..Wheel::default()
            };
            w.set_target(target as i32);
            let speeds = run(&mut w, 2000);
            assert_eq!(w.reported_counter(), want, "target {target}");
            assert!(w.on_target() && w.error() == 0, "target {target}");
            let peak = speeds.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                peak <= f64::from(vmax) + 1e-9,
                "target {target}: peak {peak}"
            );
        }
    }

    #[test]
    fn counters_wrap_at_32_bits() {
        let mut w = Wheel::default();
        w.set_counter(i32::MAX - 5);
        w.drive = Drive::Speed { target: 10.0 };
        run(&mut w, 20);
        assert!(w.reported_counter() < 0, "{}", w.reported_counter());
        w.set_target(i32::MIN + 100);
        run(&mut w, 2000);
        assert_eq!(w.reported_counter(), i32::MIN + 100);
    }

    #[test]
    fn pwm_is_open_loop_with_a_lag() {
        let mut w = Wheel {
            drive: Drive::Pwm { pwm: -255.0 },
            ..Wheel::default()
        };
        let e = run(&mut w, 100);
        assert!(e[0] > -127.0 * 0.5);
        assert!((e[99] + 127.0).abs() < 0.01);
    }
}
