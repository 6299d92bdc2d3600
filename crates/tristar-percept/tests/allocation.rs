//! A PLY header's element counts are claims, not data: reading a file whose header declares ten million vertices
//! or faces over a body of a few bytes must fail (truncated) without allocating for ten million elements first.
//! This test binary counts the largest single allocation made while each file is read.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator; only the requested size is recorded.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract for `layout` is passed on as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with this layout (in `alloc` above).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as for `dealloc`; `new_size` comes from the caller under the same contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Largest = Largest;

#[test]
fn ten_million_element_headers_allocate_nothing_large() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bad/meshes");
    for name in ["ten_million_faces.ply", "ten_million_vertices.ply"] {
        LARGEST.store(0, Ordering::Relaxed);
        let err = tristar_percept::io::read_mesh(dir.join(name)).expect_err("a truncated file");
        let largest = LARGEST.load(Ordering::Relaxed);
        assert!(err.to_string().contains("file ends early"), "{name}: {err}");
        assert!(largest < 1 << 20, "{name}: an allocation of {largest} bytes while reading a file of a few hundred");
    }
}
