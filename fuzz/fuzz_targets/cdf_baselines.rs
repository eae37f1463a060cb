//! Fuzz target `cdf_baselines`: see `harness.rs` for the invariants it checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(
    |input: harness::cdf_baselines::Input| harness::cdf_baselines::run(input)
);
