//! Independent random streams from one seed: by key in O(1) ([`keyed`]),
//! or one per chunk of work by jumps ([`streams`], [`per_stream`]).

use alloc::vec::Vec;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// The golden-ratio increment of SplitMix64, ⌊2⁶⁴/φ⌋ (odd).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser (Stafford's Mix13): a bijection of `u64` whose
/// output bits each depend on every input bit.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The random stream of `key` under `seed`, in O(1): no jumps, and no
/// dependence on any other key, so a renderer gets the same numbers for a
/// pixel (or a pixel and frame, or a sample index) whatever order or thread
/// computes it.
///
/// # Algorithm
///
/// The 256-bit state of xoshiro256++ (Blackman & Vigna 2018) is
/// `[mix(s + γ), mix(s + 2γ), mix(k + 3γ), mix(k + 4γ)]` for seed `s`, key
/// `k`, the SplitMix64 increment γ and its bijective finaliser `mix`
/// (Steele, Lea & Flood 2014). Because `mix` is a bijection, the first word
/// determines the seed and the third the key: distinct `(seed, key)` pairs
/// get distinct states, never the all-zero one. All states lie on the one
/// cycle of length 2²⁵⁶ − 1, so two of `n` keyed streams of length `L`
/// overlap with probability below `n² L / 2²⁵⁶` for states spread by the
/// finaliser: about 2⁻¹⁵⁶ for a billion streams of 2⁴⁰ numbers each.
///
/// This is a documented hash of `(seed, key)` into the state, not a
/// cryptographic one; `tests/streams.rs` checks by chi-square that the
/// streams of neighbouring keys and seeds are uncorrelated. The map is
/// part of the value-stability promise: the same `(seed, key)` gives the
/// same stream in every release.
///
/// # Performance
///
/// Eight multiplications to build; the stream then costs what
/// xoshiro256++ costs (about 1 ns per `u64`).
///
/// # Example
///
/// Pack a pixel and a frame into the key; each pixel's numbers are its
/// own:
///
/// ```
/// use rand::Rng;
/// use ris::stream::keyed;
///
/// let key = |x: u32, y: u32, frame: u32| (u64::from(frame) << 40) | (u64::from(y) << 20) | u64::from(x);
/// let mut a = keyed(7, key(3, 5, 0));
/// let mut b = keyed(7, key(3, 5, 0));
/// assert_eq!(a.next_u64(), b.next_u64());
/// assert_ne!(keyed(7, key(4, 5, 0)).next_u64(), keyed(7, key(3, 5, 0)).next_u64());
/// ```
pub fn keyed(seed: u64, key: u64) -> Xoshiro256PlusPlus {
    let words = [
        mix(seed.wrapping_add(GAMMA)),
        mix(seed.wrapping_add(GAMMA.wrapping_mul(2))),
        mix(key.wrapping_add(GAMMA.wrapping_mul(3))),
        mix(key.wrapping_add(GAMMA.wrapping_mul(4))),
    ];
    let mut bytes = [0u8; 32];
    for (chunk, word) in bytes.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(bytes)
}

/// `count` independent random streams from one seed: stream `c` is
/// `Xoshiro256PlusPlus::seed_from_u64(seed)` advanced by `c` calls of
/// `jump()`, 2¹²⁸ steps each, so no two streams overlap.
///
/// Give each parallel task its own stream, in a fixed assignment of work to
/// streams, and the results do not depend on the number of threads;
/// [`per_stream`] does just that. Stream `c` takes O(c) jumps to reach:
/// where work is addressed by a key (a pixel, a frame), [`keyed`] gives
/// its stream in O(1).
///
/// # Example
///
/// ```
/// use rand::Rng;
///
/// let mut streams = ris::stream::streams(7, 3);
/// assert_eq!(streams.len(), 3);
/// let first = streams[0].next_u64();
/// assert_ne!(first, streams[1].next_u64());
/// assert_eq!(ris::stream::streams(7, 1)[0].next_u64(), first);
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
/// let firsts = ris::stream::per_stream(7, 3, |_, mut rng| rng.next_u64());
/// let again: Vec<u64> = ris::stream::streams(7, 3).iter_mut().map(|r| r.next_u64()).collect();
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn mix_is_splitmix64s_finaliser() {
        // SplitMix64 seeded with 0 outputs mix(γ) first: 0xe220a8397b1dcdaf.
        assert_eq!(mix(GAMMA), 0xe220_a839_7b1d_cdaf);
        assert_eq!(mix(0), 0);
    }

    #[test]
    fn keyed_state_is_the_documented_words() {
        // Xoshiro256++'s first output is rotl(s0 + s3, 23) + s0.
        for (seed, key) in [(0u64, 0u64), (7, 1), (u64::MAX, 12345)] {
            let s0 = mix(seed.wrapping_add(GAMMA));
            let s3 = mix(key.wrapping_add(GAMMA.wrapping_mul(4)));
            let first = s0.wrapping_add(s3).rotate_left(23).wrapping_add(s0);
            assert_eq!(keyed(seed, key).next_u64(), first, "({seed}, {key})");
        }
    }

    #[test]
    fn keyed_streams_differ_by_seed_and_by_key() {
        let first = |seed, key| keyed(seed, key).next_u64();
        assert_ne!(first(1, 2), first(2, 1));
        assert_ne!(first(0, 0), first(0, 1));
        assert_ne!(first(0, 0), first(1, 0));
        assert_eq!(first(9, 9), first(9, 9));
    }
}
