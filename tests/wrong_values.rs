//! How many wrong values a noisy line still gets past the client: `khepera-emu` with
//! `garble=0.01,drop=0.01` (each reply byte replaced by any byte, or lost, with probability 1 %),
//! the robot standing still so that every reply to a command has one true value, and 2,000
//! reads through the client with its default retries. A reply that fails the strict per-command
//! parse is retried, never a value; what remains is a changed or dropped digit in a numeric
//! field, which no client of a protocol without a checksum can see. docs/bridge.md ("what no
//! client can detect") quotes the rate this test prints.

mod common;

use std::collections::HashMap;
use std::time::Duration;

use common::{Emulator, Options};
use khepera::client::{open_serial, ClientConfig};

/// The commands read in turn, the robot standing still (each has one true reply).
const COMMANDS: [&str; 4] = ["H", "K", "E", "B"];
/// Reads in all.
const READS: usize = 2000;

#[test]
fn wrong_values_accepted_at_one_percent_garble_and_drop() {
    let emu = Emulator::start(Options {
        faults: Some("garble=0.01,drop=0.01".into()),
        seed: 14,
        ..Options::default()
    });
    let config = ClientConfig {
        base_timeout: Duration::from_millis(100),
        quiet: Duration::from_millis(20),
        ..ClientConfig::default()
    };
    let mut robot = open_serial(&emu.link, 9600, config).expect("open the emulator");
    let set = (0..20).any(|_| robot.request_line("G,12345,-6789").is_ok());
    assert!(set, "G never acknowledged");
    // Accepted replies per command, counted by text.
    let mut accepted: HashMap<&str, HashMap<String, usize>> = HashMap::new();
    let mut refused = 0;
    for i in 0..READS {
        let command = COMMANDS[i % COMMANDS.len()];
        match robot.request_line(command) {
            Ok(lines) => {
                let text = lines.join("|");
                *accepted
                    .entry(command)
                    .or_default()
                    .entry(text)
                    .or_default() += 1;
            }
            Err(_) => refused += 1,
        }
    }
    // The true reply is the most frequent one (most of them); every other one accepted is
    // a wrong value.
    let mut wrong = 0;
    let mut total = 0;
    for command in COMMANDS {
        let replies = &accepted[command];
        let (truth, n) = replies
            .iter()
            .max_by_key(|(_, n)| **n)
            .expect("some replies accepted");
        let all: usize = replies.values().sum();
        let bad: Vec<&String> = replies.keys().filter(|r| *r != truth).collect();
        eprintln!(
            "{command}: {truth:?} {n} of {all} accepted; wrong: {}, e.g. {:?}",
            all - n,
            bad.iter().take(4).collect::<Vec<_>>()
        );
        assert!(*n * 2 > all, "{command}: no clear true reply: {replies:?}");
        wrong += all - n;
        total += all;
    }
    let rate = wrong as f64 / total as f64;
    eprintln!(
        "garble=0.01,drop=0.01, seed 14: {wrong} wrong values accepted of {total} ({:.2} %), \
         {refused} of {READS} reads failed after their retries",
        100.0 * rate
    );
    // Only a digit changed or lost can pass: H has 9 digits of 13 bytes, so about 9 % of its
    // replies (a quarter of all) lose one to `drop`; K, E and B almost never pass wrong.
    assert!(rate < 0.08, "{wrong} of {total} wrong values accepted");
}
