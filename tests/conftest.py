"""Test session set-up.

drivedyn's matrices are small (about 100–400 square): a multi-threaded BLAS spends more time
synchronising than computing on them, and on a loaded 2-core machine it is 10–50× slower.  The
suite therefore runs BLAS single-threaded, as the command line does.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# the tests' sweeps are small: start the workers they ask for even where solving the rest here
# would be quicker (backends.solve_here_first), so that the workers' path is what they test
os.environ.setdefault("DRIVEDYN_MIN_PARALLEL_SECONDS", "0")


def pytest_configure(config):
    # numpy may already be loaded (by a plugin) before the variables above took effect
    from threadpoolctl import threadpool_limits

    config._drivedyn_blas_limit = threadpool_limits(limits=1, user_api="blas")
