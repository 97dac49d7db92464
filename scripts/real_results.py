#!/usr/bin/python3
"""Registration on the real recordings: results/real/.

Called by scripts/real_results.sh after `regbench import asterix`. It

  1. solves the five-radar recording (068test_rrd3) with every registered method that applies,
     on all aircraft (per-radar biases with sigma);
  2. validates on held-out aircraft, k-fold by Mode S address (k = 2 and 5): `regbench solve
     --method ceres-ml` on the training folds, and an independent least-squares fit written here,
     both applied to the held-out fold by an independent model (below); the cross-radar 3-D
     disagreement of held-out aircraft before and after, median and 90th percentile, per radar pair;
  3. writes a bias report in the fields and resolutions of ASTERIX CAT063 (I063/070, /080, /081);
  4. describes the long one-radar recording (068test_bds30): track lengths, gaps, turns and the
     residuals of the cubic-spline interpolation that the spline alignment relies on;
  5. draws a map of radars and aircraft and the disagreement before/after per radar pair.

The independent model uses no regbench code: WGS-84 geodetic <-> ECEF from the ellipsoid's
defining constants, each radar's site from sites.json (ground + antenna height, ellipsoidal, geoid 0
as the import assumes), and the aircraft's height from its Mode C flight level (ISA pressure
altitude = geopotential altitude, converted to geometric height); the point is where the measured
slant range along the measured azimuth reaches that height (straight line, no refraction). Biases
are applied as CAT063 states: rho_corr = (rho - range_bias) / (1 + range_gain),
theta_corr = theta - azimuth_bias, t_corr = t - time_bias. The elevation is not used (the radars
measure none; its bias, if a method estimated one, is ignored).
"""
import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

# One BLAS thread: a threaded least-squares solve is not bit-reproducible.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # scripts/cells.py, beside this file
from cells import number as num  # noqa: E402

# ---- WGS-84 and the standard atmosphere (own formulas) -------------------------------------------
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_B = WGS84_A * (1.0 - WGS84_F)
EP2 = (WGS84_A ** 2 - WGS84_B ** 2) / WGS84_B ** 2
FT = 0.3048
NM = 1852.0
ISA_EARTH_RADIUS = 6356766.0  # the radius of the geopotential-altitude definition (ICAO Doc 7488)


def geodetic_to_ecef(lat_deg, lon_deg, h):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    return np.stack([(n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - WGS84_E2) + h) * np.sin(lat)], axis=-1)


def ecef_to_geodetic(p):
    """Bowring's start and three fixed-point refinements (sub-millimetre at aircraft heights)."""
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    lon = np.arctan2(y, x)
    rho = np.hypot(x, y)
    lat = np.arctan2(z, rho * (1.0 - WGS84_E2))
    for _ in range(4):
        n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
        h = rho / np.cos(lat) - n
        lat = np.arctan2(z, rho * (1.0 - WGS84_E2 * n / (n + h)))
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    h = rho / np.cos(lat) - n
    return np.degrees(lat), np.degrees(lon), h


def enu_axes(lat_deg, lon_deg):
    """Columns east, north, up of the local frame, in ECEF."""
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    e = np.array([-math.sin(lo), math.cos(lo), 0.0])
    n = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    u = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    return np.stack([e, n, u], axis=1)


def mode_c_height(fl):
    """Flight level -> ellipsoidal height: ISA pressure altitude is geopotential altitude below
    20 km; geometric h = R H / (R - H); geoid 0 (as the import and the sites assume)."""
    hp = np.asarray(fl, dtype=float) * 100.0 * FT
    return ISA_EARTH_RADIUS * hp / (ISA_EARTH_RADIUS - hp)


class Site:
    def __init__(self, s):
        self.id = s["id"]
        self.lat, self.lon = s["lat_deg"], s["lon_deg"]
        self.h = s["ground_height_m"] + s.get("antenna_height_m", 0.0)
        self.ecef = geodetic_to_ecef(self.lat, self.lon, self.h)
        self.axes = enu_axes(self.lat, self.lon)
        self.rotation_s = s.get("rotation_period_s")

    def point(self, rho, theta_deg, height):
        """ECEF of slant range rho along azimuth theta reaching ellipsoidal height `height`:
        the spherical-Earth elevation as a start, then secant steps on the exact height."""
        th = np.radians(theta_deg)
        rn = WGS84_A / math.sqrt(1.0 - WGS84_E2 * math.sin(math.radians(self.lat)) ** 2)
        r0, r1 = rn + self.h, rn + height
        s = np.clip((r1 ** 2 - r0 ** 2 - rho ** 2) / (2.0 * rho * r0), -1.0, 1.0)
        el = np.arcsin(s)

        def at(e):
            d = np.stack([np.cos(e) * np.sin(th), np.cos(e) * np.cos(th), np.sin(e)], axis=-1)
            return self.ecef + rho[..., None] * (d @ self.axes.T)

        def miss(e):
            return ecef_to_geodetic(at(e))[2] - height

        for _ in range(3):
            f0 = miss(el)
            de = 1e-6
            slope = (miss(el + de) - f0) / de
            el = el - f0 / np.where(np.abs(slope) > 1e-9, slope, 1e-9)
        return at(el)


# ---- data ------------------------------------------------------------------------------------------
def read_plots(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0].keys()) if rows else []
    return rows, header


class Plots:
    """The radar plots of PLOTS.csv as arrays, with Mode C heights (own or the aircraft's nearest
    in time) and reported velocities."""

    def __init__(self, rows, sites):
        keep = [r for r in rows if r["sensor"] in sites]
        self.sensor = np.array([r["sensor"] for r in keep])
        self.target = np.array([r["target"] for r in keep])
        self.t = np.array([num(r["time_s"]) for r in keep])
        self.rho = np.array([num(r["range_m"]) for r in keep])
        self.az = np.array([num(r["azimuth_deg"]) for r in keep])
        self.fl = np.array([num(r.get("flight_level")) for r in keep])
        self.gs = np.array([num(r.get("ground_speed_mps")) for r in keep])
        self.hdg = np.array([num(r.get("heading_deg")) for r in keep])
        self.height = mode_c_height(self.fl)
        self.height_borrowed = 0
        for tg in np.unique(self.target):
            idx = np.where(self.target == tg)[0]
            own = idx[np.isfinite(self.fl[idx])]
            for i in idx[~np.isfinite(self.fl[idx])]:
                if own.size:
                    j = own[np.argmin(np.abs(self.t[own] - self.t[i]))]
                    if abs(self.t[j] - self.t[i]) <= 10.0:
                        self.height[i] = self.height[j]
                        self.height_borrowed += 1
        self.ok = np.isfinite(self.height)
        self.sites = sites

    def positions(self, biases, idx):
        """ECEF of plots idx with biases {sensor: {range_m, azimuth_deg, range_gain, time_s}}."""
        p = np.zeros((idx.size, 3))
        t = self.t[idx].copy()
        for sid in np.unique(self.sensor[idx]):
            m = self.sensor[idx] == sid
            b = biases.get(sid, {})
            rho = (self.rho[idx][m] - b.get("range_m", 0.0)) / (1.0 + b.get("range_gain", 0.0))
            th = self.az[idx][m] - b.get("azimuth_deg", 0.0)
            p[m] = self.sites[sid].point(rho, th, self.height[idx][m])
            t[m] -= b.get("time_s", 0.0)
        return p, t

    def velocity_ecef(self, i, pos):
        """Reported ground velocity of plot i in ECEF (level flight), or None."""
        if not (np.isfinite(self.gs[i]) and np.isfinite(self.hdg[i])):
            return None
        lat, lon, _ = ecef_to_geodetic(pos)
        h = math.radians(self.hdg[i])
        return enu_axes(float(lat), float(lon)) @ np.array([self.gs[i] * math.sin(h), self.gs[i] * math.cos(h), 0.0])


