"""regbench run --ioh DIR: the IOHprofiler files re-read as IOHanalyzer reads them (the JSON meta
file per function and algorithm, the .dat file whose runs each start with a header line). The
reader's best-so-far (the running minimum of raw_y) must be raw_y itself, the method's own
incumbent's objective, and the third column that incumbent's true error."""
import glob
import json
import math
import os
import re
import shutil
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


METHODS = ["ls-linear", "paper-ga", "pagmo-pso"]  # a linear method, a GA and a swarm


@pytest.fixture(scope="module")
def ioh_export(tmp_path_factory):
    """noise-sweep (several grid points, hence several functions) run and exported: DIR/ioh, DIR/run."""
    tmp = tmp_path_factory.mktemp("ioh")
    subprocess.run([CLI, "run", "noise-sweep", "--trials", "2", "--threads", "2", "--methods",
                    ",".join(METHODS), "--max-evaluations", "10000", "--no-plots", "--out", str(tmp / "run"),
                    "--ioh", str(tmp / "ioh")], check=True, capture_output=True)
    return tmp / "ioh"


def test_ioh_files_are_well_formed_and_hold_the_traces(ioh_export):
    methods, out, ioh = METHODS, ioh_export.parent / "run", ioh_export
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


# ---- the files against IOHanalyzer's documented format --------------------------------------------
# IOHanalyzer (R, not installable here) reads IOHexperimenter's "analyzer" JSON layout as its
# read_index_file__json does: it scans DIR recursively for every non-empty *.info or *.json file and
# takes each as a meta file; from one it reads function_id, function_name, suite, maximization,
# algorithm.name, attributes and experiment_attributes, and per entry of scenarios its dimension,
# path (relative to the meta file) and every run's instance, evals and best.y. Its read_dat splits a
# .dat file into runs at the lines whose first field is not a number and keeps as many columns as
# the shortest header; a line with fewer fields is dropped. The data-format page adds: one
# separator (a single space or a tab) per file, the evaluation counts of a run increasing, the run
# ending at its last evaluation. IOHprofiler's Python reader (IOHinspector) requires the header to
# hold evaluations and raw_y and to begin with the meta file's attributes. check_ioh_layout states
# all of that, so that an export that drifts from the format fails here.

NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def dat_runs(path, attributes):
    """A .dat file's runs as IOHanalyzer's read_dat splits them, with the format's rules checked."""
    runs = []
    with open(path, newline="") as f:
        text = f.read()
    assert text.endswith("\n") and "\r" not in text, f"{path}: lines end in LF, the last one too"
    for n, line in enumerate(text.split("\n")[:-1], 1):
        where = f"{path}:{n}"
        assert "\t" not in line and "  " not in line and line == line.strip(), f"{where}: one space between fields"
        fields = line.split(" ")
        if not NUMBER.match(fields[0]):  # a header: it opens a run
            assert fields == attributes, f"{where}: header {fields}, the meta file says {attributes}"
            runs.append([])
            continue
        assert runs, f"{where}: data before the first header"
        assert len(fields) == len(attributes), f"{where}: {len(fields)} fields, the header has {len(attributes)}"
        assert all(NUMBER.match(x) for x in fields), f"{where}: not every field is a finite number"
        assert re.fullmatch(r"\d+", fields[0]), f"{where}: evaluations is not a count"
        runs[-1].append([int(fields[0])] + [float(x) for x in fields[1:]])
    return runs


