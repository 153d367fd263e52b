//! The khepera-emu library.
