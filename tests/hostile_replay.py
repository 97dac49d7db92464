#!/usr/bin/python3
"""Replays the findings of the hostile probe (issue "Hostile probe of every interface") through the
installed front ends, as a user would meet them: the `regbench` binary, and the Python module when
PYTHONPATH finds it. Each finding is given the input the probe described and must now have the
outcome the issue asks for: a clear error (exit status 2, the file or option and the field named,
nothing left behind) or a right answer.

    hostile_replay.py BIN_DIR [--list]

Prints one line per finding (PASS, FAIL, or COVERED: replayed by the named unit test instead, when
the input needs bytes crafted below the CLI: mutated ASTERIX items, an interrupted journal). Exit
status 1 when any replayed finding fails. Runs in about a minute of CPU (ctest Hostile.Replay).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BIN = None
WORK = None
RESULTS = []


def cli(*args, timeout=120, cwd=None):
    """(exit status, standard error) of `regbench ARGS`."""
    p = subprocess.run([os.path.join(BIN, "regbench"), *map(str, args)], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, timeout=timeout, text=True, errors="replace", cwd=cwd or WORK)
    return p.returncode, p.stderr


def path(*parts):
    return os.path.join(WORK, *parts)


def write(name, text):
    with open(path(name), "w") as f:
        f.write(text)
    return path(name)


def write_json(name, value):
    return write(name, json.dumps(value, indent=1))


def read_json(name):
    with open(path(name)) as f:
        return json.load(f)


def refused(status, err, *words, absent=()):
    """(ok, detail) for an expected input error: status 2, each word in the message, no output."""
    missing = [w for w in words if w not in err]
    left = [a for a in absent if os.path.exists(a)]
    ok = status == 2 and not missing and not left
    detail = "" if ok else f"status {status}, missing {missing}, left behind {left}: {err.strip()[:300]}"
    return ok, detail


def finding(number, title, covered_by=None):
    """Registers a replay (a function returning (ok, detail)) or, with covered_by, a finding whose
    input is below the CLI and is replayed by that unit test."""
    def register(f):
        RESULTS.append((number, title, f, covered_by))
        return f
    if covered_by:
        RESULTS.append((number, title, None, covered_by))
        return None
    return register


# ---- the inputs ---------------------------------------------------------------------------------

def crossing():
    """SENSORS.json and PLOTS.csv of `regbench simulate crossing` (two radars, one target)."""
    status, err = cli("simulate", "crossing", "--out", path("data"))
    assert status == 0, err
    return path("data", "SENSORS.json"), path("data", "PLOTS.csv")


def edited(sensors, name, edit):
    """A copy of the SENSORS.json `sensors`, changed by edit(its sensor list), written as `name`."""
    s = json.load(open(sensors))
    edit(s["sensors"])
    return write_json(name, s)


def solve(sensors, plots, *rest, out="RESULT.json"):
    return cli("solve", "--sensors", sensors, "--plots", plots, "--threads", 1, "--out", path(out), *rest)


def preset(name):
    for root, _, files in os.walk(os.path.join(SOURCE, "scenarios")):
        if name + ".json" in files and "presets" in root:
            with open(os.path.join(root, name + ".json")) as f:
                return json.load(f)
    raise FileNotFoundError(name)


def python_module():
    try:
        import regbench  # noqa: F401  (PYTHONPATH=build/python)
        return regbench
    except ImportError:
        return None


# ---- 1: Python threads ----------------------------------------------------------------------------

@finding("1", "Python threads=10**6 starts threads until the thread table is full")
def _():
    rb = python_module()
    if rb is None:
        return None, "the Python module is not on PYTHONPATH"
    sensors, plots, _ = rb.simulate("crossing")
    start = time.monotonic()
    for threads in (10**6, 5000):
        try:
            rb.solve(sensors, plots, methods=["paper-ga"], threads=threads)
            return False, f"threads={threads} accepted"
        except rb.InputError as e:
            if e.field != "threads":
                return False, str(e)
    return time.monotonic() - start < 10, "refused before any thread"


# ---- 2: values that defeat every evaluation ---------------------------------------------------

@finding("2", "ground_speed_mps / heading_deg / flight_level of 1e308 reported as success")
def _():
    sensors, plots = crossing()
    with open(plots) as f:
        lines = f.read().splitlines()
    for column, cells in (("ground_speed_mps", ",,1e308,0"), ("heading_deg", ",,200,1e308"),
                          ("flight_level", ",1e308,,")):
        text = lines[0] + ",flight_level,ground_speed_mps,heading_deg\n" + lines[1] + cells + "\n"
        text += "".join(l + ",,,\n" for l in lines[2:])
        bad = write("kin.csv", text)
        ok, detail = refused(*solve(sensors, bad, "--method", "pagmo-cmaes", "--alignment", "short-track"),
                             "kin.csv:2", column, absent=[path("RESULT.json")])
        if not ok:
            return ok, column + ": " + detail
    return True, ""


# ---- 3: termination and the order of --method ------------------------------------------------

@finding("3", "termination of askf depends on the methods run before it")
def _():
    sensors, plots = crossing()
    clocks = edited(sensors, "clocks.json", lambda ss: [x.update(estimate=["range", "azimuth", "time"]) for x in ss])
    alone = solve(clocks, plots, "--method", "askf", out="alone.json")
    after = solve(clocks, plots, "--method", "gls", "--method", "askf", out="after.json")
    if alone[0] not in (0, 1) or after[0] not in (0, 1):
        return False, alone[1] + after[1]
    a = [m for m in read_json("alone.json")["methods"] if m["method"] == "askf"][0]
    b = [m for m in read_json("after.json")["methods"] if m["method"] == "askf"][0]
    return a["termination"] == b["termination"], f"alone {a['termination']}, after gls {b['termination']}"


# ---- 4: resume ------------------------------------------------------------------------------------

finding("4", "run --resume counts a job with trace rows only as done",
        covered_by="HostileInterfaces.ResumeRerunsAJobWithTraceRowsOnly (an interrupted journal)")


# ---- 5: import writes what its reader rejects ---------------------------------------------------

finding("5a", "CAT021 latitude of 100 deg imported as nan,nan,nan",
        covered_by="AsterixImport.AdsbPositionsOutsideTheGlobeAreLeftOut (a crafted CAT021 item)")
finding("5b", "flight level -2,048 imported as a height of -61,816 m",
        covered_by="AsterixImport.ImplausibleFlightLevelsGiveNoHeight (a crafted CAT048 item)")
finding("5c", "an ADS-B station sharing a radar's SAC/SIC gives a duplicate sensor id",
        covered_by="AsterixImport.AdsbStationSharingARadarsSourceHasItsOwnId (a crafted CAT021 source)")


def recording():
    """An ASTERIX recording of ssr-3d with its SITES.json (simulate --asterix)."""
    if not os.path.exists(path("rec.ast")):
        status, err = cli("simulate", "ssr-3d", "--out", path("sim"), "--asterix", path("rec.ast"))
        assert status == 0, err
    return path("rec.ast"), path("sim", "SITES.json")


@finding("5d", "import --sigma-azimuth-deg 100 writes a SENSORS.json that solve rejects")
def _():
    rec, sites = recording()
    return refused(*cli("import", "asterix", rec, "--sites", sites, "--sigma-azimuth-deg", 100,
                        "--out", path("imp")), "--sigma-azimuth-deg", absent=[path("imp")])


@finding("5e", "a failing PLOTS.csv leaves SENSORS.json behind")
def _():
    rec, sites = recording()
    os.makedirs(path("out", "PLOTS.csv"))  # PLOTS.csv cannot be written
    return refused(*cli("import", "asterix", rec, "--sites", sites, "--out", path("out"), "--force"), "PLOTS.csv",
                   absent=[path("out", "SENSORS.json"), path("out", "IMPORT.json")])


@finding("5f", "SITES.json heights, rotation periods and --geoid-m not range-checked")
def _():
    rec, sites = recording()
    ok, detail = refused(*cli("import", "asterix", rec, "--sites", sites, "--geoid-m", 1e9, "--out", path("imp")),
                         "--geoid-m", absent=[path("imp")])
    if not ok:
        return ok, "--geoid-m: " + detail
    for field, value in (("ground_height_m", 1e9), ("antenna_height_m", -1e6), ("rotation_period_s", -4.0)):
        s = json.load(open(sites))
        s["sites"][0][field] = value
        bad = write_json("bad_sites.json", s)
        status, err = cli("import", "asterix", rec, "--sites", bad, "--out", path("imp"))
        ok, detail = refused(status, err, "bad_sites.json", field, absent=[path("imp")])
        if not ok or "unknown key" in err:
            return False, field + ": " + (detail or err)
    return True, ""


# ---- 6: impossible options ----------------------------------------------------------------------

@finding("6", "population 1, median window 1, ml-track knot_spacing_s 1 / 1e-4 reported as results")
def _():
    sensors, plots = crossing()
    cases = [("nlopt-crs2-lm", {"population": 1}, "nlopt-crs2-lm.population"),
             ("pagmo-de", {"population": 1}, "pagmo-de.population"),
             ("median", {"window": 1}, "median.window"),
             ("ml-track", {"trajectory": "spline", "knot_spacing_s": 1}, "ml-track.knot_spacing_s"),
             ("ml-track", {"knot_spacing_s": 1e-4}, "ml-track.knot_spacing_s")]
    for method, options, field in cases:
        # Beside a method that succeeds, too: the solve is refused, not a row of it.
        ok, detail = refused(*solve(sensors, plots, "--method", "gls", "--method", method, "--options",
                                    method + "=" + json.dumps(options)), field, absent=[path("RESULT.json")])
        if not ok:
            return ok, f"{method} {options}: {detail}"
    return True, ""


# ---- 7: unbounded work before any check ---------------------------------------------------------

@finding("7a", "1,000 sensors without plots make solve run for minutes")
def _():
    sensors, plots = crossing()
    many = edited(sensors, "many.json", lambda ss: ss.extend(dict(ss[1], id=f"empty{i}") for i in range(1000)))
    start = time.monotonic()
    ok, detail = refused(*solve(many, plots, "--method", "ls-linear"), "many.json", "sensors[2]", "empty0",
                         absent=[path("RESULT.json")])
    return ok and time.monotonic() - start < 30, detail or f"{time.monotonic() - start:.0f} s"


@finding("7b", "import /dev/zero and solve --plots /dev/zero read until bad_alloc")
def _():
    sensors, plots = crossing()
    ok, detail = refused(*solve(sensors, "/dev/zero", "--method", "gls"), "/dev/zero", "device",
                         absent=[path("RESULT.json")])
    if not ok:
        return ok, detail
    return refused(*cli("import", "asterix", "/dev/zero", "--sites", sensors, "--out", path("imp")),
                   "/dev/zero", "device", absent=[path("imp")])


@finding("7c", "a 1,000 x 1,000 sweep allocates beyond 3.7 GB before the first trial")
def _():
    spec = preset("crossing")
    values = [1.0 + i * 1e-3 for i in range(1000)]
    spec["sweep"] = {"grid": [{"parameter": "noise_scale", "values": values},
                              {"parameter": "bias_scale", "values": values}]}
    big = write_json("big.json", spec)
    start = time.monotonic()
    ok, detail = refused(*cli("run", big, "--trials", 1, "--no-plots", "--no-progress", "--out", path("big")),
                         "big.json", "sweep", absent=[path("big")])
    return ok and time.monotonic() - start < 30, detail


@finding("7d", "run.trials of 2^32 + 1 silently becomes 1")
def _():
    spec = preset("crossing")
    spec["run"] = {"trials": 2**32 + 1}
    many = write_json("trials.json", spec)
    return refused(*cli("run", many, "--no-plots", "--no-progress", "--out", path("trials")), "run.trials",
                   absent=[path("trials")])


finding("7e", "Python Ctrl-C waits for a 20,000-trial run to end",
        covered_by="python/tests/test_hostile_interfaces.py::test_ctrl_c_interrupts_a_long_run")


# ---- 8: file safety -----------------------------------------------------------------------------

@finding("8a", "solve --plots p.csv --out p.csv overwrites its own input")
def _():
    sensors, plots = crossing()
    before = open(plots).read()
    status, err = cli("solve", "--sensors", sensors, "--plots", plots, "--method", "ls-linear", "--out", plots)
    ok, detail = refused(status, err, "the same file")
    return ok and open(plots).read() == before, detail


@finding("8b", "paper --out <existing run> replaces it without --force")
def _():
    os.makedirs(path("paper"))
    write("paper/trials.csv", "an earlier run\n")
    ok, detail = refused(*cli("paper", "--trials", 1, "--methods", "paper-ga,ls-linear", "--no-plots", "--out", path("paper")),
                         "--force")
    return ok and open(path("paper", "trials.csv")).read() == "an earlier run\n", detail


@finding("8c", "a scenario named ../../victim writes outside runs/")
def _():
    spec = preset("crossing")
    spec["name"] = "../../victim"
    evil = write_json("evil.json", spec)
    inner = path("a", "b")  # the default runs/<name> from here would be a/victim
    os.makedirs(inner)
    return refused(*cli("run", evil, "--trials", 1, "--no-plots", "--no-progress", cwd=inner), "evil.json", "name",
                   absent=[path("a", "victim"), path("a", "b", "runs")])


@finding("8d", "a method label '..' makes the IOH export write into the parent of --ioh")
def _():
    spec = preset("crossing")
    spec["run"] = {"methods": [{"name": "gls", "label": ".."}]}
    evil = write_json("label.json", spec)
    return refused(*cli("run", evil, "--trials", 1, "--no-plots", "--no-progress", "--out", path("label"),
                        "--ioh", path("ioh")), "run.methods[0].label", absent=[path("label"), path("ioh")])


@finding("8e", "--ioh is validated only after every trial ran")
def _():
    os.makedirs(path("ioh_busy"))
    write("ioh_busy/earlier", "x")
    return refused(*cli("run", "crossing", "--methods", "ls-linear", "--trials", 2, "--no-plots", "--no-progress",
                        "--out", path("ioh_run"), "--ioh", path("ioh_busy")), "--ioh", absent=[path("ioh_run")])


@finding("8f", "simulate --asterix FILE overwrites without --force")
def _():
    keep = write("keep.ast", "keep me")
    ok, detail = refused(*cli("simulate", "ssr-3d", "--out", path("sim_keep"), "--asterix", keep), "--asterix",
                         absent=[path("sim_keep", "PLOTS.csv")])
    return ok and open(keep).read() == "keep me", detail


# ---- 9: unclear errors --------------------------------------------------------------------------

@finding("9a", "a directory as an input file: basic_filebuf::underflow, no file name")
def _():
    sensors, plots = crossing()
    return refused(*solve(sensors, WORK, "--method", "gls"), WORK, "is a directory", absent=[path("RESULT.json")])


@finding("9b", "raw nlohmann exceptions: a run.json without scenario, a numeric label")
def _():
    status, err = cli("run", "crossing", "--methods", "ls-linear", "--trials", 1, "--no-plots", "--no-progress",
                      "--out", path("damaged"))
    if status != 0:
        return False, err
    run = read_json("damaged/run.json")
    run.pop("scenario")
    write_json("damaged/run.json", run)
    ok, detail = refused(*cli("merge", path("merged"), path("damaged"), "--no-plots"), "run.json", "scenario",
                         absent=[path("merged")])
    if not ok:
        return ok, "run.json without scenario: " + detail
    spec = preset("crossing")
    spec["run"] = {"methods": [{"name": "gls", "label": 7}]}
    numeric = write_json("numeric.json", spec)
    return refused(*cli("run", numeric, "--trials", 1, "--no-plots", "--no-progress", "--out", path("numeric")),
                   "run.methods[0].label", absent=[path("numeric")])


@finding("9c", "a raw recording whose first block is corrupt is reported at offset 40,098 as CAT231")
def _():
    rec, sites = recording()
    data = bytearray(open(rec, "rb").read())
    data[1], data[2] = 0, 1  # the first block's LEN: 1 byte, shorter than its own header
    bad = path("corrupt.ast")
    open(bad, "wb").write(bytes(data))
    return refused(*cli("import", "asterix", bad, "--sites", sites, "--container", "raw", "--out", path("imp")),
                   "corrupt.ast", "byte offset 0", absent=[path("imp")])


@finding("9d", "clock-offset bounds of +-499 s reported as a PLOTS.csv time_s problem")
def _():
    sensors, plots = crossing()
    def bound_clocks(ss):
        for x in ss:
            x["estimate"] = ["range", "azimuth", "time"]
            x["bounds"]["time"] = [-499, 499]
    bounded = edited(sensors, "bounded.json", bound_clocks)
    return refused(*solve(bounded, plots, "--method", "gls"), "clock-offset bounds", "bounds.time",
                   absent=[path("RESULT.json")])


@finding("9e", "sensor ids with U+0000 accepted, messages cut at the NUL")
def _():
    sensors, plots = crossing()
    nul = edited(sensors, "nul.json", lambda ss: ss[0].update(id="A\u0000B"))
    return refused(*solve(nul, plots, "--method", "gls"), "nul.json", "sensors[0].id", absent=[path("RESULT.json")])


@finding("9f", "a repeated method accepted (Python; the CLI too)")
def _():
    sensors, plots = crossing()
    ok, detail = refused(*solve(sensors, plots, "--method", "gls", "--method", "gls"), "gls",
                         absent=[path("RESULT.json")])
    if not ok:
        return ok, "CLI: " + detail
    rb = python_module()
    if rb is None:
        return True, "CLI only (the Python module is not on PYTHONPATH)"
    s, p, _ = rb.simulate("crossing")
    try:
        rb.solve(s, p, methods=["gls", "gls"])
        return False, "Python accepted gls twice"
    except rb.InputError as e:
        return e.field == "methods", str(e)


@finding("9g", "run --methods '' runs all 23 methods")
def _():
    return refused(*cli("run", "crossing", "--methods", "", "--trials", 1, "--no-plots", "--no-progress",
                        "--out", path("empty_methods")), "--methods", absent=[path("empty_methods")])


@finding("9h", "askf and ekf-bias give the prior sigma for a sensor without plots (null is promised)")
def _():
    sensors, plots = crossing()
    extra = edited(sensors, "extra.json", lambda ss: ss.append(dict(ss[1], id="C")))
    status, err = solve(extra, plots, "--method", "askf", "--method", "ekf-bias")
    if status != 0:
        return False, err
    for m in read_json("RESULT.json")["methods"]:
        sigma = m.get("sigma", {})
        if "C" not in sigma or any(v is not None for v in sigma["C"].values()):
            return False, f"{m['method']}: sigma of C {sigma.get('C')}"
    return True, ""


@finding("9i", "wrong values or field names echoed in messages (a long value echoed whole)")
def _():
    sensors, plots = crossing()
    lines = open(plots).read().splitlines()
    long_id = "X" * 5000
    bad = write("long.csv", "\n".join([lines[0], long_id + lines[1][lines[1].index(","):]] + lines[2:]) + "\n")
    status, err = solve(sensors, bad, "--method", "gls")
    ok, detail = refused(status, err, "long.csv:2", "sensor", "(5000 bytes)", absent=[path("RESULT.json")])
    return ok and long_id not in err, detail or "the value echoed whole"


@finding("s8", "a one-sensor SENSORS.json that import writes is rejected by solve (degenerate, not an error)")
def _():
    sensors, plots = crossing()
    lone = json.load(open(sensors))["sensors"][0]["id"]
    one = edited(sensors, "one.json", lambda ss: ss.__delitem__(slice(1, None)))
    rows = [l for i, l in enumerate(open(plots).read().splitlines()) if i == 0 or l.split(",")[0] == lone]
    one_plots = write("one.csv", "\n".join(rows) + "\n")
    status, err = solve(one, one_plots, "--method", "gls", "--method", "ml-track")
    if status != 1 or not os.path.exists(path("RESULT.json")):
        return False, f"status {status}: {err.strip()[:300]}"
    r = read_json("RESULT.json")
    honest = all(not m["ok"] and m["termination"] == "failed" for m in r["methods"])
    return honest and r["observability"]["rank"] == 0, json.dumps(r["methods"])[:300]


# ---- p13: the fresh probe of the newer interfaces (session 13) -----------------------------------

def small_run(name, *rest):
    """A finished two-method run of the crossing preset (2 trials, no figures) in WORK/name."""
    status, err = cli("run", "crossing", "--methods", "gls,ls-linear", "--trials", 2, "--threads", 1,
                      "--no-plots", "--no-progress", "--out", path(name), *rest)
    assert status == 0, err
    return path(name)


def altered_trials(src, name, edit):
    """A copy of run directory src as WORK/name, its trials.csv rows changed by edit(rows)."""
    shutil.copytree(src, path(name))
    with open(path(name, "trials.csv")) as f:
        lines = f.read().splitlines(keepends=True)
    with open(path(name, "trials.csv"), "w") as f:
        f.writelines(edit(lines))
    return path(name)


@finding("p13a", "merge keeps the first directory's copy of a trial two directories disagree on")
def _():
    a = small_run("a")
    header = open(os.path.join(a, "trials.csv")).readline().rstrip("\n").split(",")
    est = next(i for i, c in enumerate(header) if c.startswith("est_"))

    def change(lines):
        cells = lines[1].split(",")
        cells[est] = "12.5"
        return [lines[0], ",".join(cells)] + lines[2:]
    b = altered_trials(a, "b", change)
    for order in ((a, b), (b, a)):
        status, err = cli("merge", path("m"), *order, "--no-plots")
        ok, detail = refused(status, err, "trials.csv:2", f"field '{header[est]}'", "other results for the same trial",
                             absent=[path("m", "trials.csv")])
        if not ok:
            return ok, detail
    return True, ""


@finding("p13b", "a finished trials.csv with a method's row twice: the trial dropped with a warning, exit 0")
def _():
    a = small_run("a")
    b = altered_trials(a, "b", lambda lines: lines + [lines[1]])
    status, err = cli("merge", path("m"), b, "--no-plots")
    ok, detail = refused(status, err, "trials.csv:2", "field 'method'", "2 rows of method",
                         absent=[path("m", "trials.csv")])
    if not ok:
        return ok, detail
    return refused(*cli("compare", b), "trials.csv:", "twice for seed")


@finding("p13c", "compare DIR DIR (one directory twice) compares each method with itself")
def _():
    a = small_run("a")
    for second in (a, a + "/."):
        ok, detail = refused(*cli("compare", a, second), "the same directory as", "give each run directory once")
        if not ok:
            return ok, detail
    return refused(*cli("compare", a, "--reference", ""), "--reference", "empty")


def ssr3d_recording():
    """ESTIMATE.json's content of `simulate ssr-3d --asterix` (WORK/sim.ast, WORK/sim/SITES.json)."""
    status, err = cli("simulate", "ssr-3d", "--out", path("sim"), "--asterix", path("sim.ast"))
    assert status == 0, err
    return read_json(os.path.join("sim", "ESTIMATE.json"))