# ---- cross-radar disagreement --------------------------------------------------------------------------
def pairings(plots, targets):
    """For each aircraft in `targets` and each radar pair (A, B) seeing it: every plot a of A with
    the plots of B that bring B's position to a's time — the two bracketing plots (linear
    interpolation) or the nearest one (carried by its reported velocity, else by B's own two-plot
    slope, within 6 s). Built once at zero bias; positions are recomputed per bias set."""
    out = []  # (target, A, B, a, kind, b1, b2)
    for tg in targets:
        idx = np.where((plots.target == tg) & plots.ok)[0]
        radars = sorted(set(plots.sensor[idx]))
        for ia, A in enumerate(radars):
            for B in radars[ia + 1:]:
                for X, Y in ((A, B), (B, A)):
                    ix = idx[plots.sensor[idx] == X]
                    iy = idx[plots.sensor[idx] == Y]
                    iy = iy[np.argsort(plots.t[iy])]
                    for a in ix:
                        ta = plots.t[a]
                        before, after = iy[plots.t[iy] <= ta], iy[plots.t[iy] > ta]
                        if before.size and after.size:
                            out.append((tg, min(X, Y), max(X, Y), a, "interp", before[-1], after[0]))
                        else:
                            near = iy[np.argmin(np.abs(plots.t[iy] - ta))]
                            if abs(plots.t[near] - ta) > 6.0:
                                continue
                            if np.isfinite(plots.gs[near]) and np.isfinite(plots.hdg[near]):
                                out.append((tg, min(X, Y), max(X, Y), a, "velocity", near, -1))
                            elif iy.size >= 2:
                                out.append((tg, min(X, Y), max(X, Y), a, "slope", iy[0], iy[-1]))
    return out


def pair_differences(plots, pairs, biases):
    """Per pairing the 3-D vector (m) from B brought to a's time to a: B's position interpolated
    between its two plots, carried by its reported velocity, or by the slope of its plots."""
    idx = np.arange(plots.t.size)
    pos, t = plots.positions(biases, idx)
    out = np.empty((len(pairs), 3))
    for k, (_, _, _, a, kind, b1, b2) in enumerate(pairs):
        if kind == "interp":
            w = (t[a] - t[b1]) / (t[b2] - t[b1])
            pb = pos[b1] + w * (pos[b2] - pos[b1])
        elif kind == "velocity":
            pb = pos[b1] + plots.velocity_ecef(b1, pos[b1]) * (t[a] - t[b1])
        else:
            v = (pos[b2] - pos[b1]) / (t[b2] - t[b1])
            near = b1 if abs(t[b1] - t[a]) < abs(t[b2] - t[a]) else b2
            pb = pos[near] + v * (t[a] - t[near])
        out[k] = pos[a] - pb
    return out


def disagreement(plots, pairs, biases):
    """Per pairing the 3-D distance (m) between a and B brought to a's time."""
    return np.linalg.norm(pair_differences(plots, pairs, biases), axis=1)


def per_aircraft_pair(pairs, d):
    """Mean distance per (aircraft, radar pair): one value per aircraft and pair, so that aircraft
    with more plots do not count more."""
    acc = {}
    for (tg, A, B, *_), v in zip(pairs, d):
        acc.setdefault((tg, A, B), []).append(v)
    return {k: float(np.mean(v)) for k, v in acc.items()}


def summarise(values_by_key):
    """Median and 90th percentile, pooled and per radar pair."""
    out = {"all": stats(list(values_by_key.values()))}
    pairs = sorted({(A, B) for (_, A, B) in values_by_key})
    out["pairs"] = {f"{A}-{B}": stats([v for (t, a, b), v in values_by_key.items() if (a, b) == (A, B)])
                    for A, B in pairs}
    return out


def stats(v):
    v = np.asarray(v, dtype=float)
    if v.size == 0:
        return {"n": 0, "median_m": None, "p90_m": None}
    return {"n": int(v.size), "median_m": round(float(np.median(v)), 1), "p90_m": round(float(np.percentile(v, 90)), 1)}


# ---- the independent least-squares fit ------------------------------------------------------------------
def independent_ls(plots, pairs, radars, prior_range_m=1000.0, prior_az_deg=1.0):
    """Range and azimuth bias per radar minimising the squared cross-radar position differences of
    the training pairings (Gauss-Newton with forward-difference Jacobians), with a weak zero-mean
    prior (1 km, 1 deg) that only pins the nearly unobservable common modes."""
    params = np.zeros(2 * len(radars))

    def biases_of(x):
        return {r: {"range_m": x[2 * i], "azimuth_deg": x[2 * i + 1]} for i, r in enumerate(radars)}

    def residuals(x):
        res = pair_differences(plots, pairs, biases_of(x)).ravel()
        prior = np.concatenate([[x[2 * i] / prior_range_m * 50.0, x[2 * i + 1] / prior_az_deg * 50.0]
                                for i in range(len(radars))])
        return np.concatenate([res, prior])

    steps = np.array([1.0, 1e-3] * len(radars))
    for _ in range(6):
        r0 = residuals(params)
        J = np.empty((r0.size, params.size))
        for j in range(params.size):
            x = params.copy()
            x[j] += steps[j]
            J[:, j] = (residuals(x) - r0) / steps[j]
        dx = np.linalg.lstsq(J, -r0, rcond=None)[0]
        params = params + dx
        if np.max(np.abs(dx / steps)) < 1e-3:
            break
    # Rounded far below any figure reported (0.1 mm, 1e-8 deg): the BLAS's last bits depend on the
    # arrays' alignment, and the committed files are to be the same on every run.
    return {r: {"range_m": round(b["range_m"], 4), "azimuth_deg": round(b["azimuth_deg"], 8)}
            for r, b in biases_of(params).items()}


