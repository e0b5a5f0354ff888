"""Arrays reused from step to step, so that the step loop allocates no array that grows with N
(global steps and individual-step cycles alike).

A `Workspace` hands out named buffers: `array(name, n)` is a view of the first n rows of a
buffer that is allocated the first time, and again only when n exceeds its capacity (then with
`GROWTH` headroom, so a size that fluctuates from step to step, like the candidate lists,
settles after a few steps). The particle count falls during a run (accretion, open
boundaries), so after the first step nothing is allocated, unless particles are split
(disc.split_h_over_H), when the buffers grow with the count. `spare(name, a)` is the other half of
a double buffer: the Hilbert reordering gathers each particle field into the buffer that the
field does not occupy.

A buffer's contents live until the next call that asks for the same name: a caller that keeps
an array past the next evaluation must copy it. `allocations` counts the buffers allocated or
grown (`benchmarks/allocation.py` reports it per step).
"""
import numpy as np

GROWTH = 0.25   # headroom when a buffer is allocated again because it was too small


class Workspace:
    """Named, reusable arrays (module docstring)."""

    def __init__(self):
        self._buffers = {}
        self._pairs = {}
        self.allocations = 0     # buffers allocated or grown so far

    def _fit(self, buf, n, tail, dtype):
        return buf is not None and buf.shape[0] >= n and buf.shape[1:] == tail and buf.dtype == dtype

    def array(self, name, n, tail=(), dtype=np.float64, headroom=0.0):
        """A view of n rows (shape (n, *tail)) of the buffer `name`; contents undefined.

        headroom: extra capacity (a fraction of n) on the first allocation, for sizes that vary."""
        buf = self._buffers.get(name)
        if buf is not None and buf.shape[0] >= n and buf.dtype == dtype and buf.shape[1:] == tail:
            return buf[:n]   # the common case, checked first (an individual-step cycle asks ~2,000 times)
        tail = tuple(tail)
        dtype = np.dtype(dtype)
        if not self._fit(buf, n, tail, dtype):
            grow = GROWTH if buf is not None else headroom
            buf = np.empty((n + int(grow * n),) + tail, dtype=dtype)
            self._buffers[name] = buf
            self.allocations += 1
        return buf[:n]

    def adopt(self, name, arr):
        """Keep `arr` (a kernel's output that outgrew the buffer `name`) as that buffer."""
        self._buffers[name] = arr
        self.allocations += 1

    def capacity(self, name):
        """Rows the buffer `name` holds (0 if it does not exist yet)."""
        buf = self._buffers.get(name)
        return 0 if buf is None else buf.shape[0]

    def buffer(self, name):
        """The whole buffer `name` (for a kernel that fills as much of it as it needs), or None."""
        return self._buffers.get(name)

    def spare(self, name, a):
        """A view of len(a) rows of the half of the double buffer `name` that a does not occupy."""
        n, dtype = a.shape[0], a.dtype
        pair = self._pairs.get(name)
        if pair is None or not all(self._fit(b, n, a.shape[1:], dtype) for b in pair):
            pair = [np.empty(a.shape, dtype=dtype), np.empty(a.shape, dtype=dtype)]
            self._pairs[name] = pair
            self.allocations += 2
        first = pair[0][:n]
        return pair[1][:n] if np.may_share_memory(a, pair[0]) else first


class NullWorkspace:
    """A workspace that keeps nothing: every request is a new array (the allocating reference
    of the step, `tests/test_workspace.py`; same interface as `Workspace`)."""

    def __init__(self):
        self.allocations = 0

    def array(self, name, n, tail=(), dtype=np.float64, headroom=0.0):
        self.allocations += 1
        return np.empty((n,) + tuple(tail), dtype=dtype)

    def adopt(self, name, arr):
        pass

    def capacity(self, name):
        return 0

    def buffer(self, name):
        return None

    def spare(self, name, a):
        self.allocations += 1
        return np.empty(a.shape, dtype=a.dtype)