@finding("p13d", "ESTIMATE.json naming a sensor twice: the later entry silently wins")
def _():
    e = ssr3d_recording()
    first = e["sensors"][0]
    e["sensors"].append({"id": first["id"], "estimate": ["range"]})
    bad = write_json("ESTIMATE.json", e)
    status, err = cli("import", "asterix", path("sim.ast"), "--sites", path("sim", "SITES.json"),
                      "--estimate-file", bad, "--out", path("imp"))
    return refused(status, err, "ESTIMATE.json:", f"sensors[{len(e['sensors']) - 1}].id", "listed twice",
                   absent=[path("imp", "SENSORS.json")])


@finding("p13h", "--estimate A=range --estimate A=azimuth: the later option silently replaces the first")
def _():
    first = ssr3d_recording()["sensors"][0]["id"]
    status, err = cli("import", "asterix", path("sim.ast"), "--sites", path("sim", "SITES.json"), "--out", path("imp"),
                      "--estimate", f"{first}=range", "--estimate", f"{first}=azimuth")
    return refused(status, err, "--estimate", f"sensor '{first}' given twice", absent=[path("imp", "SENSORS.json")])


@finding("p13i", "ESTIMATE.json bounds for a component not estimated, or left fixed by --estimate: accepted silently")
def _():
    e = ssr3d_recording()
    first = e["sensors"][0]
    import_args = ["import", "asterix", path("sim.ast"), "--sites", path("sim", "SITES.json"), "--out", path("imp")]
    e["sensors"] = [{"id": first["id"], "estimate": ["range", "azimuth"], "bounds": {"time": [-2, 2]}}]
    status, err = cli(*import_args, "--estimate-file", write_json("ESTIMATE.json", e))
    ok, detail = refused(status, err, "ESTIMATE.json:", "sensors[0].bounds.time", "does not estimate",
                         absent=[path("imp", "SENSORS.json")])
    if not ok:
        return ok, detail
    e["sensors"] = [{"id": first["id"], "bounds": {"range": [-300, 300]}}]
    status, err = cli(*import_args, "--estimate-file", write_json("ESTIMATE.json", e),
                      "--estimate", f"{first['id']}=azimuth")
    return refused(status, err, "--estimate", "sensors[0].bounds.range' bounds it", absent=[path("imp", "SENSORS.json")])


