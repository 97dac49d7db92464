#!/usr/bin/python3
"""`regbench solve --window` on drifting and stepping data that regbench did not simulate.

A simulator of its own (numpy only; the geometry and the polar measurement model written from
docs/conventions.md §2-§4, not from the project's generator): three 2-D radars on a flat ENU
plane, straight constant-velocity targets, Gaussian noise, missed detections, asynchronous scans.
It writes SENSORS.json + PLOTS.csv for the cases of CASES (below), by east's azimuth bias:

  constant    every bias constant;
  step        east's azimuth steps at a known time (on a window boundary in even seeds, inside a
              window in odd ones): a strong step, whose tests have power 1, and a smaller one,
              whose power is below 1;
  drift       east's azimuth follows a random walk of DRIFT_RATE deg/sqrt(s).

Each dataset is solved by `regbench solve --method ml-track --window W` (the whole span and every
window) and checked against its own truth:

  - every window's estimate of every component within z sigma of the band its true b(t) spans over
    the sensor's plots in that window (a point for a constant component); the whole span's
    estimate of constant biases within z sigma of the truth;
  - constant: the fused estimate within z sigma_d of the whole-span one, sigma_d^2 =
    sigma_fused^2 - sigma_whole^2 (docs/models.md §10), and sigma_fused >= sigma_whole; each test's
    false alarms over the seeds within the 99.9 % upper bound of Binomial(seeds, alpha);
  - step and drift: each test's power bounded from below from the truth and the windows' stated
    sigma (below); each test's detections over the seeds at least the 0.1 % quantile of
    Binomial(seeds, the least bound) (every seed, where the bound is 1); the strong step located
    in every seed: its interval (step_within_s) holds the true step time, and on a boundary the
    split is there and the step's estimate within z sigma of its true size;
  - the tests' maths: the consistency p-value and the change point's threshold recomputed here
    from the chi-square distribution (closed forms for even degrees of freedom);
  - `mpirun -n 2 regbench-mpi solve --window` equal, byte for byte but for the timing fields, to
    the one-process RESULT.json (when MPIEXEC is given).

z is the two-sided normal quantile at 0.001 over the number of comparisons of that kind
(Bonferroni), so that a correct program fails a check with probability below about 0.001.

Power from below. For a window's information J_w = C_w^-1 and any vector x, x' J_w x >= x_i^2 /
C_w,ii (Cauchy-Schwarz). The chi-square test's noncentrality min_b sum_w (m_w - b)' J_w (m_w - b)
(m_w the window's true bias, taken as the plot mean of b(t) in the window) is therefore at least
the weighted spread of the one moving component, sum_w (m_w,i - mbar)^2 / sigma_w,i^2. For the
change point at the true split, Delta = s e_i and the fused side's variance of component i is at
most (sum_w 1 / sigma_w,i^2)^-1 (the fusion is the best linear unbiased combination, better than
fusing component i alone), so lambda >= s^2 / (V_L + V_R). The power then follows from the
noncentral chi-square with that lambda.

usage: independent_drift.py BIN_DIR [MPIEXEC]
"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from statistics import NormalDist

import numpy as np

WINDOW_S = 250.0
SPAN_S = 2000.0
ALPHA = 0.05
STEP_TIMES_S = (1000.0, 1130.0)  # on the boundary of windows 3|4; inside window 4
DRIFT_RATE = 2e-3  # deg per sqrt(s)
FAMILY_LEVEL = 1e-3


class Case:
    """One kind of data: its name, its number of seeds, east's azimuth step (deg) or walk, and
    whether a detected step must be located (a step strong enough that the split at it beats every
    other by far; a weaker one's location is reported, not promised)."""

    def __init__(self, name, seeds, step_deg=0.0, drift=False, located=False):
        self.name, self.seeds, self.step_deg, self.drift, self.located = name, seeds, step_deg, drift, located

    def moves(self):
        return self.step_deg != 0.0 or self.drift


# A strong step (power 1 to double precision), a weaker one (power below 1: its detections are
# checked against the binomial of their lower bound) and a walk.
CASES = [Case("constant", 40), Case("step", 4, step_deg=0.06, located=True), Case("small step", 16, step_deg=0.025),
         Case("drift", 4, drift=True)]

# The radars: site (east, north) in metres, noise, scan period, constant biases (measured = true +
# bias, docs/conventions.md §4). East's azimuth is the component that moves.
RADARS = [
    {"id": "north", "site": (0.0, 0.0), "sigma_r": 40.0, "sigma_az": 0.05, "period": 4.0,
     "range_m": 180.0, "azimuth_deg": 0.35},
    {"id": "east", "site": (110e3, 20e3), "sigma_r": 60.0, "sigma_az": 0.08, "period": 5.0,
     "range_m": -240.0, "azimuth_deg": -0.45},
    {"id": "south", "site": (50e3, -90e3), "sigma_r": 50.0, "sigma_az": 0.06, "period": 6.0,
     "range_m": 90.0, "azimuth_deg": 0.2},
]
MOVING = ("east", "azimuth_deg")
COMPONENTS = ("range_m", "azimuth_deg")
TARGETS = 6
DETECTION = 0.9


# --- The simulator -------------------------------------------------------------------------------

def polar(site, x, y):
    """Slant range and azimuth (clockwise from north, degrees in [0, 360)) of (x, y) from site."""
    dx, dy = x - site[0], y - site[1]
    return np.hypot(dx, dy), np.degrees(np.arctan2(dx, dy)) % 360.0


def simulate(case, seed, step_time):
    """The plots and, per radar and component, b(t) at each plot: (rows, truth)."""
    rng = np.random.default_rng([seed, CASES.index(case)])
    centre = rng.uniform([20e3, -60e3], [90e3, 40e3], size=(TARGETS, 2))
    heading = rng.uniform(0.0, 2.0 * math.pi, TARGETS)
    speed = rng.uniform(80.0, 140.0, TARGETS)
    velocity = np.stack([speed * np.sin(heading), speed * np.cos(heading)], axis=1)
    rows, truth = [], {}
    for radar in RADARS:
        period = radar["period"]
        scans = rng.uniform(0.0, period) + period * np.arange(int(SPAN_S / period) + 1)
        scans = scans[scans < SPAN_S]
        moving = {c: np.full(len(scans), radar[c]) for c in COMPONENTS}
        if radar["id"] == MOVING[0]:
            moving[MOVING[1]] += case.step_deg * (scans >= step_time)
        if radar["id"] == MOVING[0] and case.drift:
            walk = rng.normal(0.0, DRIFT_RATE * np.sqrt(np.diff(scans, prepend=scans[0])))
            moving[MOVING[1]] += np.cumsum(walk)  # w(first scan) = 0
        times, bias = [], {c: [] for c in COMPONENTS}
        for target in range(TARGETS):
            seen = rng.uniform(size=len(scans)) < DETECTION
            t = scans[seen]
            pos = centre[target] + np.outer(t - SPAN_S / 2.0, velocity[target])
            rho, az = polar(radar["site"], pos[:, 0], pos[:, 1])
            b_r, b_az = moving["range_m"][seen], moving["azimuth_deg"][seen]
            r = rho + b_r + radar["sigma_r"] * rng.standard_normal(len(t))
            a = (az + b_az + radar["sigma_az"] * rng.standard_normal(len(t))) % 360.0
            rows += [(radar["id"], target, ti, ri, ai) for ti, ri, ai in zip(t, r, a)]
            times.append(t)
            bias["range_m"].append(b_r)
            bias["azimuth_deg"].append(b_az)
        truth[radar["id"]] = {"time_s": np.concatenate(times),
                              **{c: np.concatenate(bias[c]) for c in COMPONENTS}}
    return rows, truth


def write(directory, rows):
    sensors = {"dimension": 2, "frame": "enu", "sensors": [
        {"id": r["id"], "site": [r["site"][0], r["site"][1], 0.0],
         "sigma": {"range_m": r["sigma_r"], "azimuth_deg": r["sigma_az"]}} for r in RADARS]}
    with open(os.path.join(directory, "SENSORS.json"), "w") as f:
        json.dump(sensors, f)
    with open(os.path.join(directory, "PLOTS.csv"), "w") as f:
        f.write("sensor,target,time_s,range_m,azimuth_deg\n")
        for s, tg, t, r, a in rows:
            f.write(f"{s},{tg},{t!r},{r!r},{a!r}\n")


# --- Distributions -------------------------------------------------------------------------------

def chi2_sf_even(x, dof):
    """P(chi2_dof > x) for even dof: exp(-x/2) sum_{i < dof/2} (x/2)^i / i!."""
    assert dof % 2 == 0 and dof > 0
    if x <= 0:
        return 1.0
    h = x / 2.0
    logs = [i * math.log(h) - math.lgamma(i + 1) - h for i in range(dof // 2)]
    top = max(logs)
    return min(1.0, math.exp(top) * sum(math.exp(v - top) for v in logs))


def chi2_quantile_even(p, dof):
    """The x with P(chi2_dof <= x) = p, by bisection."""
    lo, hi = 0.0, 1.0
    while chi2_sf_even(hi, dof) > 1.0 - p:
        hi *= 2.0
    for _ in range(200):
        mid = (lo + hi) / 2.0
        lo, hi = (mid, hi) if chi2_sf_even(mid, dof) > 1.0 - p else (lo, mid)
    return (lo + hi) / 2.0


def noncentral_sf(x, dof, lam):
    """P(chi2_dof(lam) > x), the Poisson(lam / 2) mixture of central tails. lam is capped at 400:
    the power grows with lam, so the cap gives a lower bound (at 400 it is 1 to double precision
    for the thresholds here)."""
    mu = min(lam, 400.0) / 2.0
    if mu <= 0.0:
        return chi2_sf_even(x, dof)
    weights = (math.exp(j * math.log(mu) - mu - math.lgamma(j + 1)) for j in range(int(mu + 12 * math.sqrt(mu) + 20)))
    return min(1.0, sum(w * chi2_sf_even(x, dof + 2 * j) for j, w in enumerate(weights)))


def binomial_pmf(n, p, k):
    return math.comb(n, k) * p ** k * (1 - p) ** (n - k)


def binomial_upper(n, p, level=FAMILY_LEVEL):
    """The smallest u with P(X > u) <= level, X ~ Binomial(n, p)."""
    tail = 1.0
    for u in range(n + 1):
        tail -= binomial_pmf(n, p, u)
        if tail <= level:
            return u
    return n


def binomial_lower(n, p, level=FAMILY_LEVEL):
    """The largest m with P(X < m) <= level, X ~ Binomial(n, p)."""
    below = 0.0
    for m in range(n + 1):
        if below + binomial_pmf(n, p, m) > level:
            return m
        below += binomial_pmf(n, p, m)
    return n


def z_for(comparisons):
    return NormalDist().inv_cdf(1.0 - FAMILY_LEVEL / (2.0 * comparisons))


# --- Running regbench ----------------------------------------------------------------------------

def solve(bin_dir, directory, out, mpiexec=None):
    command = [os.path.join(bin_dir, "regbench"), "solve"]
    if mpiexec:
        command = [mpiexec, "-n", "2", os.path.join(bin_dir, "regbench-mpi"), "solve"]
    command += ["--sensors", os.path.join(directory, "SENSORS.json"), "--plots", os.path.join(directory, "PLOTS.csv"),
                "--method", "ml-track", "--window", str(WINDOW_S), "--false-alarm", str(ALPHA), "--out", out]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)}: exit {done.returncode}\n{done.stderr}")
    with open(out) as f:
        return f.read()


def value(section, sensor, component):
    return section[sensor][component]


# --- The checks ----------------------------------------------------------------------------------

class Checks:
    def __init__(self):
        self.failures = []

    def expect(self, ok, message):
        if not ok:
            self.failures.append(message)


def band(truth, sensor, component, begin, end):
    t = truth[sensor]["time_s"]
    b = truth[sensor][component][(t >= begin) & (t < end)]
    return (b.min(), b.max(), b.mean()) if len(b) else None


def check_windows(result, truth, z, label, checks):
    """Every window's estimate within z sigma of its band of b(t); returns the windows' estimates
    of the moving component (mean truth, sigma) for the power bounds."""
    moving = []
    for w in result["windowed"]["windows"]:
        checks.expect(w["status"] == "solved", f"{label}: window {w['index']} {w['status']}: {w.get('reason')}")
        if w["status"] != "solved":
            continue
        m = w["methods"][0]
        checks.expect(m["ok"] and "sigma" in m, f"{label}: window {w['index']}: {m['message']}")
        if not m["ok"] or "sigma" not in m:
            continue
        for radar in RADARS:
            for c in COMPONENTS:
                lo, hi, mean = band(truth, radar["id"], c, w["begin_s"], w["end_s"])
                est, sigma = value(m["biases"], radar["id"], c), value(m["sigma"], radar["id"], c)
                checks.expect(lo - z * sigma <= est <= hi + z * sigma,
                              f"{label}: window {w['index']} {radar['id']}.{c} = {est:.6g} outside "
                              f"[{lo:.6g}, {hi:.6g}] +- {z:.2f} x {sigma:.3g}")
                if (radar["id"], c) == MOVING:
                    moving.append((mean, sigma))
    return moving


def check_whole_span(result, z, label, checks, moving_too):
    """The whole span's estimate of each constant component within z sigma of its truth."""
    whole = result["methods"][0]
    for radar in RADARS:
        for c in COMPONENTS:
            if (radar["id"], c) == MOVING and not moving_too:
                continue
            est, sigma = value(whole["biases"], radar["id"], c), value(whole["sigma"], radar["id"], c)
            checks.expect(abs(est - radar[c]) <= z * sigma,
                          f"{label}: whole span {radar['id']}.{c} = {est:.6g}, true {radar[c]}, sigma {sigma:.3g}")


def check_maths(combined, windows_fused, label, checks):
    """The p-value and the threshold against this file's chi-square."""
    p = 2 * len(RADARS)
    cons, cp = combined["consistency"], combined["change_point"]
    checks.expect(cons["dof"] == p * (windows_fused - 1), f"{label}: dof {cons['dof']}")
    mine = chi2_sf_even(cons["chi2"], cons["dof"])
    checks.expect(abs(mine - cons["p_value"]) <= 1e-9 + 1e-6 * mine,
                  f"{label}: p-value {cons['p_value']} against {mine}")
    checks.expect(cons["varying"] == (cons["p_value"] < ALPHA), f"{label}: varying verdict")
    threshold = chi2_quantile_even(1.0 - ALPHA / cp["splits"], p)
    checks.expect(abs(threshold - cp["threshold"]) <= 1e-6 * threshold,
                  f"{label}: change-point threshold {cp['threshold']} against {threshold}")
    checks.expect(cp["detected"] == (cp["statistic"] > cp["threshold"]), f"{label}: detected verdict")


def chi2_power(moving, dof):
    """The chi-square test's power from below (the module's header)."""
    info = np.array([1.0 / s ** 2 for _, s in moving])
    means = np.array([m for m, _ in moving])
    centre = (info * means).sum() / info.sum()
    lam = float((info * (means - centre) ** 2).sum())
    return lam, noncentral_sf(chi2_quantile_even(1.0 - ALPHA, dof), dof, lam)


def step_power(moving, k, splits, step_deg):
    """The change point's power at the true split k from below (the module's header)."""
    p = 2 * len(RADARS)
    var = lambda part: 1.0 / sum(1.0 / s ** 2 for _, s in part)
    lam = step_deg ** 2 / (var(moving[:k]) + var(moving[k:]))
    return lam, noncentral_sf(chi2_quantile_even(1.0 - ALPHA / splits, p), p, lam)


def untimed(text):
    """RESULT.json's text with every "seconds" value blanked (the timings), else as written."""
    return re.sub(r'"seconds": (\{[^{}]*\}|[-+0-9.eE]+|null)', '"seconds": _', text)


class Tolerances:
    """The z of each kind of comparison over every seed of every case (FAMILY_LEVEL, Bonferroni)."""

    def __init__(self):
        p, fused = 2 * len(RADARS), int(SPAN_S / WINDOW_S)
        seeds = sum(c.seeds for c in CASES)
        self.window = z_for(seeds * fused * p)
        self.whole = z_for(seeds * p)
        self.fused = z_for(CASES[0].seeds * p)
        self.step = z_for(sum(c.seeds for c in CASES if c.step_deg))


def check_constant(result, combined, z, label, checks):
    """The fused estimate against the whole span's (docs/models.md §10)."""
    whole = result["methods"][0]
    for radar in RADARS:
        for c in COMPONENTS:
            sf, sw = value(combined["sigma"], radar["id"], c), value(whole["sigma"], radar["id"], c)
            bf, bw = value(combined["biases"], radar["id"], c), value(whole["biases"], radar["id"], c)
            sd = math.sqrt(abs(sf * sf - sw * sw))
            checks.expect(abs(bf - bw) <= z.fused * sd, f"{label}: fused {radar['id']}.{c} {bf:.6g} against the "
                                                        f"whole span's {bw:.6g}, sigma of the difference {sd:.3g}")
            checks.expect(sf >= sw * (1 - 1e-6), f"{label}: fused sigma {sf} below the whole span's {sw}")


def check_step(case, step_time, cp, moving, z, label, checks):
    """A detected step located, where the case promises it. Returns the change point's power bound."""
    _, power = step_power(moving, int(step_time // WINDOW_S), cp["splits"], case.step_deg)
    if not cp["detected"] or not case.located:
        return power
    lo, hi = cp["step_within_s"]
    checks.expect(lo <= step_time <= hi, f"{label}: step located in [{lo}, {hi}]")
    if step_time % WINDOW_S == 0:
        checks.expect(cp["split_time_s"] == step_time, f"{label}: split at {cp['split_time_s']}")
        est, sig = value(cp["step"], *MOVING), value(cp["step_sigma"], *MOVING)
        checks.expect(abs(est - case.step_deg) <= z.step * sig,
                      f"{label}: step {est:.5g} against {case.step_deg}, sigma {sig:.3g}")
    return power


def run_case(case, bin_dir, mpiexec, work, z, checks):
    """Every seed of one case: the per-seed checks; returns (report lines, the tests' verdicts,
    each test's power bounds, located)."""
    lines, verdicts, powers, located = [], [], {"chi2": [], "change_point": []}, 0
    for seed in range(case.seeds):
        step_time = STEP_TIMES_S[seed % 2]
        label = f"{case.name} seed {seed}" + (f" (step at {step_time:g} s)" if case.step_deg else "")
        directory = os.path.join(work, f"{CASES.index(case)}-{seed}")
        os.mkdir(directory)
        rows, truth = simulate(case, seed, step_time)
        write(directory, rows)
        text = solve(bin_dir, directory, os.path.join(directory, "RESULT.json"))
        result = json.loads(text)
        combined = result["windowed"]["combined"][0]
        if "consistency" not in combined:
            checks.expect(False, f"{label}: no combined estimate: {combined.get('note')}")
            continue
        moving = check_windows(result, truth, z.window, label, checks)
        check_whole_span(result, z.whole, label, checks, not case.moves())
        check_maths(combined, int(SPAN_S / WINDOW_S), label, checks)
        cons, cp = combined["consistency"], combined["change_point"]
        verdicts.append((cons["varying"], cp["detected"]))
        line = f"{label}: chi2 {cons['chi2']:.1f} on {cons['dof']} (varying {cons['varying']}), change point " \
               f"{cp['statistic']:.1f} against {cp['threshold']:.1f} (detected {cp['detected']})"
        if not case.moves():
            check_constant(result, combined, z, label, checks)
            lines.append(line)
            continue
        _, power = chi2_power(moving, cons["dof"])
        powers["chi2"].append(power)
        line += f"; chi2 power >= {power:.4f}"
        if case.step_deg:
            powers["change_point"].append(check_step(case, step_time, cp, moving, z, label, checks))
            located += cp["detected"] and cp["step_within_s"][0] <= step_time <= cp["step_within_s"][1]
            line += f", change-point power >= {powers['change_point'][-1]:.4f}, step within {cp['step_within_s']}"
        if mpiexec and seed == 0 and case.step_deg:
            mpi = solve(bin_dir, directory, os.path.join(directory, "MPI.json"), mpiexec)
            checks.expect(untimed(mpi) == untimed(text), f"{label}: mpirun -n 2 regbench-mpi solve differs from one process")
            line += "; mpirun -n 2 equal to one process"
        lines.append(line)
    return lines, verdicts, powers, located


def main():
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    bin_dir, mpiexec = sys.argv[1], (sys.argv[2] if len(sys.argv) == 3 else None)
    checks, z, summary = Checks(), Tolerances(), []
    with tempfile.TemporaryDirectory() as work:
        for case in CASES:
            lines, verdicts, powers, located = run_case(case, bin_dir, mpiexec, work, z, checks)
            print("\n".join(lines))
            n = len(verdicts)
            chi2, cp = sum(v[0] for v in verdicts), sum(v[1] for v in verdicts)
            if not case.moves():
                bound = binomial_upper(n, ALPHA)
                for test, count in (("chi2 test", chi2), ("change point", cp)):
                    checks.expect(count <= bound, f"{case.name}: {test} flagged {count} of {n} seeds, above {bound} "
                                                  f"(99.9 % of Binomial({n}, {ALPHA}))")
                summary.append(f"{case.name}: {n} seeds at alpha {ALPHA}: chi2 test flagged {chi2}, change point {cp} "
                               f"(each at most {bound}: Binomial({n}, {ALPHA}) at 99.9 %)")
            else:
                # Each seed's verdict is a Bernoulli of at least its bound: the count at least
                # Binomial(n, the least bound)'s 0.1 % quantile.
                said = []
                for test, count in (("chi2", chi2), ("change_point", cp)):
                    if not powers[test]:
                        said.append(f"{test} flagged {count}")
                        continue
                    least, power = binomial_lower(n, min(powers[test])), min(powers[test])
                    checks.expect(count >= least, f"{case.name}: {test} flagged {count} of {n}, below {least} "
                                                  f"(0.1 % of Binomial({n}, {power:.3f}))")
                    said.append(f"{test} flagged {count} (at least {least}: power >= {power:.3f})")
                where = f", located {located}" if case.step_deg else ""
                summary.append(f"{case.name}: {n} seeds: " + ", ".join(said) + where)
    print("\n".join(summary))
    if checks.failures:
        print("FAILED:\n  " + "\n  ".join(checks.failures))
        return 1
    print(f"independent drift data: every check passed (z: windows {z.window:.2f}, whole span {z.whole:.2f}, "
          f"fused {z.fused:.2f}, step {z.step:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
