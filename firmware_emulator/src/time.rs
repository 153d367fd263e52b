//! Simulated time: integer nanoseconds, so that a link-clock run replays bit for bit.

/// Simulated time since power-on, in nanoseconds.
pub type SimTime = u64;

/// One millisecond of simulated time.
pub const MS: SimTime = 1_000_000;

/// Bits on the wire per character: 1 start, 8 data, 2 stop (spec 1.1, 8N2).
pub const BITS_PER_CHAR: u64 = 11;

/// The time `chars` characters take on a line at `baud` (11 bits each), in nanoseconds.
pub fn link_time(chars: usize, baud: u32) -> SimTime {
    let baud = u128::from(baud.max(1));
    let bits = chars as u128 * u128::from(BITS_PER_CHAR);
    (bits * 1_000_000_000 / baud) as SimTime
}

/// Seconds as a float, for logs and truth files.
pub fn seconds(t: SimTime) -> f64 {
    t as f64 / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_time_is_eleven_bits_a_character() {
        let cases: &[(usize, u32, SimTime)] = &[
            (0, 9600, 0),
            (1, 9600, 1_145_833),
            (43, 9600, 49_270_833),
            (10, 115_200, 954_861),
        ];
        for &(chars, baud, want) in cases {
            assert_eq!(link_time(chars, baud), want, "{chars} chars at {baud}");
        }
    }
}