@finding("p13j", "nothing estimated: gls 'converged', the model check blames the trajectories or sigma")
def _():
    sensors, plots = crossing()
    fixed = edited(sensors, "FIXED.json", lambda ss: [s.update(estimate=[]) for s in ss])
    status, err = solve(fixed, plots, "--method", "gls")
    words = ["no bias component is estimated", "RESULT.json nothing_estimated", "held at zero"]
    if status != 1 or any(w not in err for w in words):
        return False, f"CLI: status {status}, stderr {err.strip()[:400]}"
    r = read_json("RESULT.json")
    if "nothing_estimated" not in r or r["methods"][0]["termination"] != "failed":
        return False, "RESULT.json: " + json.dumps(r["methods"])[:300]
    if not all("held at zero" in w for w in r["model_check"]["warnings"]) or not r["model_check"]["warnings"]:
        return False, "model_check: " + json.dumps(r["model_check"]["warnings"])
    rb = python_module()
    if rb is None:
        return True, "CLI only (the Python module is not on PYTHONPATH)"
    s, p, _ = rb.simulate("crossing")
    for sensor in s["sensors"]:
        sensor["estimate"] = []
    r = rb.solve(s, p, methods=["gls"])
    return "nothing_estimated" in r and r["methods"][0]["termination"] == "failed", json.dumps(r["methods"])[:300]