# ---- regbench --------------------------------------------------------------------------------------------
def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    return p.returncode, p.stdout, p.stderr


def single_sensor_note(result_path, err):
    """What solve said of a one-sensor recording: RESULT.json's single_sensor, else its last error line."""
    if os.path.exists(result_path):
        with open(result_path) as f:
            return json.load(f).get("single_sensor", "")
    return err.strip().splitlines()[-1] if err.strip() else ""


def write_plots_subset(rows, header, targets, path):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header, lineterminator="\n")
        w.writeheader()
        for r in rows:
            if r["target"] in targets:
                w.writerow(r)


def solve(regbench, sensors, plots_csv, methods, out, extra=()):
    cmd = [regbench, "solve", "--sensors", sensors, "--plots", plots_csv, "--out", out, "--seed", "1"]
    for m in methods:
        cmd += ["--method", m]
    code, _, err = run(cmd + list(extra))
    if code not in (0, 1) or not os.path.exists(out):
        raise SystemExit(f"real_results: regbench solve failed ({code}): {err.strip()}")
    with open(out) as f:
        return json.load(f)


def stable_result(path, names):
    """RESULT.json as committed: input paths by their role, without the wall times (which differ
    between runs)."""
    with open(path) as f:
        r = json.load(f)
    r["sensors_file"], r["plots_file"] = names
    for m in r.get("methods", []):
        m.pop("seconds", None)
    with open(path, "w") as f:
        json.dump(r, f, indent=2)
        f.write("\n")


def method_biases(result, method):
    for m in result["methods"]:
        if m["method"] == method and m.get("ok"):
            return m["biases"], m.get("sigma")
    return None, None


def folds(targets, k):
    """Deterministic folds of Mode S addresses: rank of the address's SHA-256 among all, modulo k."""
    order = sorted(targets, key=lambda t: hashlib.sha256(t.encode()).hexdigest())
    return [set(order[i::k]) for i in range(k)]


# ---- CAT063 -----------------------------------------------------------------------------------------------
LSB = {"time_ms": 1.0, "range_gain": 1e-5, "range_bias_nm": 1.0 / 128.0, "azimuth_deg": 360.0 / 65536.0}


def cat063(biases, sigma):
    """One record per radar in the units and resolutions of I063/070, I063/080, I063/081
    (16-bit two's complement each); sigma in the same units and in LSBs."""
    out = []
    for sid in sorted(biases):
        b, s = biases[sid], (sigma or {}).get(sid, {})

        def field(value, sig, lsb, scale):
            if value is None:
                return None
            raw = int(round(value * scale / lsb))
            if not -32768 <= raw <= 32767:
                raw = None
            e = {"value": value * scale, "raw": raw, "lsb": lsb}
            if sig is not None:
                e["sigma"] = sig * scale
                e["sigma_lsb"] = round(sig * scale / lsb, 2)
            return e

        rec = {"sensor": sid,
               "I063/070_time_stamping_bias_ms": field(b.get("time_s"), s.get("time_s"), LSB["time_ms"], 1000.0)
               if "time_s" in s else None,
               "I063/080_SRG_range_gain": field(b.get("range_gain"), s.get("range_gain"), LSB["range_gain"], 1.0)
               if "range_gain" in s else None,
               "I063/080_SRB_range_bias_nm": field(b.get("range_m"), s.get("range_m"), LSB["range_bias_nm"], 1.0 / NM),
               "I063/081_azimuth_bias_deg": field(b.get("azimuth_deg"), s.get("azimuth_deg"), LSB["azimuth_deg"], 1.0)}
        out.append(rec)
    return out


# ---- the one-radar recording ---------------------------------------------------------------------------
def long_tracks(rows, sites):
    """Per aircraft of the one-radar recording: plots, span, gaps, turn rate, and the leave-one-out
    error of a not-a-knot cubic spline (what the spline alignment does between nodes) in range and
    in cross-range (rho * d theta)."""
    from scipy.interpolate import CubicSpline
    by = {}
    for r in rows:
        if r["sensor"] in sites:
            by.setdefault((r["sensor"], r["target"]), []).append(r)
    tracks, loo_r, loo_x, loo_turn, periods = [], [], [], [], []
    for (sid, tg), rs in by.items():
        rs.sort(key=lambda r: float(r["time_s"]))
        t = np.array([float(r["time_s"]) for r in rs])
        keep = np.concatenate([[True], np.diff(t) > 0])
        t = t[keep]
        rho = np.array([float(r["range_m"]) for r in rs])[keep]
        az = np.unwrap(np.radians([float(r["azimuth_deg"]) for r in rs]))[keep]
        hdg = np.array([num(r.get("heading_deg")) for r in rs])[keep]
        fl = np.array([num(r.get("flight_level")) for r in rs])[keep]
        gs = np.array([num(r.get("ground_speed_mps")) for r in rs])[keep]
        dt = np.diff(t)
        periods.extend(dt.tolist())
        rec = {"sensor": sid, "target": tg, "plots": int(t.size), "span_s": float(t[-1] - t[0]) if t.size else 0.0,
               "dt": dt, "range_km": [round(float(rho.min()) / 1e3, 1), round(float(rho.max()) / 1e3, 1)]}
        if np.isfinite(fl).any():
            rec["flight_level"] = [float(np.nanmin(fl)), float(np.nanmax(fl))]
        if np.isfinite(gs).any():
            rec["ground_speed_mps"] = [round(float(np.nanmin(gs)), 1), round(float(np.nanmax(gs)), 1)]
        turn_rate = np.zeros(t.size)
        if np.isfinite(hdg).sum() >= 2:
            fin = np.isfinite(hdg)
            h = np.unwrap(np.radians(hdg[fin]))
            th = t[fin]
            rates = np.degrees(np.abs(np.diff(h)) / np.maximum(np.diff(th), 1e-3))
            rec["max_turn_deg_s"] = round(float(np.max(rates)), 2) if rates.size else 0.0
            rec["total_heading_change_deg"] = round(float(np.degrees(np.sum(np.abs(np.diff(h))))), 0)
            rec["scans_turning_over_1_deg_s"] = int(np.sum(rates > 1.0))
            full = np.zeros(fin.sum())
            full[1:] = rates
            full[:-1] = np.maximum(full[:-1], rates)
            turn_rate[fin] = full
        tracks.append(rec)
        if t.size >= 6:
            for i in range(2, t.size - 2):
                m = np.ones(t.size, bool)
                m[i] = False
                cr, ca = CubicSpline(t[m], rho[m]), CubicSpline(t[m], az[m])
                loo_r.append(float(cr(t[i]) - rho[i]))
                loo_x.append(float(rho[i] * (ca(t[i]) - az[i])))
                loo_turn.append(bool(turn_rate[i] > 1.0) or bool(np.max(dt[i - 1:i + 1]) > 1.5 * np.median(dt)))
    period = float(np.median(periods)) if periods else float("nan")
    for rec in tracks:
        rec["gaps"] = int(np.sum(rec["dt"] > 1.5 * period))
        rec["longest_gap_s"] = float(np.max(rec["dt"])) if rec["dt"].size else 0.0
        del rec["dt"]
    return tracks, period, np.array(loo_r), np.array(loo_x), np.array(loo_turn, dtype=bool)


