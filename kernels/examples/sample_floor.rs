//! The memory floor of one pass over a large array of weights, against
//! the library's one pass that draws k of them (what the Python
//! `ris.sample` runs):
//!
//! ```sh
//! cargo run --release -p ris-kernels --example sample_floor -- 100000000 10000 3
//! ```
//!
//! prints, per round, the ns per weight of a sum in eight independent
//! lanes (the weights' read and little else) and of
//! `DynMultiReservoir::extend_with` with k draws, over the same `n`
//! uniform `f64` weights already in memory.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::DynMultiReservoir;
use std::hint::black_box;
use std::time::Instant;

/// A sum in eight lanes: the compiler keeps them in vector registers, so
/// the loop waits on memory, not on the additions.
fn lanes(w: &[f64]) -> f64 {
    let mut s = [0.0f64; 8];
    for c in w.chunks_exact(8) {
        for j in 0..8 {
            s[j] += c[j];
        }
    }
    s.iter().sum()
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("n k rounds"))
        .collect();
    let [n, k, rounds] = args[..] else {
        eprintln!("usage: sample_floor N K ROUNDS");
        std::process::exit(2);
    };
    let mut g = Xoshiro256PlusPlus::seed_from_u64(1);
    let w: Vec<f64> = (0..n).map(|_| g.random::<f64>()).collect();
    let per = |t: Instant| t.elapsed().as_secs_f64() * 1e9 / n as f64;
    for round in 1..=rounds {
        let t = Instant::now();
        black_box(lanes(black_box(&w)));
        let sum = per(t);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(round as u64);
        let mut r = DynMultiReservoir::<u64>::new(k);
        let t = Instant::now();
        r.extend_with(black_box(&w), |i| i as u64, &mut rng);
        let sample = per(t);
        println!(
            "round {round}: sum in 8 lanes {sum:.3} ns/weight, {k} draws {sample:.3} ns/weight"
        );
    }
}
