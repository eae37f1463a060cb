//! K draws from one short slice into a fresh `DynMultiReservoir`: ns per
//! `extend_with` call (the reservoir's allocation included), the best of
//! five rounds, over a grid of K = 2 to 64 slots and M = 16 to 1 024
//! weights, the range where the engine chooses between counts over kept
//! running sums and the merge of sorted uniforms:
//!
//! ```sh
//! cargo run --release -p ris-kernels --example short_slices
//! cargo run --release -p ris-kernels --example short_slices -- 16 128
//! ```
//!
//! With two arguments, K and M, it times that one cell for 200 rounds
//! (for `perf record`).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::DynMultiReservoir;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("K M"))
        .collect();
    let (ks, ms, rounds) = match args[..] {
        [k, m] => (vec![k], vec![m], 200),
        [] => (
            vec![2, 4, 8, 16, 32, 64],
            vec![16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024],
            5,
        ),
        _ => {
            eprintln!("usage: short_slices [K M]");
            std::process::exit(2);
        }
    };
    let longest = ms.iter().copied().max().unwrap_or(0);
    let mut g = Xoshiro256PlusPlus::seed_from_u64(7);
    let w: Vec<f64> = (0..longest).map(|_| g.random::<f64>()).collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    println!(
        "ns per call; rows K, columns M = {}",
        ms.iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
    for &k in &ks {
        let mut line = format!("K={k:<3}");
        for &m in &ms {
            let reps = (400_000 / (m + 4 * k)).max(100);
            let mut best = f64::INFINITY;
            for _ in 0..rounds {
                let t = Instant::now();
                let mut acc = 0usize;
                for _ in 0..reps {
                    let mut r = DynMultiReservoir::<usize>::new(k);
                    r.extend_with(black_box(&w[..m]), |i| i, &mut rng);
                    acc += r.samples().next().copied().unwrap_or(0);
                }
                black_box(acc);
                best = best.min(t.elapsed().as_secs_f64() * 1e9 / reps as f64);
            }
            line += &format!(" {best:7.0}");
        }
        println!("{line}");
    }
}