@finding("p13k", "compare on runs with no trial in common prints p = 1 (no test was possible)")
def _():
    a = small_run("a")
    b = small_run("b", "--seed", 99)
    status = subprocess.run([os.path.join(BIN, "regbench"), "compare", a, b, "--reference", "gls"],
                            capture_output=True, text=True, cwd=WORK)
    out = status.stdout
    if status.returncode != 0:
        return False, f"status {status.returncode}: {status.stderr[:300]}"
    rows = [line for line in out.splitlines() if line.startswith("| gls@")]  # b's gls: no trial with a's
    ok = "no trial in common" in out and rows and all(line.endswith("| – | no pairs: no test possible |")
                                                      for line in rows)
    return ok, "\n".join(rows)[:600] or out[:600]


@finding("p13l", "a finished trials.csv missing one method's row of a trial: only a 'trials missing' warning")
def _():
    a = small_run("a")
    b = altered_trials(a, "b", lambda lines: [lines[0]] + lines[2:])
    status, err = cli("merge", path("m"), b, "--no-plots")
    ok, detail = refused(status, err, "trials.csv:2", "field 'method'", "no row of method",
                         absent=[path("m", "trials.csv")])
    if not ok:
        return ok, detail
    ok, detail = refused(*cli("compare", b), "trials.csv:2", "no row of method")
    if not ok:
        return ok, "compare: " + detail
    rb = python_module()
    if rb is None:
        return True, "CLI only (the Python module is not on PYTHONPATH)"
    try:
        rb.load(b)
        return False, "load() accepted the damaged trials.csv"
    except rb.InputError as e:
        return "no row of method" in str(e), str(e)


