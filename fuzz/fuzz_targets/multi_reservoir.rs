//! Fuzz target `multi_reservoir`: see `harness.rs` for the invariants it checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(
    |input: harness::multi_reservoir::Input| harness::multi_reservoir::run(input)
);
