"""The switch between compiled and plain-Python kernels.

The physics kernels (scalar functions of floats and the project's NamedTuples of
arrays) are the one implementation of the physics; they are compiled with numba, a
required dependency. The array functions of the API (``atmosphere_state``, ``forces``,
``eom_rhs``, the interpolants…) are compiled loops over them, fed by :func:`flat_inputs`.
With ``ECLIMB_NO_JIT`` set (to anything non-empty other than ``"0"``) kernels and loops
are plain Python functions instead: the checking path, the same code run by the
interpreter (slow: a table build takes hours).
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["JIT_ENABLED", "jit", "kernel", "inline_kernel", "flat_inputs"]


def _jit_wanted() -> bool:
    flag = os.environ.get("ECLIMB_NO_JIT", "")
    return flag == "" or flag == "0"


if _jit_wanted():
    import numba as _numba  # a required dependency (pyproject.toml)
else:
    _numba = None

#: True when the kernels are numba-compiled.
JIT_ENABLED: bool = _numba is not None

if _numba is not None:
    #: ``numba.njit(cache=True, nogil=True, error_model="numpy")``, or the identity with
    #: ``ECLIMB_NO_JIT``: for loops and integrators over the kernels (nogil: compiled
    #: flights and builds run in threads side by side).
    jit = _numba.njit(cache=True, nogil=True, error_model="numpy")
    #: The decorator of the kernels, compiled with two more options:
    # * error_model="numpy": x/0 gives inf or NaN as numpy arithmetic does, instead of
    #   raising (and the division checks go away);
    # * no reference counting (numba's ``_nrt=False``, where this numba has it). These
    #   functions never allocate nor keep an array; with reference counting on, every
    #   call that receives a VehicleModel increments and decrements the counts of its
    #   ~36 arrays atomically, which made a right-hand side cost ~2.5 µs instead of ~0.3.
    #   The same holds for every function a flight step calls with the Guide or the
    #   VehicleModel (the guidance, the laws, the RK4 step, the α solve): they are
    #   kernels too, and only the functions that allocate (fly_segment, fly_arc, the
    #   array loops) keep reference counting. As @jit, the atomic counts were a third of
    #   an ssto flight's time (perf: lock incq/decq in NRT_incref/NRT_decref).
    _KERNEL_OPTIONS = {"cache": True, "error_model": "numpy"}
    try:
        from numba.core.cpu import CPUTargetOptions as _TargetOptions

        if hasattr(_TargetOptions, "_nrt"):
            _KERNEL_OPTIONS["_nrt"] = False
    except ImportError:  # pragma: no cover - numba's layout changed; keep reference counting
        pass
    kernel = _numba.njit(**_KERNEL_OPTIONS)
    #: A kernel that numba inlines into each caller (``inline="always"``): for a small
    #: helper that takes a Guide on the guidance's hottest path, which LLVM would call
    #: with the NamedTuple copied rather than inline (guide_at took 0.45 µs instead of
    #: 0.28 with its node test so called).
    inline_kernel = _numba.njit(inline="always", **_KERNEL_OPTIONS)
else:
    def jit(func):
        """Identity decorator: compilation is disabled by ``ECLIMB_NO_JIT``."""
        return func

    kernel = jit
    inline_kernel = jit


def flat_inputs(*values) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast array-likes together and flatten them for a compiled loop.

    Returns
    -------
    shape : tuple of int
        The broadcast shape (reshape the loop's outputs to it).
    flat : list of ndarray
        Each input as a contiguous 1-D float64 array of ``prod(shape)`` elements.
    """
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in values))
    shape = arrays[0].shape
    return shape, [np.ascontiguousarray(a).ravel() for a in arrays]
