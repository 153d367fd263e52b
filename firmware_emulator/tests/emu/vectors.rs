//! The protocol's conformance vectors (protocol/tests/data/*.vectors), against the emulator:
//! in-process through the session, and through the real pty.

use khepera_emulator::firmware::{Firmware, FirmwareConfig};
use khepera_emulator::session::{Session, SessionConfig};
use khepera_emulator::World;
use khepera_protocol::vectors::{self, Accept, Step, MAX_SKIPPED_LINES};
use khepera_protocol::LineDecoder;

use crate::common::Emu;

#[test]
fn every_vector_case_passes_in_process() {
    let files = vectors::builtin().expect("vector files parse");
    let mut failures = Vec::new();
    for (file, parsed) in &files {
        for case in &parsed.cases {
            let fw = Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 5);
            let mut session = Session::new(fw, &SessionConfig::default());
            let mut decoder = LineDecoder::default();
            decoder.push(&case.sent_bytes());
            let mut replies = LineDecoder::default();
            while let Some(line) = decoder.next_line() {
                let out = session.handle(line.as_deref()).unwrap();
                replies.push(&out.bytes);
            }
            let lines: Vec<String> = std::iter::from_fn(|| replies.next_line())
                .map(|l| l.unwrap())
                .collect();
            if let Err(e) = case.check_replies(&lines) {
                failures.push(format!("{file} {}: {e}", case.name));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_vector_case_passes_through_the_pty() {
    let files = vectors::builtin().expect("vector files parse");
    let mut failures = Vec::new();
    let mut count = 0;
    for (file, parsed) in &files {
        let emu = Emu::link_clock("empty");
        let mut c = emu.client();
        'cases: for case in &parsed.cases {
            count += 1;
            for step in &case.steps {
                match step {
                    Step::Send(bytes) => c.send(bytes),
                    Step::Expect(expect) => {
                        let mut skipped = 0;
                        loop {
                            let line = c.line();
                            match expect.accept(&line) {
                                Accept::Matched => break,
                                Accept::Skipped if skipped < MAX_SKIPPED_LINES => skipped += 1,
                                _ => {
                                    failures.push(format!(
                                        "{file} {}: expected {expect}, got {line:?}",
                                        case.name
                                    ));
                                    c.sync();
                                    continue 'cases;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(count > 50, "only {count} cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
