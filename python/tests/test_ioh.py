"""regbench run --ioh DIR: the IOHprofiler files re-read as IOHanalyzer reads them (the JSON meta
file per function and algorithm, the .dat file whose runs each start with a header line). The
reader's best-so-far (the running minimum of raw_y) must be raw_y itself, the method's own
incumbent's objective, and the third column that incumbent's true error."""
import glob
import json
import math
import os
import subprocess

import pandas as pd
import pytest

CLI = os.environ.get("REGBENCH_TEST_CLI")
pytestmark = pytest.mark.skipif(not CLI, reason="REGBENCH_TEST_CLI not set (ctest sets it)")


def read_dat(path):
    """Runs of a .dat file, as IOHanalyzer splits them: a line starting with a non-number opens
    a run; every other line is 'evaluations raw_y obs_norm_error'."""
    runs = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "evaluations":
                assert parts == ["evaluations", "raw_y", "obs_norm_error"], line
                runs.append([])
                continue
            assert runs, "data before the first header"
            runs[-1].append((int(parts[0]), float(parts[1]), float(parts[2])))
    return runs


def test_ioh_files_are_well_formed_and_hold_the_traces(tmp_path):
    methods = ["ls-linear", "paper-ga", "pagmo-pso"]
    out, ioh = tmp_path / "run", tmp_path / "ioh"
    # noise-sweep: several grid points, hence several functions.
    subprocess.run([CLI, "run", "noise-sweep", "--trials", "2", "--threads", "2", "--methods",
                    ",".join(methods), "--max-evaluations", "10000", "--no-plots", "--out", str(out),
                    "--ioh", str(ioh)], check=True, capture_output=True)
    run = json.loads((out / "run.json").read_text())
    trace = pd.read_csv(out / "trace.csv", float_precision="round_trip")
    grid = len(run["grid_points"])
    assert grid >= 2
    assert sorted(os.listdir(ioh)) == sorted(methods)
    for method in methods:
        metas = sorted(glob.glob(str(ioh / method / "IOHprofiler_f*_*.json")))
        assert len(metas) == grid
        for meta_path in metas:
            meta = json.load(open(meta_path))
            fid = meta["function_id"]
            assert os.path.basename(meta_path) == f"IOHprofiler_f{fid}_{meta['function_name']}.json"
            assert meta["algorithm"]["name"] == method and meta["maximization"] is False
            assert meta["attributes"] == ["evaluations", "raw_y", "obs_norm_error"]
            (scenario,) = meta["scenarios"]
            assert scenario["dimension"] == len(run["parameters"])
            runs = read_dat(os.path.join(os.path.dirname(meta_path), scenario["path"]))
            assert len(runs) == len(scenario["runs"]) == 2
            for info, points in zip(scenario["runs"], runs):
                rows = trace[(trace.grid_point == fid - 1) & (trace.trial == info["instance"] - 1)
                             & (trace.method == method)]
                rows = rows[rows.objective.map(math.isfinite)]
                assert [p[0] for p in points] == list(rows.evaluations)
                ys = [p[1] for p in points]
                best_so_far = [min(ys[: k + 1]) for k in range(len(ys))]
                assert best_so_far == ys  # monotone: the reader credits nothing the method dropped
                # The incumbent's objective, to the export's stated 1e-6 relative tolerance.
                assert ys == pytest.approx(list(rows.objective), rel=1e-6)
                assert [p[2] for p in points] == list(rows.obs_norm_error)
                evals = [p[0] for p in points]
                assert evals == sorted(evals) and evals[-1] == info["evals"]
                assert evals[-1] <= run["max_evaluations"]
                assert info["best"]["y"] == ys[-1]
            assert "wall time per evaluation" in meta["algorithm"]["info"]