def quantiles(v):
    v = np.asarray(v, dtype=float)
    if v.size == 0:
        return {"n": 0}
    a = np.abs(v)
    return {"n": int(v.size), "median_abs": round(float(np.median(a)), 1), "p90_abs": round(float(np.percentile(a, 90)), 1),
            "rms": round(float(np.sqrt(np.mean(v * v))), 1)}


# ---- figures -----------------------------------------------------------------------------------------------
def figure_rules():
    """scripts/plot_axes.py (the figure rules every regbench figure follows), imported on first use."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import plot_axes
    return plot_axes


def figures(out, plots, sites, summary_rows):
    rules = figure_rules()
    plt = rules.plt
    idx = np.where(plots.ok)[0]
    pos, _ = plots.positions({}, idx)
    lat, lon, _ = ecef_to_geodetic(pos)
    fig, ax = plt.subplots(figsize=(rules.PAGE_W, 5.0))
    for tg in np.unique(plots.target[idx]):
        m = plots.target[idx] == tg
        o = np.argsort(plots.t[idx][m])
        ax.plot(lon[m][o], lat[m][o], "-", color="0.6", lw=0.6)
    ax.plot(lon, lat, ".", ms=1.5, color="tab:blue", label="plots (Mode C height)")
    for s in sites.values():
        if s.id in set(plots.sensor):
            ax.plot(s.lon, s.lat, "^", color="tab:red", ms=8)
            ax.annotate(s.id, (s.lon, s.lat), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_title("068test_rrd3: radars (triangles) and aircraft (about 6 s each)")
    ax.set_aspect(1.0 / math.cos(math.radians(float(np.mean(lat)))))
    rules.legend_below(fig, *ax.get_legend_handles_labels())
    rules.save(fig, out, "map", ["png"])

    labels = [r["pair"] for r in summary_rows]
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(rules.PAGE_W, 3.4))
    series = [("before", "before", "0.5"), ("ceres-ml", "ceres_ml", "tab:blue"), ("independent LS", "ls", "tab:orange")]
    for k, (name, key, color) in enumerate(series):
        med = [r[key]["median_m"] or 0 for r in summary_rows]
        p90 = [r[key]["p90_m"] or 0 for r in summary_rows]
        ax.bar(x + (k - 1) * 0.27, med, 0.27, color=color, label=f"{name}: median")
        ax.plot(x + (k - 1) * 0.27, p90, "_", color="k", ms=10)
    ax.plot([], [], "_", color="k", ms=10, label="90th percentile")
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("held-out 3-D disagreement (m)")
    ax.set_title("k = 2 by Mode S address: biases of one half applied to the other")
    rules.legend_below(fig, *ax.get_legend_handles_labels())
    rules.save(fig, out, "disagreement", ["png"])


def figure_bds30(out, rows, sites):
    """The long one-radar tracks in the radar's local east/north (km), by the independent model."""
    rules = figure_rules()
    fig, ax = rules.plt.subplots(figsize=(rules.PAGE_W, 4.2))
    for sid, site in sites.items():
        for tg in sorted({r["target"] for r in rows if r["sensor"] == sid}):
            rs = [r for r in rows if r["sensor"] == sid and r["target"] == tg and r.get("flight_level")]
            rs.sort(key=lambda r: float(r["time_s"]))
            rho = np.array([float(r["range_m"]) for r in rs])
            az = np.array([float(r["azimuth_deg"]) for r in rs])
            p = site.point(rho, az, mode_c_height([float(r["flight_level"]) for r in rs]))
            enu = (p - site.ecef) @ site.axes
            ax.plot(enu[:, 0] / 1e3, enu[:, 1] / 1e3, ".-", ms=2, lw=0.5, label=f"{tg} ({len(rs)} plots)")
        ax.plot(0, 0, "^", color="tab:red", ms=8)
        ax.annotate(sid, (0, 0), textcoords="offset points", xytext=(-6, -4), ha="right", va="top", fontsize=7)
    ax.set_xlabel("east of the radar (km)")
    ax.set_ylabel("north of the radar (km)")
    ax.set_aspect("equal")
    ax.set_title("068test_bds30: 79 minutes, one radar")
    rules.legend_below(fig, *ax.get_legend_handles_labels())
    rules.save(fig, out, "bds30_tracks", ["png"])


# ---- README ------------------------------------------------------------------------------------------------
def fmt(v, nd=1):
    return "—" if v is None else f"{v:.{nd}f}"


def readme_data_lines(summary):
    """What the data is, the measurement kind, the alignment and its notes."""
    d = summary["data"]
    L = []
    L += ["# Registration on real recordings (`results/real/`)", "",
          "Regenerated by `bash scripts/real_results.sh` (import of both recordings with the committed",
          "`scenarios/data/realdata/sites.json`, then `scripts/real_results.py`). Every number below is",
          "from the files of this directory.", "",
          "## What the data is", "",
          f"`068test_rrd3.gps`: {d['plots']} plots of {d['aircraft']} aircraft on the radars "
          f"{', '.join(d['radars'])} over {d['time_span_s']} s; {d['aircraft_seen_by_two_or_more']} aircraft are seen "
          f"by two or more radars ({d['plots_with_height']} plots have a Mode C height, {d['heights_borrowed']} of them "
          "borrowed from the same aircraft's nearest report). SIC 7 has no site and is left out by the import "
          "(`import_warnings.txt`). Each aircraft has one or two plots per radar.", "",
          f"Measurement kind of the radars (`SENSORS_rrd3.json`): **{summary.get('measurement_kind')}** — "
          "slant range, azimuth and the Mode C height (ISA) with its own σ; no elevation is measured, so no "
          "elevation bias is estimated (`regbench import asterix --derive-elevation` gives the older "
          "elevation-from-height form).", "",
          f"Alignment used by `solve`: **{(summary.get('alignment') or {}).get('used')}** "
          f"({summary.get('aligned_epochs')} aligned epochs); its notes:", ""]
    for n in (summary.get("alignment_notes") or [])[:6]:
        L.append(f"- {n}")
    return L


