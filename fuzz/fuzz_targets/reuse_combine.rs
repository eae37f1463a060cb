//! Fuzz target `reuse_combine`: see `reuse_combine.rs` for the invariants
//! it checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(
    |input: harness::reuse_combine::Input| harness::reuse_combine::run(input)
);
