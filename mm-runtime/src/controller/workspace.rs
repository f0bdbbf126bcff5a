//! Carving the caller's `f64` buffer into the named slices of a controller.

/// Hands out consecutive slices of a buffer.
pub(crate) struct Carver<'w> {
    rest: &'w mut [f64],
}

impl<'w> Carver<'w> {
    pub(crate) fn new(buf: &'w mut [f64]) -> Self {
        Carver { rest: buf }
    }

    /// The next `n` entries.
    pub(crate) fn take(&mut self, n: usize) -> &'w mut [f64] {
        let rest = core::mem::take(&mut self.rest);
        let (head, tail) = rest.split_at_mut(n);
        self.rest = tail;
        head
    }
}