def check_ioh_layout(ioh):
    """Every meta file of an IOH export and the data it names, as IOHanalyzer reads them."""
    metas = sorted(os.path.join(d, f) for d, _, files in os.walk(ioh) for f in files
                   if re.search(r"\.(info|json)$", f))
    assert metas, f"{ioh}: no meta file"
    seen_series, seen_data = set(), set()
    for meta_path in metas:
        assert os.path.getsize(meta_path) > 0, f"{meta_path}: empty (IOHanalyzer skips it)"
        assert meta_path.endswith(".json"), f"{meta_path}: the export writes the JSON layout only"
        meta = json.load(open(meta_path))
        for key, kind in (("version", str), ("suite", str), ("function_name", str), ("maximization", bool),
                          ("algorithm", dict), ("attributes", list), ("experiment_attributes", list),
                          ("scenarios", list)):
            assert isinstance(meta.get(key), kind), f"{meta_path}: {key} is not a {kind.__name__}"
        fid = meta.get("function_id")
        assert is_int(fid) and fid >= 1, f"{meta_path}: function_id {fid!r} is not a positive integer"
        assert os.path.basename(meta_path) == f"IOHprofiler_f{fid}_{meta['function_name']}.json", meta_path
        assert meta["maximization"] is False, f"{meta_path}: regbench minimises"
        assert isinstance(meta["algorithm"].get("name"), str) and isinstance(meta["algorithm"].get("info"), str)
        attributes = meta["attributes"]
        assert attributes[:2] == ["evaluations", "raw_y"] and all(isinstance(a, str) for a in attributes)
        for item in meta["experiment_attributes"]:
            assert isinstance(item, dict) and len(item) == 1 and all(isinstance(v, str) for v in item.values()), \
                f"{meta_path}: experiment_attributes holds single string pairs"
        for scenario in meta["scenarios"]:
            dim, rel = scenario.get("dimension"), scenario.get("path")
            assert is_int(dim) and dim >= 1, f"{meta_path}: dimension {dim!r}"
            series = (meta["algorithm"]["name"], fid, dim)
            assert series not in seen_series, f"{meta_path}: a second meta entry for {series}"
            seen_series.add(series)
            assert isinstance(rel, str) and not os.path.isabs(rel) and ".." not in rel.split("/"), rel
            assert rel == f"data_f{fid}_{meta['function_name']}/IOHprofiler_f{fid}_DIM{dim}.dat", rel
            data = os.path.normpath(os.path.join(os.path.dirname(meta_path), rel))
            assert data not in seen_data and os.path.isfile(data), f"{meta_path}: data file {rel}"
            seen_data.add(data)
            runs = dat_runs(data, attributes)
            infos = scenario.get("runs")
            assert isinstance(infos, list) and len(infos) == len(runs) >= 1, \
                f"{data}: {len(runs)} runs, the meta file lists {len(infos or [])}"
            instances = [info.get("instance") for info in infos]
            assert all(is_int(i) and i >= 1 for i in instances) and len(set(instances)) == len(instances), instances
            for info, points in zip(infos, runs):
                where = f"{data}, instance {info['instance']}"
                assert points, f"{where}: a run without a line"
                evals = [p[0] for p in points]
                assert evals[0] >= 1 and all(a < b for a, b in zip(evals, evals[1:])), \
                    f"{where}: evaluation counts not increasing"
                ys = [p[1] for p in points]
                assert all(b <= a for a, b in zip(ys, ys[1:])), f"{where}: raw_y rises (a minimisation's best so far)"
                best = info.get("best")
                assert is_int(info.get("evals")) and info["evals"] == evals[-1], \
                    f"{where}: evals {info.get('evals')!r}, the run ends at {evals[-1]}"
                assert isinstance(best, dict) and is_int(best.get("evals")) and \
                    isinstance(best.get("y"), (int, float)) and not isinstance(best.get("y"), bool), where
                assert best["y"] == ys[-1], f"{where}: best.y {best['y']} is not the run's last raw_y {ys[-1]}"
                assert best["evals"] == evals[ys.index(ys[-1])], f"{where}: best.evals is not where it was reached"
    return len(metas)


def test_the_export_follows_the_ioh_format(ioh_export):
    run = json.loads((ioh_export.parent / "run" / "run.json").read_text())
    # One meta file per (algorithm, function), one dimension each.
    assert check_ioh_layout(str(ioh_export)) == len(METHODS) * len(run["grid_points"])


def drifted(ioh_export, tmp_path, edit):
    """A copy of the export with one file changed by edit(path of a .dat, path of its meta file)."""
    copy = tmp_path / "ioh"
    shutil.copytree(ioh_export, copy)
    meta = sorted(glob.glob(str(copy / "paper-ga" / "IOHprofiler_f1_*.json")))[0]
    dat = glob.glob(str(copy / "paper-ga" / "data_f1_*" / "*.dat"))[0]
    edit(dat, meta)
    return str(copy)


def rewrite(path, change):
    with open(path) as f:
        text = f.read()
    with open(path, "w") as f:
        f.write(change(text))


def edit_meta(key_path, value):
    def edit(_dat, meta):
        j = json.load(open(meta))
        node = j
        for k in key_path[:-1]:
            node = node[k]
        node[key_path[-1]] = value
        json.dump(j, open(meta, "w"))
    return edit


@pytest.mark.parametrize("why, edit", [
    ("a tab separator", lambda dat, _m: rewrite(dat, lambda t: t.replace(" ", "\t", 1))),
    ("a quoted header", lambda dat, _m: rewrite(dat, lambda t: t.replace("evaluations", '"evaluations"'))),
    ("a line short of a field", lambda dat, _m: rewrite(dat, lambda t: re.sub(r"\n(\d+ \S+) \S+\n", r"\n\1\n", t, 1))),
    ("evaluations repeated", lambda dat, _m: rewrite(dat, lambda t: re.sub(r"\n(\d+ [^\n]*\n)", r"\n\1\1", t, 1))),
    ("a run dropped from the data", lambda dat, _m: rewrite(dat, lambda t: t[:t.rindex("evaluations ")])),
    ("function_id a string", edit_meta(["function_id"], "1")),
    ("maximization a string", edit_meta(["maximization"], "F")),
    ("dimension missing", edit_meta(["scenarios", 0, "dimension"], None)),
    ("a run's evals off by one", lambda dat, meta: edit_meta(
        ["scenarios", 0, "runs", 0, "evals"], json.load(open(meta))["scenarios"][0]["runs"][0]["evals"] + 1)(dat, meta)),
    ("an absolute data path", lambda dat, meta: edit_meta(["scenarios", 0, "path"], dat)(dat, meta)),
    ("a stray JSON file", lambda dat, meta: open(os.path.join(os.path.dirname(meta), "notes.json"), "w").write("{}")),
])
def test_the_format_check_refuses_a_drifted_export(ioh_export, tmp_path, why, edit):
    with pytest.raises(AssertionError):
        check_ioh_layout(drifted(ioh_export, tmp_path, edit))
