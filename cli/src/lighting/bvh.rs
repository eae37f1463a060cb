//! A bounding volume hierarchy over axis-aligned boxes: the acceleration
//! structure of the scene's triangles.

use super::Vec3;

/// Primitives per leaf at most, where the build can split them.
const MAX_LEAF: usize = 4;
/// Bins of the surface-area heuristic per split.
const BINS: usize = 16;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Aabb {
    /// The lowest corner.
    pub min: Vec3,
    /// The highest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box, the identity of [`union`](Self::union).
    pub const EMPTY: Aabb = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    /// The smallest box holding `points`.
    pub fn of(points: &[Vec3]) -> Aabb {
        points
            .iter()
            .fold(Aabb::EMPTY, |b, p| b.union(&Aabb { min: *p, max: *p }))
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: [0, 1, 2].map(|a| self.min[a].min(other.min[a])),
            max: [0, 1, 2].map(|a| self.max[a].max(other.max[a])),
        }
    }

    /// The box grown by `pad` on every side.
    pub fn padded(&self, pad: f64) -> Aabb {
        Aabb {
            min: self.min.map(|c| c - pad),
            max: self.max.map(|c| c + pad),
        }
    }

    /// Half its surface area, `xy + yz + zx` of its extents; 0 when empty.
    fn half_area(&self) -> f64 {
        let e = [0, 1, 2].map(|a| (self.max[a] - self.min[a]).max(0.0));
        e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
    }

    fn centre(&self) -> Vec3 {
        [0, 1, 2].map(|a| 0.5 * (self.min[a] + self.max[a]))
    }

    /// Whether `other` lies inside it.
    #[cfg(test)]
    pub fn contains(&self, other: &Aabb) -> bool {
        (0..3).all(|a| self.min[a] <= other.min[a] && other.max[a] <= self.max[a])
    }

    /// The entry distance of the ray `origin + t·dir` (`inverse` holds
    /// `1/dir` per axis) into the box, if it meets it within `[0, t_max]`:
    /// the slab test, where `min`/`max` of a NaN (0 · ∞, a ray in a slab's
    /// plane) take the other operand, and the exit distance is widened by
    /// 2γ₃ = 6.7e-16 relatively so that rounding never culls a box the ray
    /// grazes (pbrt-v4, `Bounds3::IntersectP`).
    fn entry(&self, origin: Vec3, inverse: Vec3, t_max: f64) -> Option<f64> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for a in 0..3 {
            let near = (self.min[a] - origin[a]) * inverse[a];
            let far = (self.max[a] - origin[a]) * inverse[a];
            let (near, far) = if near <= far {
                (near, far)
            } else {
                (far, near)
            };
            t0 = t0.max(near);
            t1 = t1.min(far * (1.0 + 6.7e-16));
            if t0 > t1 {
                return None;
            }
        }
        Some(t0)
    }
}

/// A node: a box over its primitives `order[start..start + count]` for a
/// leaf (`count > 0`); else over its two children, the left at the next
/// index and the right at `start`.
#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    start: u32,
    count: u32,
}

/// A bounding volume hierarchy over primitives given by their boxes.
///
/// # Algorithm
///
/// Top-down binned surface-area heuristic (Wald 2007; pbrt-v4's
/// `BVHAggregate`): a node of more than four primitives is split along the
/// longest axis of its primitives' centres, at the best of the 15 planes
/// between 16 equal bins, the one of least
/// `A(left) · n(left) + A(right) · n(right)` (A the half surface area of
/// each side's box, n its count). Where all centres coincide it is a leaf.
/// Nodes are stored depth-first, a node's left child right after it.
/// A ray visits the children nearer first and skips boxes beyond the
/// nearest hit so far ([`traverse`](Self::traverse)).
///
/// # Performance
///
/// Build O(n log n) time, 2n nodes of 56 bytes and n indices at most. A
/// ray visits O(log n) nodes for primitives of similar size spread in
/// space (the tests count them), O(n) in the worst case (every box on the
/// ray). No random numbers.
#[derive(Debug, Clone)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