@finding("p13e", "merge.sbatch merges what is there when a shard of the array is missing (exit 0)")
def _():
    for k in (1, 3):
        status, err = cli("run", "crossing", "--methods", "gls", "--trials", 1, "--no-plots", "--no-progress",
                          "--shard", f"{k}/3", "--out", path("array", f"shard-{k}-of-3"))
        assert status == 0, err
    p = subprocess.run(["bash", os.path.join(SOURCE, "scripts", "slurm", "merge.sbatch"), path("array")],
                       env={**os.environ, "REGBENCH": os.path.join(BIN, "regbench")}, capture_output=True,
                       text=True, timeout=120)
    return refused(p.returncode, p.stderr, "missing shard directories", "shard-2-of-3",
                   absent=[path("array", "merged")])


@finding("p13f", "--ioh DIR --force removes DIR whatever it holds: the run itself, or the working directory")
def _():
    os.makedirs(path("box", "keep"))
    write(os.path.join("box", "keep", "notes.txt"), "keep")
    status, err = cli("run", "crossing", "--methods", "gls", "--trials", 1, "--no-plots", "--no-progress",
                      "--out", path("box", "r"), "--ioh", path("box", "r"), "--force")
    ok, detail = refused(status, err, "--ioh", "is or holds the run directory", absent=[path("box", "r")])
    if not ok:
        return ok, detail
    a = small_run("a")
    status, err = cli("merge", "m", a, "--no-plots", "--ioh", ".", "--force", cwd=path("box"))
    ok, detail = refused(status, err, "--ioh", "is or holds the run directory", absent=[path("box", "m")])
    if not ok:
        return ok, detail
    status, err = cli("merge", path("m"), a, "--no-plots", "--ioh", path("box"), "--force")
    ok, detail = refused(status, err, "notes.txt, which is not part of an IOH export")
    return ok and os.path.exists(path("box", "keep", "notes.txt")), detail or "box/keep/notes.txt removed"


