//! End-to-end tests: the real `khepera-emu` binary, driven through its real pty.

mod clients;
mod common;
mod determinism;
mod docs_table;
mod errors;
mod multi;
mod physics;
mod pty_basics;
mod robustness;
mod subcommands;
mod tcp_links;
mod third_party;
mod vectors;
