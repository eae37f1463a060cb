//! Independent random streams from one seed, one per chunk of work.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// `count` independent random streams from one seed: stream `c` is
/// `Xoshiro256PlusPlus::seed_from_u64(seed)` advanced by `c` calls of
/// `jump()`, 2¹²⁸ steps each, so no two streams overlap.
///
/// Give each parallel task its own stream, in a fixed assignment of work to
/// streams, and the results do not depend on the number of threads;
/// [`per_stream`] does just that.
///
/// # Example
///
/// ```
/// use rand::Rng;
///
/// let mut streams = ris::batch::streams(7, 3);
/// assert_eq!(streams.len(), 3);
/// let first = streams[0].next_u64();
/// assert_ne!(first, streams[1].next_u64());
/// assert_eq!(ris::batch::streams(7, 1)[0].next_u64(), first);
/// ```
pub fn streams(seed: u64, count: usize) -> Vec<Xoshiro256PlusPlus> {
    let mut stream = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let this = stream.clone();
            stream.jump();
            this
        })
        .collect()
}

/// `work(c, stream_c)` for every chunk `c` in `0..count`, each with its
/// own stream of [`streams`]`(seed, count)`, in parallel with rayon (with
/// the default `parallel` feature; without it, in turn on the calling
/// thread); the results in chunk order.
///
/// Chunk `c` always gets stream `c`, so the results are the same whatever
/// the thread count.
///
/// # Example
///
/// ```
/// use rand::Rng;
///
/// let firsts = ris::batch::per_stream(7, 3, |_, mut rng| rng.next_u64());
/// let again: Vec<u64> = ris::batch::streams(7, 3).iter_mut().map(|r| r.next_u64()).collect();
/// assert_eq!(firsts, again);
/// ```
pub fn per_stream<T, F>(seed: u64, count: usize, work: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize, Xoshiro256PlusPlus) -> T + Sync + Send,
{
    let streams = streams(seed, count).into_iter().enumerate();
    #[cfg(feature = "parallel")]
    let results = streams
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(c, rng)| work(c, rng))
        .collect();
    #[cfg(not(feature = "parallel"))]
    let results = streams.map(|(c, rng)| work(c, rng)).collect();
    results
}
