//! The A/D channels of `I` (spec 2.1: Khepera II channels 0..6).

/// Supply current with the motors idle and LEDs off, mA.
pub const IDLE_CURRENT_MA: f64 = 40.0;
/// Extra current per speed unit per wheel, mA.
pub const MOTOR_MA_PER_UNIT: f64 = 0.5;
/// Extra current per LED that is on, mA.
pub const LED_MA: f64 = 5.0;

/// What the A/D channels read, given the robot's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogInputs {
    /// The proximity reading of the sensor being sampled now.
    pub reflected: u16,
    /// The ambient reading of the sensor being sampled now.
    pub ambient: u16,
    /// Absolute wheel speeds, pulses per 10 ms.
    pub wheel_speeds: [f64; 2],
    /// LEDs on.
    pub leds_on: usize,
}

/// The value of channel `channel`: 0 = charger detection (0: not on a charger), 1 =
/// instantaneous reflected light, 2 = instantaneous ambient light, 3..5 = free inputs (0,
/// nothing connected), 6 = current consumption in mA.
pub fn read(channel: u8, inputs: &AnalogInputs) -> u16 {
    match channel {
        1 => inputs.reflected,
        2 => inputs.ambient,
        6 => {
            let ma = IDLE_CURRENT_MA
                + MOTOR_MA_PER_UNIT * (inputs.wheel_speeds[0].abs() + inputs.wheel_speeds[1].abs())
                + LED_MA * inputs.leds_on as f64;
            ma.round().clamp(0.0, 1023.0) as u16
        }
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels() {
        let inputs = AnalogInputs {
            reflected: 700,
            ambient: 480,
            wheel_speeds: [20.0, -20.0],
            leds_on: 1,
        };
        let cases = [(0, 0), (1, 700), (2, 480), (3, 0), (5, 0), (6, 65)];
        for (channel, want) in cases {
            assert_eq!(read(channel, &inputs), want, "channel {channel}");
        }
    }
}