def readme_bias_lines(d, full):
    """Every method's per-radar biases, and the raw-plot bound's σ."""
    L = ["", "## Per-radar biases, every method, all aircraft (`RESULT.json`, `biases.csv`)", "",
         "Convention: measured = true + bias. σ where the method states a covariance.", "",
         "| method | " + " | ".join(f"{r} range (m)" for r in d["radars"]) + " | " +
         " | ".join(f"{r} azimuth (°)" for r in d["radars"]) + " |",
         "|---|" + "---|" * (2 * len(d["radars"]))]
    for m in full["methods"]:
        if not m["ok"]:
            L.append(f"| {m['method']} | failed: {m['message'][:90]} |" + " |" * (2 * len(d['radars']) - 1))
            continue
        b, s = m["biases"], m.get("sigma") or {}
        cells = []
        for comp, nd in (("range_m", 0), ("azimuth_deg", 3)):
            for r in d["radars"]:
                v = b.get(r, {}).get(comp)
                sg = s.get(r, {}).get(comp)
                cells.append(fmt(v, nd) + (f" ± {fmt(sg, nd)}" if sg is not None else ""))
        L.append(f"| {m['method']} | " + " | ".join(cells) + " |")
    crlb = full.get("crlb", {}).get("sigma", {})
    L += ["", "Raw-plot bound σ at ceres-ml's estimate (`crlb` in RESULT.json): " +
          "; ".join(f"{r}: {fmt(crlb.get(r, {}).get('range_m'), 0)} m, {fmt(crlb.get(r, {}).get('azimuth_deg'), 3)}°"
                    for r in d["radars"]) + ".", ""]
    return L


def readme_validation_lines(validation):
    """The held-out validation per fold and pooled, and per radar pair (k = 2)."""
    L = ["## Held-out validation (`validation.json`, `disagreement.png`)", "",
         "Aircraft seen by two or more radars are split by Mode S address into k folds (rank of the",
         "address's SHA-256, modulo k). Biases are fitted on the other folds — by `regbench solve",
         "--method ceres-ml` on their plots, and by an independent least-squares fit written in the script",
         "(range and azimuth bias per radar, Gauss-Newton on the cross-radar position differences) — and",
         "applied to the held-out fold by the script's own model (WGS-84, Mode C heights by the ISA,",
         "straight-line slant range; no regbench code). Disagreement: per held-out aircraft and radar pair,",
         "the mean 3-D distance between a plot of one radar and the other radar's position at the same",
         "time (linear interpolation between its two plots, else its nearest plot carried by its reported",
         "velocity); median and 90th percentile over aircraft and pairs.", "",
         "| split | held-out aircraft | before: median / p90 (m) | ceres-ml | independent LS |", "|---|---|---|---|---|"]
    for k in sorted(validation):
        for i, f in enumerate(validation[k]["folds"]):
            L.append(f"| {k} fold {i} | {f['held_out_aircraft']} | {fmt(f['before']['median_m'])} / {fmt(f['before']['p90_m'])} | "
                     f"{fmt(f['ceres_ml']['median_m'])} / {fmt(f['ceres_ml']['p90_m'])} | {fmt(f['ls']['median_m'])} / {fmt(f['ls']['p90_m'])} |")
        a = validation[k]
        L.append(f"| **{k} pooled** | | {fmt(a['before']['all']['median_m'])} / {fmt(a['before']['all']['p90_m'])} | "
                 f"{fmt(a['ceres_ml']['all']['median_m'])} / {fmt(a['ceres_ml']['all']['p90_m'])} | "
                 f"{fmt(a['ls']['all']['median_m'])} / {fmt(a['ls']['all']['p90_m'])} |")
    L += ["", "Per radar pair (k = 2, pooled over both folds; n = aircraft):", "",
          "| pair | n | before: median / p90 (m) | ceres-ml | independent LS |", "|---|---|---|---|---|"]
    k2 = validation["k2"]
    for pair, st in k2["before"]["pairs"].items():
        c, l = k2["ceres_ml"]["pairs"][pair], k2["ls"]["pairs"][pair]
        L.append(f"| {pair} | {st['n']} | {fmt(st['median_m'])} / {fmt(st['p90_m'])} | {fmt(c['median_m'])} / {fmt(c['p90_m'])} | "
                 f"{fmt(l['median_m'])} / {fmt(l['p90_m'])} |")
    return L


def readme_cat063_lines(reports, time_ref, full_model):
    """The CAT063 report of both models, and ml-track on the full model."""
    L = ["", "## CAT063 bias report (`cat063.json`, `cat063.csv`)", "",
         "ceres-ml on all aircraft, in the units and resolutions of ASTERIX CAT063 (edition 1.6):",
         "I063/070 time stamping bias (16-bit signed, LSB 1 ms), I063/080 SSR/Mode S range gain (LSB 1e-5)",
         "and range bias (LSB 1/128 NM), I063/081 SSR/Mode S azimuth bias (LSB 360/2^16 °). CAT063 corrects",
         "ρ_corr = (ρ − bias)/(1 + gain) and θ_corr = θ − bias: the same sign as regbench's bias (the",
         "sign of I063/070 is not fixed by the specification's text; here t_stamped = t_true + bias).",
         "Value, its σ, and the 16-bit field (raw, in LSB). Two models:", "",
         "**Range and azimuth bias** (the validation's model; gain and time not estimated):", "",
         "| radar | SRB range bias (NM) | σ | raw | azimuth bias (°) | σ | raw |", "|---|---|---|---|---|---|---|"]
    for rec in reports["range_azimuth"]:
        rb, ab = rec["I063/080_SRB_range_bias_nm"], rec["I063/081_azimuth_bias_deg"]
        if rb is None or ab is None:
            continue
        L.append(f"| {rec['sensor']} | {rb['value']:.4f} | {fmt(rb.get('sigma'), 4)} | {rb['raw']} | {ab['value']:.4f} | "
                 f"{fmt(ab.get('sigma'), 4)} | {ab['raw']} |")
    L += ["", f"**Range bias, range gain, azimuth bias, time stamping bias relative to {time_ref}** (`RESULT_gain_time.json`; "
          "a clock offset common to all radars is unobservable between radars, so one radar's clock is the reference):", "",
          "| radar | I063/070 time bias (ms) | σ | SRG range gain | σ | SRB range bias (NM) | σ | I063/081 azimuth (°) | σ |",
          "|---|---|---|---|---|---|---|---|---|"]
    for rec in reports["gain_time"]:
        tb, g = rec["I063/070_time_stamping_bias_ms"], rec["I063/080_SRG_range_gain"]
        rb, ab = rec["I063/080_SRB_range_bias_nm"], rec["I063/081_azimuth_bias_deg"]
        if rb is None or ab is None or g is None:
            continue
        tcell = f"{tb['value']:.0f} | {fmt(tb.get('sigma'), 0)}" if tb else "0 (reference) | —"
        L.append(f"| {rec['sensor']} | {tcell} | {g['value']:.1e} | {g.get('sigma', 0):.1e} | {rb['value']:.4f} | "
                 f"{fmt(rb.get('sigma'), 4)} | {ab['value']:.4f} | {fmt(ab.get('sigma'), 4)} |")
    gains = [(rec["I063/080_SRG_range_gain"]["value"], rec["I063/080_SRG_range_gain"].get("sigma"))
             for rec in reports["gain_time"] if rec["I063/080_SRG_range_gain"]]
    if gains and all(g > 0 for g, _ in gains):
        L += ["", f"Every radar's range gain is positive ({min(g for g, _ in gains):.1e} to {max(g for g, _ in gains):.1e}, "
              f"{min(g / sg for g, sg in gains if sg):.1f} to {max(g / sg for g, sg in gains if sg):.1f} σ each): a gain common "
              "to all radars of that size is what the air's refractivity (n − 1 of order 1e-4 along the path) gives to ranges "
              "timed with the speed of light in vacuum. The data cannot tell it from other common errors (the Mode C heights)."]
    L += ["", "ml-track (raw plots, no alignment) on the same model, for comparison: " +
          "; ".join(f"{sid}: gain {b.get('range_gain', 0):.1e}, time {1000 * b.get('time_s', 0):.0f} ms"
                    for sid, b in sorted((method_biases(full_model, 'ml-track')[0] or {}).items())) + "."]
    return L


