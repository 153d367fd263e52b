//! No input makes the firmware panic or answer with something that is not CR LF lines.

use khepera_emulator::firmware::{Firmware, FirmwareConfig};
use khepera_emulator::session::{Session, SessionConfig};
use khepera_emulator::World;
use khepera_protocol::LineDecoder;
use proptest::prelude::*;

fn session() -> Session {
    let fw = Firmware::new(World::load("fig11").unwrap(), FirmwareConfig::default(), 3);
    Session::new(fw, &SessionConfig::default())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn any_bytes_get_crlf_lines_or_nothing(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut s = session();
        let mut decoder = LineDecoder::default();
        decoder.push(&bytes);
        while let Some(line) = decoder.next_line() {
            let out = s.handle(line.as_deref()).unwrap();
            prop_assert!(out.bytes.is_empty() || out.bytes.ends_with(b"\r\n"));
            prop_assert!(out.bytes.iter().all(|b| b.is_ascii()));
        }
    }

    #[test]
    fn command_like_lines_never_panic(
        letter in "[A-Z]",
        args in proptest::collection::vec(any::<i64>(), 0..6),
        ms in 0u64..5000,
    ) {
        let mut s = session();
        let line = std::iter::once(letter)
            .chain(args.iter().map(|a| a.to_string()))
            .collect::<Vec<_>>()
            .join(",");
        let out = s.handle(Ok(&line)).unwrap();
        prop_assert!(out.bytes.ends_with(b"\r\n"), "{line}: {:?}", out.bytes);
        let out = s.handle(Ok(&format!("N{}", " ".repeat((ms % 3) as usize)))).unwrap();
        prop_assert!(out.bytes.starts_with(b"n,"));
    }
}
