"""numba's thread pool for the parallel vector step, started with sleeping (not spinning)
idle workers.

numba's OpenMP threading layer (GNU libgomp on Linux, the layer numba picks when TBB is not
installed) keeps its worker threads spinning for a while after every parallel region
(libgomp's default wait policy: about 300,000 spins, several milliseconds here). The vector
env's step is one parallel region per call, and between calls Python runs the resets and
builds the infos: the workers spin all that time, a core busy for nothing, counted in the
process's CPU time and taken from the other work on the machine (a learner, other
environments). ``benchmarks/thread_wait.py`` measures it.

:func:`start_thread_pool` starts numba's pool (if nobody has yet) with
``OMP_WAIT_POLICY=PASSIVE`` set just while libgomp loads (it reads its settings once, when
it is loaded) and then restores the environment, so other OpenMP libraries loaded later
keep their defaults. Nothing is changed when the user has set any of ``OMP_WAIT_POLICY``,
``GOMP_SPINCOUNT`` (their choice wins) or when the pool is already running (it keeps the
policy it started with). Results are bit-identical either way; only idle CPU changes.
"""

from __future__ import annotations

import os

import numba

#: settings of the OpenMP wait policy; any of them set by the user: left alone
WAIT_VARIABLES = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")


def _pool_running() -> bool:
    from numba.np.ufunc import parallel

    return bool(getattr(parallel, "_is_initialized", False))


def start_thread_pool() -> bool:
    """Start numba's thread pool with passive waiting; True if this call set the policy
    (False: the pool was running already, or the user chose a wait policy)."""
    if _pool_running():
        return False
    if any(k in os.environ for k in WAIT_VARIABLES):
        numba.get_num_threads()  # the user's policy
        return False
    os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
    try:
        numba.get_num_threads()  # loads the threading layer and starts the pool
    finally:
        os.environ.pop("OMP_WAIT_POLICY", None)
    return True
