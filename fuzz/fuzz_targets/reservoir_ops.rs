//! Fuzz target `reservoir_ops`: see `harness.rs` for the invariants it checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(
    |input: harness::reservoir_ops::Input| harness::reservoir_ops::run(input)
);
