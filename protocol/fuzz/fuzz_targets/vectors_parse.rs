//! Vector files and shapes from untrusted text: the loader and the matcher must never panic.
#![no_main]

use khepera_protocol::vectors::{self, Shape};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(file) = vectors::parse(text) {
        for case in &file.cases {
            let _ = case.sent_bytes();
            for expect in case.expectations() {
                let _ = expect.accept(text);
            }
        }
    }
    // First line: a shape pattern; the rest: lines to match against it.
    let mut lines = text.lines();
    if let Some(Ok(shape)) = lines.next().map(Shape::parse) {
        for line in lines {
            let _ = shape.matches(line);
        }
    }
});
