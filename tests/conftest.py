"""Suite-wide set-up: in pytest-xdist workers (`make test` runs two), numba's parallel regions use
one thread by default, so that two workers never put four threads on two cores (numba's
parallel regions slow down badly on an oversubscribed machine). The pool keeps its
NUMBA_NUM_THREADS threads, so a test may still ask for two (`numba.set_num_threads`), as the
thread-independence test does."""
import os


def pytest_configure(config):
    if os.environ.get("PYTEST_XDIST_WORKER"):
        import numba
        numba.set_num_threads(1)
