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


def test_kinematic_columns_outside_their_range_are_refused():
    sensors, plots, _ = regbench.simulate("crossing")
    plots = plots.assign(ground_speed_mps=200.0, heading_deg=90.0)
    plots.loc[3, "ground_speed_mps"] = 1e308
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"])
    assert e.value.field == "ground_speed_mps" and e.value.line == 5


@pytest.mark.parametrize("method,options,field", [
    ("pagmo-de", {"population": 1}, "pagmo-de.population"),
    ("nlopt-crs2-lm", {"population": 2}, "nlopt-crs2-lm.population"),
    ("median", {"window": 1}, "median.window"),
    ("ml-track", {"knot_spacing_s": 1e-4}, "ml-track.knot_spacing_s"),
])
def test_an_option_a_method_cannot_honour_is_an_input_error(method, options, field):
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls", method], options={method: options})
    assert e.value.field == field
