//! What a UART at one speed makes of characters sent at another (spec 7, "Host baud rate").
//!
//! The sender's characters go out back to back as 8N2 frames (start bit low, 8 data bits LSB
//! first, 2 stop bits high) at `from` baud. The receiver at `to` baud waits for a falling edge,
//! which it notices a seeded fraction of its 16× oversampling period late, checks the start bit
//! in its middle, samples 8 data bits and the stop bit one of its own bit times apart, and
//! delivers the byte, or a NUL on a framing error (a low stop bit), as a Linux tty without
//! `IGNPAR`/`PARMRK` does. Then it looks for the next falling edge. Equal speeds are the
//! identity; the seeded detection delay makes a run replay.

use rand::rngs::StdRng;
use rand::RngExt;

/// Bits a frame of the sender takes (1 start, 8 data, 2 stop).
const FRAME_BITS: usize = 11;
/// The receiver's oversampling factor: an edge is seen up to 1/16 bit late.
const OVERSAMPLING: f64 = 16.0;

/// The bytes a receiver at `to` baud reads from `bytes` sent back to back at `from` baud.
pub fn resample(bytes: &[u8], from: u32, to: u32, rng: &mut StdRng) -> Vec<u8> {
    if from == to || bytes.is_empty() || from == 0 || to == 0 {
        return bytes.to_vec();
    }
    let levels: Vec<bool> = bytes.iter().flat_map(|&b| frame(b)).collect();
    // Times in units of the sender's bit.
    let rx_bit = f64::from(from) / f64::from(to);
    let level = |t: f64| -> bool {
        if t < 0.0 {
            return true;
        }
        levels.get(t as usize).copied().unwrap_or(true)
    };
    let mut out = Vec::new();
    let mut from_bit = 0usize;
    while let Some(edge) = next_falling_edge(&levels, from_bit) {
        let t0 = edge as f64 + rng.random::<f64>() * rx_bit / OVERSAMPLING;
        if level(t0 + rx_bit / 2.0) {
            // A glitch, not a start bit: keep looking after it.
            from_bit = edge + 1;
            continue;
        }
        let mut byte = 0u8;
        for i in 0..8 {
            if level(t0 + rx_bit * (1.5 + i as f64)) {
                byte |= 1 << i;
            }
        }
        let stop_at = t0 + rx_bit * 9.5;
        out.push(if level(stop_at) { byte } else { 0 });
        from_bit = (stop_at.ceil() as usize).max(edge + 1);
    }
    out
}

/// The line levels of one 8N2 frame.
fn frame(byte: u8) -> [bool; FRAME_BITS] {
    let mut bits = [true; FRAME_BITS];
    bits[0] = false;
    for (i, bit) in bits[1..9].iter_mut().enumerate() {
        *bit = byte >> i & 1 == 1;
    }
    bits
}

/// The first bit index `k >= from` where the line falls from high (idle before the first
/// bit) to low.
fn next_falling_edge(levels: &[bool], from: usize) -> Option<usize> {
    (from..levels.len()).find(|&k| !levels[k] && (k == 0 || levels[k - 1]))
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn equal_speeds_are_the_identity_and_others_garble_replayably() {
        let reply = b"n,12,0,0,1023,0,0,0,0\r\n";
        let mut rng = StdRng::seed_from_u64(3);
        assert_eq!(resample(reply, 9600, 9600, &mut rng), reply);
        for (from, to) in [(9600, 38400), (38400, 9600), (9600, 19200), (115_200, 9600)] {
            let a = resample(reply, from, to, &mut StdRng::seed_from_u64(5));
            let b = resample(reply, from, to, &mut StdRng::seed_from_u64(5));
            assert_eq!(a, b, "{from} → {to} replays");
            assert_ne!(a, reply.to_vec(), "{from} → {to} garbles");
            assert!(!a.is_empty(), "{from} → {to} gives some bytes");
        }
    }

    #[test]
    fn a_faster_receiver_sees_more_characters_and_a_slower_one_fewer() {
        let reply = b"k,1,1,0,1,1,0\r\n";
        let mut rng = StdRng::seed_from_u64(9);
        let fast = resample(reply, 9600, 38400, &mut rng);
        let slow = resample(reply, 38400, 9600, &mut rng);
        assert!(fast.len() > reply.len(), "{}", fast.len());
        assert!(slow.len() < reply.len(), "{}", slow.len());
    }

    #[test]
    fn a_one_percent_clock_error_still_reads_cleanly() {
        // A real UART tolerates a few per cent: 9600 against 9696 reads every byte.
        let reply = b"b,6.01,6.00\r\n";
        let mut rng = StdRng::seed_from_u64(1);
        assert_eq!(resample(reply, 9600, 9696, &mut rng), reply);
    }
}
