//! A `#![no_std]` consumer of the `ris` library without default features.
//!
//! It defines its own panic handler, so it fails to build ("duplicate lang
//! item `panic_impl`") if anything in its dependency tree links `std`.

#![no_std]

use core::alloc::{GlobalAlloc, Layout};

use ris::Reservoir;

/// An allocator with no heap: the calls below allocate nothing, and a
/// `no_std` program names its own allocator for `alloc`.
struct NoHeap;

// SAFETY: `alloc` always reports failure (null), which the contract allows.
unsafe impl GlobalAlloc for NoHeap {
    unsafe fn alloc(&self, _: Layout) -> *mut u8 {
        core::ptr::null_mut()
    }
    unsafe fn dealloc(&self, _: *mut u8, _: Layout) {}
}

#[global_allocator]
static HEAP: NoHeap = NoHeap;

/// One draw from four weights, by a keyed stream.
#[unsafe(no_mangle)]
pub extern "C" fn ris_nostd_draw(seed: u64) -> u32 {
    let mut rng = ris::stream::keyed(seed, 0);
    let mut reservoir = Reservoir::new();
    for (i, w) in [1.0, 2.0, 0.0, 4.0].into_iter().enumerate() {
        reservoir.push(i as u32, w, &mut rng);
    }
    reservoir.into_sample().unwrap_or(u32::MAX)
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
