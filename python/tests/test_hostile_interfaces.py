"""Limits and checks of the Python API that the CLI has too: the same library code refuses the
same input, with a regbench.InputError naming the argument, before any work starts."""
import time

import pytest

import regbench

# The CLI's --threads limit (regbench::kMaxThreads).
MAX_THREADS = 4096


@pytest.mark.parametrize("threads", [0, MAX_THREADS + 1, 10**6])
def test_solve_refuses_a_thread_count_beyond_the_limit(threads):
    sensors, plots, _ = regbench.simulate("crossing")
    start = time.monotonic()
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["paper-ga"], threads=threads)
    assert e.value.field == "threads"
    assert str(MAX_THREADS) in e.value.message
    assert time.monotonic() - start < 5, "refused before any thread was started"


@pytest.mark.parametrize("threads", [0, MAX_THREADS + 1])
def test_run_refuses_a_thread_count_beyond_the_limit(threads):
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, threads=threads, methods=["gls"])
    assert e.value.field == "threads"


