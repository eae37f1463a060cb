//! One end-to-end row of `ris compare` on the book's problem, timed alone
//! (for `perf record` and for interleaved wall-clock runs on one core): ns
//! per candidate of `N` estimates of M candidates and K draws.
//!
//! ```sh
//! cargo build --release -p ris-kernels --example end_to_end
//! taskset -c 1 target/release/examples/end_to_end bare 10000 1 3000
//! taskset -c 1 target/release/examples/end_to_end reservoir 10000 1 3000
//! ```
//!
//! The ways: `bare` (the bare candidate loop, `book-bare-loop`), `checked`
//! (the bare loop with the library's weight `resampling_weight`, which
//! tests the density), `reservoir` and `cdf` (`ris-reservoir` and
//! `ris-cdf`).

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::problems::book::Book;
use ris::{Problem, Resampler, Workspace, resampling_weight};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [way, m, k, n] = args.as_slice() else {
        eprintln!("usage: end_to_end bare|checked|reservoir|cdf M K N");
        std::process::exit(2);
    };
    let (m, k, n): (usize, usize, usize) = (
        m.parse().expect("M"),
        k.parse().expect("K"),
        n.parse().expect("N"),
    );
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut workspace = Workspace::new();
    let mut total = 0.0;
    let start = Instant::now();
    let mut estimates = |resampler| {
        let ris = ris_kernels::book_estimator(m, k, resampler);
        for _ in 0..n {
            total += black_box(ris_kernels::book_ris(&ris, &mut workspace, &mut rng));
        }
    };
    match way.as_str() {
        "bare" => (0..n).for_each(|_| total += black_box(ris_kernels::book_bare_loop(m, &mut rng))),
        "checked" => (0..n).for_each(|_| total += black_box(checked_loop(m, &mut rng))),
        "reservoir" => estimates(Resampler::Reservoir),
        "cdf" => estimates(Resampler::CdfScan),
        _ => {
            eprintln!("no way {way}: bare, checked, reservoir or cdf");
            std::process::exit(2);
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "{way} M={m} K={k}: {:.3} ns per candidate ({total})",
        seconds * 1e9 / (n * m) as f64
    );
}

/// `book_bare_loop` with each weight made by `resampling_weight`, which
/// turns a density that is not positive and finite into a NaN weight.
#[inline(never)]
fn checked_loop(m: usize, rng: &mut Xoshiro256PlusPlus) -> f64 {
    let book = Book::new();
    let mut sum = 0.0;
    for _ in 0..m {
        let c = book.draw(rng);
        sum += resampling_weight(book.target(&c.sample), c.pdf);
    }
    sum
}
