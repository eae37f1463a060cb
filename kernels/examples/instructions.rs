//! One resampling kernel run `reps` times over the fixed weights of M,
//! for instruction counts under valgrind (`cachegrind` or `callgrind`),
//! which the shared machine's wall clock cannot give reliably:
//!
//! ```sh
//! cargo build --release -p ris-kernels --example instructions
//! valgrind --tool=cachegrind --cache-sim=no \
//!     target/release/examples/instructions reservoir 1 32 1000
//! ```
//!
//! The count of one call is the difference of two runs with different
//! `reps`, divided by the difference: the setup cancels.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris_kernels::{RESAMPLERS, weights};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, k, m, reps] = args.as_slice() else {
        eprintln!("usage: instructions KERNEL K M REPS (kernels as in `ris compare`)");
        std::process::exit(2);
    };
    let (k, m, reps): (usize, usize, usize) = (
        k.parse().expect("K"),
        m.parse().expect("M"),
        reps.parse().expect("REPS"),
    );
    let Some(&(_, _, kernel)) = RESAMPLERS.iter().find(|(n, d, _)| n == name && *d == k) else {
        eprintln!("no kernel {name} with K = {k}");
        std::process::exit(2);
    };
    let w = weights(m);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut total = 0usize;
    for _ in 0..reps {
        total = total.wrapping_add(kernel(black_box(&w), &mut rng));
    }
    println!("{total}");
}
