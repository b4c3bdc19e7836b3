//! A kernel as its schedule declares it: the declaration is the kernel's identity (a
//! schedule records by it, the engine keeps its pipeline by it, reports name it), and its
//! accesses are the one place that says what it touches, from which the recording places
//! every barrier.

use crate::gpu::layout::Binding;

/// One of a schedule's kernels. Declared as a `static`, and compared by address: two
/// declarations are the same kernel only if they are the same declaration.
#[derive(Debug)]
pub struct KernelDecl {
    /// The compiled kernel it runs: its path under `glsl/` without `.comp`, as build.rs
    /// names it (`gpu::kernels`).
    pub path: &'static str,
    /// The frame's buffers it reads and does not write. The scene's buffers and the frame
    /// constants are written before the frame and only read during it, so they need no
    /// entry.
    pub reads: &'static [Binding],
    /// The frame's buffers it writes (and may read).
    pub writes: &'static [Binding],
    /// The buffer whose words give its workgroup count, for a launch sized by the GPU
    /// (indirect dispatch). Such a kernel may be launched with a size from the host too
    /// (the thesis schedule's root).
    pub indirect: Option<Binding>,
}

impl KernelDecl {
    /// Its name in reports: the file name of its path.
    pub fn name(&self) -> &'static str {
        self.path
            .rsplit_once('/')
            .map_or(self.path, |(_, name)| name)
    }

    /// Whether `other` is this very declaration.
    pub fn is(&self, other: &KernelDecl) -> bool {
        std::ptr::eq(self, other)
    }
}