def readme_bds30_lines(bds):
    """The one-radar recording: its long tracks and the splines' leave-one-out error."""
    L = ["", "## The one-radar recording: long real tracks (`bds30_tracks.json`, `bds30_tracks.png`)", "",
         f"`068test_bds30.gps`: {bds['plots']} plots of one radar ({', '.join(bds['radars'])}) of {bds['tracks']} aircraft, "
         f"median scan period {bds['median_scan_period_s']} s. Track span median {bds['track_span_s']['median']} s, "
         f"90th percentile {bds['track_span_s']['p90']} s, longest {bds['track_span_s']['max']} s; "
         f"{bds['track_span_s']['tracks_over_300_s']} tracks longer than 300 s; plots per track median "
         f"{bds['plots_per_track']['median']}, at most {bds['plots_per_track']['max']}. "
         f"{bds['tracks_with_gaps_over_1.5_scans']} tracks have a gap longer than 1.5 scans (longest "
         f"{bds['longest_gap_s']} s); {bds['tracks_turning_over_1_deg_s']} tracks turn faster than 1°/s at some "
         "point (reported heading).", "",
         "What the spline alignment sees: the leave-one-out error of the not-a-knot cubic spline through a",
         "track's other plots at each interior plot (the spline alignment evaluates exactly such splines",
         "between nodes): range " +
         f"median |e| {bds['spline_leave_one_out_range_m'].get('median_abs')} m, 90th percentile "
         f"{bds['spline_leave_one_out_range_m'].get('p90_abs')} m, RMS {bds['spline_leave_one_out_range_m'].get('rms')} m; "
         f"cross-range median {bds['spline_leave_one_out_cross_range_m'].get('median_abs')} m, 90th percentile "
         f"{bds['spline_leave_one_out_cross_range_m'].get('p90_abs')} m, RMS {bds['spline_leave_one_out_cross_range_m'].get('rms')} m "
         f"({bds['spline_leave_one_out_range_m'].get('n')} plots). It contains the plot noise (twice over: the left-out "
         "plot's and the interpolant's) and the motion the spline does not follow. On straight flight "
         f"(turn rate at most 1°/s, no gap) cross-range median {bds['spline_leave_one_out_straight']['cross_range_m'].get('median_abs')} m "
         f"(n = {bds['spline_leave_one_out_straight']['cross_range_m'].get('n')}); in turns or next to a gap "
         f"{bds['spline_leave_one_out_turning_or_gap']['cross_range_m'].get('median_abs')} m, 90th percentile "
         f"{bds['spline_leave_one_out_turning_or_gap']['cross_range_m'].get('p90_abs')} m "
         f"(n = {bds['spline_leave_one_out_turning_or_gap']['cross_range_m'].get('n')}).", "",
         "| aircraft | plots | span (s) | range (km) | flight level | ground speed (m/s) | heading change (°, total) | scans turning > 1°/s | longest gap (s) |",
         "|---|---|---|---|---|---|---|---|---|"] + [
         f"| {t['target']} | {t['plots']} | {t['span_s']:.0f} | {t['range_km'][0]}–{t['range_km'][1]} | "
         f"{t.get('flight_level', ['—', '—'])[0]}–{t.get('flight_level', ['—', '—'])[1]} | "
         f"{t.get('ground_speed_mps', ['—', '—'])[0]}–{t.get('ground_speed_mps', ['—', '—'])[1]} | "
         f"{t.get('total_heading_change_deg', '—')} | {t.get('scans_turning_over_1_deg_s', '—')} | {t['longest_gap_s']:.1f} |"
         for t in bds["per_track"]] + ["",
         f"Registration: {bds['registration']}", ""]
    return L


def readme_limits_lines():
    """What this data cannot show."""
    return ["## What this data cannot show", "",
            "- The paper's exact experiment — two radars following one common aircraft over a long track — needs",
            "  a longer recording of two or more radars: the five-radar file lasts about six seconds, the long",
            "  one has a single radar.",
            "- Six seconds give each aircraft one or two plots per radar: the biases rest on many aircraft",
            "  seen once, carried to common times by velocity (the short-track alignment), not on tracks.",
            "  Range gain and time stamping bias cannot be separated from range and azimuth bias here.",
            "- There is no truth: the validation measures consistency between radars on aircraft not used",
            "  for the fit, not accuracy. A common error of all radars (a common rotation, a common range",
            "  offset, an error of the Mode C heights) leaves the disagreement unchanged and is not seen.",
            "- Heights are Mode C pressure altitudes in the standard atmosphere, without QNH or temperature;",
            "  the sites' heights are taken as ellipsoidal (geoid 0), as `sites.json` does not say.",
            ""]


def write_readme(out, summary, validation, full, reports, bds, time_ref, full_model):
    L = readme_data_lines(summary)
    L += readme_bias_lines(summary["data"], full)
    L += readme_validation_lines(validation)
    L += readme_cat063_lines(reports, time_ref, full_model)
    L += readme_bds30_lines(bds)
    L += readme_limits_lines()
    with open(os.path.join(out, "README.md"), "w") as f:
        f.write("\n".join(L))


