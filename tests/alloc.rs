//! The streaming paths never touch the heap, whatever M is: checked by
//! counting allocations on the calling thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::problems::book::Book;
use ris::{Estimator, MultiReservoir, Resampler, Reservoir, Ris, Workspace};

thread_local! {
    // `const` initialisation: reading it never allocates.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: forwards to the system allocator unchanged, and only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: the caller's contract is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// `push`, `push_with`, `merge`, `extend` and `extend_with` of both
/// reservoirs make no allocation, for a stream of any length.
#[test]
fn the_counter_sees_allocations() {
    let n = allocations_in(|| drop(std::hint::black_box(vec![1u8; 3])));
    assert_eq!(n, 1);
}

#[test]
fn reservoirs_never_allocate() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let n = allocations_in(|| {
        let mut a = Reservoir::new();
        let mut b = Reservoir::new();
        let mut multi = MultiReservoir::<u64, 8>::new();
        let mut other = MultiReservoir::<u64, 8>::new();
        for i in 0..1_000_000u64 {
            let w = (i % 7) as f64;
            a.push(i, w, &mut rng);
            b.push_with(|| i, f64::NAN, &mut rng);
            let _ = b.try_push(i, w, &mut rng);
            multi.push(i, w, &mut rng);
            other.push_with(|| i, w + 0.5, &mut rng);
        }
        a.merge(b, &mut rng);
        multi.merge(other, &mut rng);
        assert!(a.sample().is_some() && multi.samples().count() == 8);
        // The slice APIs too.
        let weights = [0.5; 1000];
        let samples = [7u64; 1000];
        a.extend(&samples, &weights, &mut rng);
        a.extend_with(&weights, |i| i as u64, &mut rng);
        multi.extend(&samples, &weights, &mut rng);
        multi.extend_with(&weights, |i| i as u64, &mut rng);
    });
    assert_eq!(n, 0);
}

/// One estimate with M = 10⁷ candidates into a fresh workspace makes the
/// same allocations as one with M = 64, at most two (the block's buffers
/// of samples and of weights): memory stays flat whatever M is; and
/// repeated estimates that reuse a workspace make none.
#[test]
fn estimates_never_allocate_per_candidate() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let book = Book::new();
    let fresh = |m: usize, rng: &mut Xoshiro256PlusPlus| {
        let ris = Ris::new(m, 1).unwrap();
        let mut workspace = Workspace::new();
        allocations_in(|| {
            ris.estimate(&book, &mut workspace, rng);
        })
    };
    let small = fresh(64, &mut rng);
    assert!(small <= 2, "{small} allocations");
    assert_eq!(fresh(10_000_000, &mut rng), small);
    let mut workspace = Workspace::new();
    for ris in [
        Ris::new(64, 1).unwrap(),
        Ris::new(1000, 1).unwrap(),
        Ris::new(64, 10).unwrap(),
        Ris::new(1000, 10).unwrap(),
        Ris::new(64, 10).unwrap().with_resampler(Resampler::CdfScan),
    ] {
        // The first use sizes the workspace; later ones reuse it.
        ris.estimate(&book, &mut workspace, &mut rng);
        let n = allocations_in(|| {
            for _ in 0..1000 {
                ris.estimate(&book, &mut workspace, &mut rng);
            }
        });
        assert_eq!(n, 0, "{ris:?}");
    }
}
