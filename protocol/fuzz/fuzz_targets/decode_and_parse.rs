//! Bytes from the wire: the line decoder must give the same lines whatever the chunking, never a
//! line over its limit, and every line it gives must parse (as a command and as a reply) without
//! panicking; whatever parses must survive a round trip.
#![no_main]

use khepera_protocol::{Command, LineDecoder, LineError, Response};
use libfuzzer_sys::fuzz_target;

fn drain(decoder: &mut LineDecoder) -> Vec<Result<String, LineError>> {
    std::iter::from_fn(|| decoder.next_line()).collect()
}

fuzz_target!(|data: &[u8]| {
    // The first two bytes choose the line limit and the chunk size; the rest is the stream.
    let [limit, chunk, stream @ ..] = data else {
        return;
    };
    let max_line = usize::from(*limit) + 1;
    let chunk = usize::from(*chunk % 32) + 1;

    let mut whole = LineDecoder::new(max_line);
    whole.push(stream);
    let lines = drain(&mut whole);

    let mut pieces = LineDecoder::new(max_line);
    let mut chunked = Vec::new();
    for piece in stream.chunks(chunk) {
        pieces.push(piece);
        chunked.extend(drain(&mut pieces));
    }
    assert_eq!(chunked, lines, "chunk size {chunk} changed the lines");

    for line in lines.into_iter().flatten() {
        assert!(!line.is_empty() && line.len() <= max_line);
        if let Ok(command) = Command::parse(&line) {
            if let Ok(again) = command.to_line() {
                assert_eq!(Command::parse(&again), Ok(command));
            }
        }
        if let Ok(reply) = Response::parse(&line) {
            let again = reply.to_line().expect("a parsed reply is valid");
            assert_eq!(Response::parse(&again), Ok(reply));
        }
    }
});
