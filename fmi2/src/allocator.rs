//! The global allocator of every binary that links this crate: the system allocator, except
//! while the library's load-time constructor runs, when allocations come from a small arena in
//! the library's own static memory; it also counts a thread's allocations on request
//! ([`count_allocations`], for tests that a code path does not allocate). Being the one global
//! allocator of the workspace's binaries, it is where such counting has to live: a second
//! `#[global_allocator]` in a binary that links this crate does not compile.
//!
//! Why: Rust's standard library keeps a few buffers in statics that it allocates on first use
//! and never frees: `std::io::stdout()`'s 1 KB line buffer is one, and the controller's QP solver
//! (Clarabel) calls `std::io::stdout()` whenever it builds a solver, even with its output off. An
//! FMU's library is loaded and unloaded once per run by many importers (fmpy unloads it in
//! `fmi2FreeInstance`), and each load has its own copy of those statics: a buffer on the heap
//! whose only pointer is in the library's static memory is lost for good when `dlclose` unmaps
//! that memory (valgrind: "definitely lost", once per load). So [`crate::export_fmu!`]'s
//! constructor calls [`preload_std_statics`], which initializes them while this allocator serves
//! from [`ARENA`]: the buffers then live in the library's `.bss` and go away with it.
//!
//! Outside that window everything goes to [`System`]; freeing or growing a block of the arena
//! (std never does for its line buffer, but the allocator allows it) releases nothing and moves a
//! grown block to the system heap. The cost on every call is one relaxed atomic load and one
//! thread-local flag (allocation) or one address comparison (free, grow).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Bytes of the arena (std's stdout buffer is 1 KB).
const ARENA_SIZE: usize = 4096;

/// The arena: static memory of the library, handed out by a bump pointer.
#[repr(C, align(64))]
struct Arena(UnsafeCell<[u8; ARENA_SIZE]>);

// SAFETY: bytes are handed out once each (an atomic bump pointer), never shared.
unsafe impl Sync for Arena {}

static ARENA: Arena = Arena(UnsafeCell::new([0; ARENA_SIZE]));
/// Next free byte of [`ARENA`] (offset).
static USED: AtomicUsize = AtomicUsize::new(0);
/// True while [`preload_std_statics`] runs.
static CAPTURE: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Whether this thread's allocations are counted ([`count_allocations`]).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// This thread's allocations while counting.
    static COUNTED: Cell<usize> = const { Cell::new(0) };
}

/// Count one allocation (or reallocation) if this thread asked for it.
fn note() {
    // `try_with`: no panic in the allocator, even while the thread's locals are torn down.
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNTED.try_with(|c| c.set(c.get() + 1));
    }
}

/// Run `f` and return its result with the number of heap allocations and reallocations this
/// thread made meanwhile (other threads' are not counted; calls do not nest).
pub fn count_allocations<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNTED.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, COUNTED.with(Cell::get))
}

fn arena_start() -> usize {
    ARENA.0.get() as usize
}

fn in_arena(ptr: *mut u8) -> bool {
    let p = ptr as usize;
    (arena_start()..arena_start() + ARENA_SIZE).contains(&p)
}

/// `layout` from the arena, or NULL if it does not fit.
fn arena_alloc(layout: Layout) -> *mut u8 {
    let mut used = USED.load(Ordering::Relaxed);
    loop {
        let start = (arena_start() + used).next_multiple_of(layout.align()) - arena_start();
        let end = match start.checked_add(layout.size()) {
            Some(e) if e <= ARENA_SIZE => e,
            _ => return std::ptr::null_mut(),
        };
        match USED.compare_exchange_weak(used, end, Ordering::AcqRel, Ordering::Relaxed) {
            // SAFETY: start + size <= ARENA_SIZE, inside the static array.
            Ok(_) => return unsafe { (ARENA.0.get() as *mut u8).add(start) },
            Err(now) => used = now,
        }
    }
}

/// The allocator (see the module documentation).
pub struct LoadArenaAlloc;

// SAFETY: forwards to `System` except for arena blocks, which are valid, aligned, disjoint
// static memory that is never handed out twice and never passed to `System`.
unsafe impl GlobalAlloc for LoadArenaAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        if CAPTURE.load(Ordering::Relaxed) {
            let p = arena_alloc(layout);
            if !p.is_null() {
                return p;
            }
        }
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if !in_arena(ptr) {
            // SAFETY: a block of `System` (arena blocks are never passed on).
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        if !in_arena(ptr) {
            // SAFETY: a block of `System`.
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        let Ok(new_layout) = Layout::from_size_align(new_size, layout.align()) else {
            return std::ptr::null_mut();
        };
        // SAFETY: a valid layout of non-zero size (`realloc`'s contract).
        let new = unsafe { System.alloc(new_layout) };
        if !new.is_null() {
            // SAFETY: both blocks hold at least min(old, new) bytes and do not overlap.
            unsafe { std::ptr::copy_nonoverlapping(ptr, new, layout.size().min(new_size)) };
        }
        new
    }
}

#[global_allocator]
static GLOBAL: LoadArenaAlloc = LoadArenaAlloc;

/// Initialize the standard library's lazily allocated statics (`std::io::stdout()`'s buffer)
/// with their memory in the arena. Called by [`crate::export_fmu!`]'s load-time constructor,
/// before any other code of the library runs.
pub fn preload_std_statics() {
    CAPTURE.store(true, Ordering::SeqCst);
    let _ = std::io::stdout();
    CAPTURE.store(false, Ordering::SeqCst);
}

/// Bytes of the arena in use (for tests).
pub fn arena_used() -> usize {
    USED.load(Ordering::Relaxed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_this_threads_allocations_only() {
        let (v, n) = count_allocations(|| std::hint::black_box(vec![1u8; 100]));
        assert_eq!((v.len(), n), (100, 1));
        let ((), n) = count_allocations(|| {
            let mut v: Vec<u64> = std::hint::black_box(Vec::with_capacity(1));
            v.extend([1, 2]); // grows: a reallocation
            std::hint::black_box(&v);
            std::thread::scope(|s| {
                s.spawn(|| std::hint::black_box(vec![0u8; 10]));
            });
        });
        // the Vec's allocation and its growth, the spawned thread's handle bookkeeping on this
        // thread, not the spawned thread's own vector
        assert!(n >= 2, "{n}");
        let ((), n) = count_allocations(|| {
            std::hint::black_box(1 + 1);
        });
        assert_eq!(n, 0);
    }
}
