//! How the tuner reads time: the wall clock, or a cost model.

use std::time::Instant;

use super::fit::measured_seconds;

/// The work a timed section did: what a cost model charges for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Work {
    /// Candidates drawn and weighed.
    pub candidates: u64,
    /// Integrand evaluations.
    pub integrands: u64,
    /// Estimates made (0 for a batch of integrand calls alone).
    pub estimates: u64,
}

/// How the tuner reads time: the wall clock, or, for tests and what-if
/// studies, a cost model.
pub trait Stopwatch {
    /// Starts timing a section.
    fn start(&mut self);
    /// Seconds since [`start`](Self::start), for a section that did `work`.
    fn seconds(&mut self, work: Work) -> f64;
}

/// The wall clock: `Instant` differences; the work is ignored.
///
/// # Example
///
/// ```
/// use ris::tune::{Stopwatch, WallClock, Work};
///
/// let mut clock = WallClock::default();
/// clock.start();
/// assert!(clock.seconds(Work::default()) >= 0.0);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct WallClock {
    started: Option<Instant>,
}

impl Stopwatch for WallClock {
    fn start(&mut self) {
        self.started = Some(Instant::now());
    }

    fn seconds(&mut self, _: Work) -> f64 {
        self.started.map_or(0.0, |s| s.elapsed().as_secs_f64())
    }
}

/// A clock that charges `candidate` seconds per candidate and `integrand`
/// seconds per integrand evaluation: `T = candidates·T_X + integrands·T_Y`
/// exactly (estimates themselves are free). It makes the tuner
/// deterministic, and answers "what if the integrand cost 100 times
/// more?".
///
/// # Example
///
/// ```
/// use ris::tune::{CostModel, Stopwatch, Work};
///
/// let mut clock = CostModel { candidate: 1e-8, integrand: 1e-6 };
/// clock.start();
/// let work = Work { candidates: 100, integrands: 1, estimates: 1 };
/// assert_eq!(clock.seconds(work), 100.0 * 1e-8 + 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostModel {
    /// T_X, seconds per candidate.
    pub candidate: f64,
    /// T_Y, seconds per integrand evaluation.
    pub integrand: f64,
}

impl Stopwatch for CostModel {
    fn start(&mut self) {}

    fn seconds(&mut self, work: Work) -> f64 {
        measured_seconds(
            work.candidates as f64,
            work.integrands as f64,
            self.candidate,
            self.integrand,
        )
    }
}