# ---- main --------------------------------------------------------------------------------------------------
def read_rrd3(a, sites):
    """The five-radar recording: its radars with sites, its plots, and the data's description."""
    sensors_json = os.path.join(a.rrd3, "SENSORS.json")
    with open(sensors_json) as f:
        sensor_ids = [s["id"] for s in json.load(f)["sensors"] if not s.get("reference")]
    radar_sites = {i: sites[i] for i in sensor_ids if i in sites}
    rows, header = read_plots(os.path.join(a.rrd3, "PLOTS.csv"))
    plots = Plots(rows, radar_sites)
    radars = sorted(radar_sites)
    counts = {}
    for tg, s in zip(plots.target, plots.sensor):
        counts.setdefault(tg, set()).add(s)
    shared = sorted(t for t, s in counts.items() if len(s) >= 2)
    report = {"recording": "068test_rrd3.gps", "radars": radars, "plots": int(plots.t.size),
              "plots_with_height": int(plots.ok.sum()), "heights_borrowed": plots.height_borrowed,
              "aircraft": len(counts), "aircraft_seen_by_two_or_more": len(shared),
              "time_span_s": round(float(plots.t.max() - plots.t.min()), 2)}
    return sensors_json, radar_sites, rows, header, plots, radars, shared, report


def every_method(a, sensors_json, radars):
    """1. Every registered method on all aircraft: RESULT.json and biases.csv."""
    code, listing, _ = run([a.regbench, "methods"])
    methods = [ln.split("\t")[0] for ln in listing.splitlines() if "\t" in ln]
    full = solve(a.regbench, sensors_json, os.path.join(a.rrd3, "PLOTS.csv"), methods, os.path.join(a.out, "RESULT.json"))
    stable_result(os.path.join(a.out, "RESULT.json"), ["rrd3/SENSORS.json", "rrd3/PLOTS.csv"])
    rows_out = []
    for m in full["methods"]:
        for sid in radars:
            b = (m.get("biases") or {}).get(sid, {})
            s = (m.get("sigma") or {}).get(sid, {})
            rows_out.append({"method": m["method"], "ok": m["ok"], "sensor": sid,
                             "range_m": b.get("range_m"), "range_sigma_m": s.get("range_m"),
                             "azimuth_deg": b.get("azimuth_deg"), "azimuth_sigma_deg": s.get("azimuth_deg"),
                             "message": m["message"][:160] if not m["ok"] else ""})
    with open(os.path.join(a.out, "biases.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows_out[0].keys()), lineterminator="\n")
        w.writeheader()
        w.writerows(rows_out)
    return full


def held_out_validation(a, tmp, sensors_json, rows, header, plots, radars, shared):
    """2. k-fold validation on held-out aircraft: validation.json; the k = 2 rows for the figure."""
    validation = {}
    pair_rows = []
    for k in [int(x) for x in a.folds.split(",")]:
        parts = folds(shared, k)
        acc = {"before": {}, "ceres_ml": {}, "ls": {}}
        per_fold = []
        for i, held in enumerate(parts):
            train = set(shared) - held
            csv_path = os.path.join(tmp, f"train_k{k}_{i}.csv")
            write_plots_subset(rows, header, train, csv_path)
            res = solve(a.regbench, sensors_json, csv_path, ["ceres-ml"], os.path.join(tmp, f"res_k{k}_{i}.json"))
            b_ml, _ = method_biases(res, "ceres-ml")
            train_pairs = pairings(plots, sorted(train))
            b_ls = independent_ls(plots, train_pairs, radars)
            test_pairs = pairings(plots, sorted(held))
            fold = {"held_out_aircraft": len(held), "training_aircraft": len(train),
                    "ceres_ml_biases": b_ml, "ls_biases": b_ls,
                    "ceres_ml_alignment": res.get("alignment"), "ceres_ml_epochs": res.get("aligned_epochs")}
            for key, b in (("before", {}), ("ceres_ml", b_ml or {}), ("ls", b_ls)):
                vals = per_aircraft_pair(test_pairs, disagreement(plots, test_pairs, b))
                acc[key].update({(f"{i}:{t}", A, B): v for (t, A, B), v in vals.items()})
                fold[key] = stats(list(vals.values()))
            per_fold.append(fold)
        validation[f"k{k}"] = {"folds": per_fold, **{key: summarise(v) for key, v in acc.items()}}
        if k == 2:
            for pair in validation["k2"]["before"]["pairs"]:
                pair_rows.append({"pair": pair, **{key: validation["k2"][key]["pairs"][pair] for key in acc}})
    with open(os.path.join(a.out, "validation.json"), "w") as f:
        json.dump(validation, f, indent=1, sort_keys=True)
        f.write("\n")
    return validation, pair_rows


def write_cat063(out, reports, time_ref):
    """cat063.json and cat063.csv: the reports of both models."""
    with open(os.path.join(out, "cat063.json"), "w") as f:
        json.dump({"method": "ceres-ml, all aircraft",
                   "models": {"range_azimuth": "range and azimuth bias per radar (the validation's model)",
                              "gain_time": "range bias, range gain and azimuth bias per radar, time stamping bias "
                                           f"relative to {time_ref} (its clock is the reference)"},
                   "convention": "measured = true + bias (CAT063's correction rho_corr = (rho - bias)/(1 + gain), "
                                 "theta_corr = theta - bias)", "lsb": LSB, "reports": reports}, f, indent=1)
        f.write("\n")
    with open(os.path.join(out, "cat063.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["model", "sensor", "field", "value", "unit", "raw_lsb", "sigma", "sigma_lsb"])
        units = {"I063/070_time_stamping_bias_ms": "ms", "I063/080_SRG_range_gain": "1",
                 "I063/080_SRB_range_bias_nm": "NM", "I063/081_azimuth_bias_deg": "deg"}
        for name, rep in reports.items():
            for rec in rep:
                for fld, unit in units.items():
                    e = rec[fld]
                    if e is None:
                        note = "reference clock (0)" if name == "gain_time" and fld.startswith("I063/070") else "not estimated"
                        w.writerow([name, rec["sensor"], fld, note, unit, "", "", ""])
                    else:
                        w.writerow([name, rec["sensor"], fld, f"{e['value']:.6g}", unit, e["raw"],
                                    f"{e.get('sigma', float('nan')):.3g}", e.get("sigma_lsb", "")])


def cat063_reports(a, tmp, sensors_json, radars, full):
    """3. CAT063 report from ceres-ml on all aircraft: the range/azimuth model of the validation, and
    the full model (range gain of every radar, time stamping bias relative to the first radar,
    whose clock is the reference: a common clock offset is unobservable in relative registration)."""
    with open(sensors_json) as f:
        full_sensors = json.load(f)
    time_ref = radars[0]
    for sj in full_sensors["sensors"]:
        if not sj.get("reference"):
            sj["estimate"] = ["range", "azimuth", "range_gain"] + (["time"] if sj["id"] != time_ref else [])
    full_sensors_path = os.path.join(tmp, "SENSORS_full.json")
    with open(full_sensors_path, "w") as f:
        json.dump(full_sensors, f, indent=1)
    full_model = solve(a.regbench, full_sensors_path, os.path.join(a.rrd3, "PLOTS.csv"), ["ceres-ml", "ml-track"],
                       os.path.join(a.out, "RESULT_gain_time.json"))
    stable_result(os.path.join(a.out, "RESULT_gain_time.json"),
                  ["rrd3/SENSORS.json with range_gain and time estimated", "rrd3/PLOTS.csv"])
    models = {"range_azimuth": method_biases(full, "ceres-ml"), "gain_time": method_biases(full_model, "ceres-ml")}
    reports = {name: cat063(b or {}, sg) for name, (b, sg) in models.items()}
    write_cat063(a.out, reports, time_ref)
    return reports, time_ref, full_model


def one_radar_recording(a, tmp, sites):
    """4. The one-radar recording: its long tracks, the splines' leave-one-out error, and why it
    cannot be registered (bds30_tracks.json). Returns the description and its plots' rows."""
    with open(os.path.join(a.bds30, "SENSORS.json")) as f:
        bds_ids = [s["id"] for s in json.load(f)["sensors"]]
    bds_rows, _ = read_plots(os.path.join(a.bds30, "PLOTS.csv"))
    tracks, period, loo_r, loo_x, loo_turn = long_tracks(bds_rows, {i: sites[i] for i in bds_ids if i in sites})
    # One radar: solve writes a RESULT.json that says why nothing is estimated (single_sensor).
    code, _, err = run([a.regbench, "solve", "--sensors", os.path.join(a.bds30, "SENSORS.json"), "--plots",
                        os.path.join(a.bds30, "PLOTS.csv"), "--method", "ceres-ml", "--out", os.path.join(tmp, "bds.json")])
    spans = np.array([t["span_s"] for t in tracks])
    nplots = np.array([t["plots"] for t in tracks])
    turns = np.array([t.get("max_turn_deg_s", 0.0) for t in tracks])
    long_mask = spans >= 300.0
    bds = {"recording": "068test_bds30.gps", "radars": bds_ids, "plots": len(bds_rows), "tracks": len(tracks),
           "median_scan_period_s": round(period, 3),
           "track_span_s": {"median": round(float(np.median(spans)), 1), "p90": round(float(np.percentile(spans, 90)), 1),
                            "max": round(float(spans.max()), 1), "tracks_over_300_s": int(long_mask.sum())},
           "plots_per_track": {"median": int(np.median(nplots)), "max": int(nplots.max())},
           "tracks_with_gaps_over_1.5_scans": int(sum(t["gaps"] > 0 for t in tracks)),
           "longest_gap_s": round(float(max(t["longest_gap_s"] for t in tracks)), 1),
           "tracks_turning_over_1_deg_s": int(np.sum(turns > 1.0)),
           "spline_leave_one_out_range_m": quantiles(loo_r),
           "spline_leave_one_out_cross_range_m": quantiles(loo_x),
           "spline_leave_one_out_straight": {"range_m": quantiles(loo_r[~loo_turn]), "cross_range_m": quantiles(loo_x[~loo_turn])},
           "spline_leave_one_out_turning_or_gap": {"range_m": quantiles(loo_r[loo_turn]), "cross_range_m": quantiles(loo_x[loo_turn])},
           "per_track": tracks,
           "registration": "not possible with one radar; regbench solve exits " + str(code) + ": " +
                           single_sensor_note(os.path.join(tmp, "bds.json"), err).replace(a.bds30, "bds30")}
    with open(os.path.join(a.out, "bds30_tracks.json"), "w") as f:
        json.dump(bds, f, indent=1)
        f.write("\n")
    return bds, bds_rows, {i: sites[i] for i in bds_ids if i in sites}


def summary_of(a, report, full, validation, bds):
    """SUMMARY.json: the data, the alignment, the methods, the held-out figures, the one-radar file."""
    with open(os.path.join(a.rrd3, "SENSORS.json")) as f:
        kinds = sorted({s.get("measurement", "range_azimuth_elevation") for s in json.load(f)["sensors"]
                        if not s.get("reference")})
    summary = {"data": report, "measurement_kind": ", ".join(kinds), "alignment": full.get("alignment"), "alignment_notes": full.get("alignment_notes"),
               "aligned_epochs": full.get("aligned_epochs"), "methods": [m["method"] for m in full["methods"]],
               "methods_ok": [m["method"] for m in full["methods"] if m["ok"]],
               "held_out_k2": {key: validation["k2"][key]["all"] for key in ("before", "ceres_ml", "ls")},
               "held_out_k2_per_fold": [{key: f[key] for key in ("before", "ceres_ml", "ls")} for f in validation["k2"]["folds"]],
               "held_out_k5": {key: validation["k5"][key]["all"] for key in ("before", "ceres_ml", "ls")} if "k5" in validation else None,
               "bds30": bds}
    with open(os.path.join(a.out, "SUMMARY.json"), "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    return summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--regbench", required=True)
    ap.add_argument("--sites", required=True)
    ap.add_argument("--rrd3", required=True, help="import directory of 068test_rrd3")
    ap.add_argument("--bds30", required=True, help="import directory of 068test_bds30")
    ap.add_argument("--out", required=True)
    ap.add_argument("--folds", default="2,5")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    with open(a.sites) as f:
        sites = {s["id"]: Site(s) for s in json.load(f)["sites"]}
    sensors_json, radar_sites, rows, header, plots, radars, shared, report = read_rrd3(a, sites)
    full = every_method(a, sensors_json, radars)
    tmp = tempfile.mkdtemp(prefix="real_results_")
    try:
        validation, pair_rows = held_out_validation(a, tmp, sensors_json, rows, header, plots, radars, shared)
        reports, time_ref, full_model = cat063_reports(a, tmp, sensors_json, radars, full)
        bds, bds_rows, bds_sites = one_radar_recording(a, tmp, sites)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # the folds' plots and results
    # 5. figures and summary
    figures(a.out, plots, radar_sites, pair_rows)
    figure_bds30(a.out, bds_rows, bds_sites)
    summary = summary_of(a, report, full, validation, bds)
    write_readme(a.out, summary, validation, full, reports, bds, time_ref, full_model)
    print(json.dumps(summary["held_out_k2_per_fold"], indent=1))


if __name__ == "__main__":
    main()
