//! The one parallel run of N estimates, shared by every estimator.

use std::time::Instant;

use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::ParamError;
use crate::moments::Moments;
use crate::stream::per_stream;
use crate::summary::{Estimate, Summary};
use crate::value::{Value, map};

/// Candidates per random stream, about. A chunk's size depends only on M,
/// never on the thread count, so the streams, and hence the results, do
/// not depend on how many threads share the work; and it is large enough
/// that a stream's `jump()` (256 steps of the generator) costs little.
pub(crate) const CHUNK_CANDIDATES: usize = 1 << 14;

/// The estimates of one chunk: their moments and counts.
#[derive(Debug, Clone, Copy)]
struct Chunk<V> {
    moments: Moments<V>,
    invalid: u64,
    violations: u64,
}

/// Runs `estimates` estimates of M `candidates` and K `draws` each, cut
/// into chunks of `C = max(1, ⌊2¹⁴ / M⌋)` estimates, chunk `c` on stream
/// `c` of [`streams`](crate::batch::streams)`(seed, ⌈N / C⌉)` with a
/// workspace of its own, the chunks in parallel; `progress` hears of each
/// chunk's estimates as it ends. The chunks are merged in chunk order, so
/// the summary, but for `seconds`, is the same bit for bit on any thread
/// count. A vector value's moments are per component.
pub(crate) fn run_chunks<V, W, F>(
    (candidates, draws): (usize, usize),
    estimates: usize,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
    estimate: F,
) -> Result<Summary<V>, ParamError>
where
    V: Value,
    W: Default,
    F: Fn(&mut W, &mut Xoshiro256PlusPlus) -> Estimate<V> + Sync + Send,
{
    if estimates == 0 {
        return Err(ParamError::ZeroEstimates);
    }
    let start = Instant::now();
    let chunk = (CHUNK_CANDIDATES / candidates.max(1)).max(1);
    let chunks = estimates.div_ceil(chunk);
    let parts = per_stream(seed, chunks, |c, mut rng| {
        let mut workspace = W::default();
        let mut part = Chunk {
            moments: Moments::empty(),
            invalid: 0,
            violations: 0,
        };
        let len = chunk.min(estimates - c * chunk);
        for _ in 0..len {
            let e = estimate(&mut workspace, &mut rng);
            part.moments.add(e.value);
            part.invalid += e.invalid;
            part.violations += e.support_violations;
        }
        progress(len as u64);
        part
    });
    let total = parts
        .into_iter()
        .reduce(|a, b| Chunk {
            moments: a.moments.merge(b.moments),
            invalid: a.invalid + b.invalid,
            violations: a.violations + b.violations,
        })
        .expect("at least one chunk");
    let seconds = start.elapsed().as_secs_f64();
    let variance = total.moments.sample_variance();
    Ok(Summary {
        mean: total.moments.mean(),
        variance,
        std_error: variance.map(|v| map(v, |v| (v / estimates as f64).sqrt())),
        estimates,
        candidates,
        draws,
        candidates_drawn: (estimates as u64).saturating_mul(candidates as u64),
        invalid: total.invalid,
        support_violations: total.violations,
        seconds,
    })
}
