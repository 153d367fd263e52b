//! End-to-end tests: the real `khepera-emu` binary, driven through its real pty.

mod common;
mod determinism;
mod errors;
mod physics;
mod pty_basics;
mod robustness;
mod subcommands;
mod third_party;
mod vectors;