@finding("p13g", "simulate --asterix DIR/PLOTS.csv: the recording replaced by PLOTS.csv (exit 0)")
def _():
    for rec in (path("sim", "PLOTS.csv"), path("sim")):
        status, err = cli("simulate", "ssr-3d", "--out", path("sim"), "--asterix", rec)
        ok, detail = refused(status, err, "--asterix", "which this command writes too", absent=[path("sim")])
        if not ok:
            return ok, detail
    return refused(*cli("simulate", "ssr-3d", "--out", path("sim"), "--time-of-day", 5), "--time-of-day",
                   "only with --asterix", absent=[path("sim")])


def main():
    global BIN, WORK, SOURCE
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    BIN = os.path.abspath(sys.argv[1])
    SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    failed = 0
    for number, title, replay, covered_by in RESULTS:
        if "--list" in sys.argv:
            print(f"{number:4} {title}")
            continue
        if covered_by:
            print(f"{number:4} COVERED  {title}  [{covered_by}]")
            continue
        WORK = tempfile.mkdtemp(prefix="regbench_replay_")
        try:
            ok, detail = replay()
        except Exception as e:  # a replay that cannot run is a failure, with its reason
            ok, detail = False, f"{type(e).__name__}: {e}"
        finally:
            shutil.rmtree(WORK, ignore_errors=True)
        word = "SKIP" if ok is None else "PASS" if ok else "FAIL"
        failed += ok is False
        print(f"{number:4} {word:8} {title}" + (f"\n       {detail}" if detail and not ok else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(main())
