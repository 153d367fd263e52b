//! khepera-emu
fn main() {}