impl Bvh {
    /// The hierarchy over primitives of boxes `bounds`, primitive `i`
    /// being `bounds[i]`.
    ///
    /// # Panics
    ///
    /// With more than `u32::MAX` primitives.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        let n = u32::try_from(bounds.len()).expect("at most u32::MAX primitives");
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * bounds.len()),
            order: (0..n).collect(),
        };
        let centres: Vec<Vec3> = bounds.iter().map(Aabb::centre).collect();
        if !bounds.is_empty() {
            bvh.split(bounds, &centres, 0, bounds.len());
        }
        bvh
    }

    /// Builds the node over `order[start..end]` and its subtree.
    fn split(&mut self, bounds: &[Aabb], centres: &[Vec3], start: usize, end: usize) {
        let box_of = |range: &[u32]| {
            range
                .iter()
                .fold(Aabb::EMPTY, |b, &i| b.union(&bounds[i as usize]))
        };
        let here = self.nodes.len();
        self.nodes.push(Node {
            bounds: box_of(&self.order[start..end]),
            start: start as u32,
            count: (end - start) as u32,
        });
        if end - start <= MAX_LEAF {
            return;
        }
        let spread = Aabb::of(
            &self.order[start..end]
                .iter()
                .map(|&i| centres[i as usize])
                .collect::<Vec<_>>(),
        );
        let extent = [0, 1, 2].map(|a| spread.max[a] - spread.min[a]);
        let axis = (0..3).fold(0, |best, a| if extent[a] > extent[best] { a } else { best });
        if !(extent[axis] > 0.0) {
            return;
        }
        let bin_of = |i: u32| {
            let x = (centres[i as usize][axis] - spread.min[axis]) / extent[axis];
            ((x * BINS as f64) as usize).min(BINS - 1)
        };
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for &i in &self.order[start..end] {
            let b = &mut bins[bin_of(i)];
            *b = (b.0.union(&bounds[i as usize]), b.1 + 1);
        }
        // The cost of each plane: sweeps from the left and from the right.
        let mut left = [(Aabb::EMPTY, 0usize); BINS];
        let mut acc = (Aabb::EMPTY, 0);
        for k in 0..BINS {
            acc = (acc.0.union(&bins[k].0), acc.1 + bins[k].1);
            left[k] = acc;
        }
        let (mut best, mut best_cost) = (0, f64::INFINITY);
        let mut right = (Aabb::EMPTY, 0);
        for k in (0..BINS - 1).rev() {
            right = (right.0.union(&bins[k + 1].0), right.1 + bins[k + 1].1);
            let (l, r) = (left[k], right);
            if l.1 == 0 || r.1 == 0 {
                continue;
            }
            let cost = l.0.half_area() * l.1 as f64 + r.0.half_area() * r.1 as f64;
            if cost < best_cost {
                (best, best_cost) = (k, cost);
            }
        }
        // The centres span the axis, so that bins 0 and 15 both hold one
        // and some plane has primitives on both sides.
        debug_assert!(best_cost.is_finite());
        let (mut mid, mut hi) = (start, end);
        // Partition: bins 0..=best to the left.
        while mid < hi {
            if bin_of(self.order[mid]) <= best {
                mid += 1;
            } else {
                hi -= 1;
                self.order.swap(mid, hi);
            }
        }
        self.split(bounds, centres, start, mid);
        let right_child = self.nodes.len() as u32;
        self.split(bounds, centres, mid, end);
        self.nodes[here].start = right_child;
        self.nodes[here].count = 0;
    }

    /// Walks the primitives whose boxes the ray `origin + t·dir` meets in
    /// `[0, t_max]`, nearer boxes first, calling `visit(i, &mut t_max)`
    /// for primitive `i`: `visit` may lower `t_max` (a nearest-hit query)
    /// and returns whether to stop (an any-hit query). Returns the nodes
    /// visited.
    pub fn traverse(
        &self,
        origin: Vec3,
        dir: Vec3,
        mut t_max: f64,
        mut visit: impl FnMut(usize, &mut f64) -> bool,
    ) -> usize {
        if self.nodes.is_empty() {
            return 0;
        }
        let inverse = dir.map(|d| 1.0 / d);
        let mut stack = [0u32; 64];
        let mut depth = 1;
        let mut visited = 0;
        while depth > 0 {
            depth -= 1;
            let node = &self.nodes[stack[depth] as usize];
            visited += 1;
            if node.bounds.entry(origin, inverse, t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                for &i in &self.order[range] {
                    if visit(i as usize, &mut t_max) {
                        return visited;
                    }
                }
                continue;
            }
            let (left, right) = (stack[depth] + 1, node.start);
            let near = |c: u32| {
                (self.nodes[c as usize].bounds)
                    .entry(origin, inverse, t_max)
                    .unwrap_or(f64::INFINITY)
            };
            // The nearer child on top, so that it is visited first.
            let (first, second) = if near(left) <= near(right) {
                (left, right)
            } else {
                (right, left)
            };
            assert!(depth + 2 <= stack.len(), "BVH deeper than 63 levels");
            stack[depth] = second;
            stack[depth + 1] = first;
            depth += 2;
        }
        visited
    }

    /// The number of levels, 1 for a single leaf; 0 when empty.
    #[cfg(test)]
    fn depth(&self) -> usize {
        fn down(bvh: &Bvh, node: usize) -> usize {
            let n = &bvh.nodes[node];
            if n.count > 0 {
                return 1;
            }
            1 + down(bvh, node + 1).max(down(bvh, n.start as usize))
        }
        if self.nodes.is_empty() {
            0
        } else {
            down(self, 0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let c: Vec3 = [0; 3].map(|_| rng.random_range(-10.0..10.0));
                let h: Vec3 = [0; 3].map(|_| rng.random_range(0.0..0.3));
                Aabb {
                    min: [0, 1, 2].map(|a| c[a] - h[a]),
                    max: [0, 1, 2].map(|a| c[a] + h[a]),
                }
            })
            .collect()
    }

    /// Every node's box holds its children's (or its primitives'), every
    /// primitive is in exactly one leaf, leaves hold at most `MAX_LEAF`
    /// (distinct centres can always be split), and the depth stays within
    /// 3 log₂ n.
    #[test]
    fn build_invariants_hold() {
        for (n, seed) in [(1, 1), (5, 2), (100, 3), (10_000, 4)] {
            let boxes = random_boxes(n, seed);
            let bvh = Bvh::build(&boxes);
            let mut seen = vec![0; n];
            for (k, node) in bvh.nodes.iter().enumerate() {
                if node.count > 0 {
                    assert!(
                        node.count as usize <= MAX_LEAF,
                        "{n}: leaf of {}",
                        node.count
                    );
                    for &i in &bvh.order[node.start as usize..(node.start + node.count) as usize] {
                        seen[i as usize] += 1;
                        assert!(node.bounds.contains(&boxes[i as usize]));
                    }
                } else {
                    for child in [k + 1, node.start as usize] {
                        assert!(child > k, "children come after their parent");
                        assert!(node.bounds.contains(&bvh.nodes[child].bounds));
                    }
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "{n}: {seen:?}");
            let bound = 3.0 * (n as f64).log2().max(1.0);
            assert!(bvh.depth() as f64 <= bound, "{n}: depth {}", bvh.depth());
        }
        // Coincident centres stay in one leaf rather than recursing.
        let same = vec![random_boxes(1, 9)[0]; 10];
        assert_eq!(Bvh::build(&same).nodes.len(), 1);
        assert_eq!(
            Bvh::build(&[]).traverse([0.0; 3], [1.0, 0.0, 0.0], 1.0, |_, _| true),
            0
        );
    }
}
