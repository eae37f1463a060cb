//! The global indices a reservoir or a summary has taken in: sorted,
//! disjoint ranges, so that a merge can refuse to count an index twice.

use serde::{Deserialize, Serialize};

/// Sorted, disjoint, non-empty half-open ranges `[start, end)`, with
/// touching neighbours joined into one.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Covered(Vec<(u64, u64)>);

impl Covered {
    /// No index.
    pub fn new() -> Covered {
        Covered(Vec::new())
    }

    /// The ranges, in order.
    pub fn ranges(&self) -> &[(u64, u64)] {
        &self.0
    }

    /// How many indices are covered.
    pub fn total(&self) -> u64 {
        self.0.iter().map(|(a, b)| b - a).sum()
    }

    /// Whether `x` is covered (binary search).
    pub fn contains(&self, x: u64) -> bool {
        let i = self.0.partition_point(|&(_, end)| end <= x);
        self.0.get(i).is_some_and(|&(start, _)| start <= x)
    }

    /// The union with `other`, or the first range of `other` that shares
    /// an index with `self` (nothing changed then). Linear in both.
    pub fn union(&self, other: &Covered) -> Result<Covered, (u64, u64)> {
        let (mut a, mut b) = (self.0.iter().peekable(), other.0.iter().peekable());
        let mut out: Vec<(u64, u64)> = Vec::with_capacity(self.0.len() + other.0.len());
        loop {
            let next = match (a.peek(), b.peek()) {
                (Some(&&x), Some(&&y)) => {
                    if x.0 < y.1 && y.0 < x.1 {
                        return Err(y);
                    }
                    if x.0 < y.0 {
                        a.next();
                        x
                    } else {
                        b.next();
                        y
                    }
                }
                (Some(&&x), None) => {
                    a.next();
                    x
                }
                (None, Some(&&y)) => {
                    b.next();
                    y
                }
                (None, None) => break,
            };
            match out.last_mut() {
                Some(last) if last.1 == next.0 => last.1 = next.1,
                _ => out.push(next),
            }
        }
        Ok(Covered(out))
    }

    /// `[start, end)` added, or the range itself when it shares an index
    /// with `self`; an empty range changes nothing.
    pub fn insert(&mut self, start: u64, end: u64) -> Result<(), (u64, u64)> {
        if start < end {
            *self = self.union(&Covered(vec![(start, end)]))?;
        }
        Ok(())
    }

    /// Checks the invariant of a stored value: every range non-empty,
    /// ranges sorted, apart and not touching.
    pub fn check(&self) -> Result<(), &'static str> {
        if self.0.iter().any(|&(a, b)| a >= b) {
            return Err("covered: an empty or reversed range");
        }
        if self.0.windows(2).any(|w| w[0].1 >= w[1].0) {
            return Err("covered: ranges not sorted and apart");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_joins_neighbours_and_refuses_overlaps() {
        let mut c = Covered::new();
        c.insert(10, 20).unwrap();
        c.insert(0, 10).unwrap();
        c.insert(30, 40).unwrap();
        assert_eq!(c.ranges(), &[(0, 20), (30, 40)]);
        assert_eq!(c.insert(15, 31), Err((15, 31)));
        assert_eq!(c.ranges(), &[(0, 20), (30, 40)]);
        c.insert(20, 30).unwrap();
        assert_eq!(c.ranges(), &[(0, 40)]);
        assert_eq!(c.total(), 40);
        assert!(c.contains(39) && !c.contains(40));
        c.insert(5, 5).unwrap();
        assert!(c.check().is_ok());
        assert!(Covered(vec![(0, 2), (2, 3)]).check().is_err());
        assert!(Covered(vec![(3, 3)]).check().is_err());
    }
}
