#!/usr/bin/python3
"""The peer a researcher would write instead of regbench: raw-plot maximum likelihood with one
constant-velocity trajectory per target, scipy.optimize.least_squares (trust-region reflective,
LSMR) on a sparse analytic Jacobian.

Reads a flat-frame ("frame": "enu"), 3-D, range-azimuth-elevation SENSORS.json + PLOTS.csv as
`regbench simulate` writes them, estimates the range, azimuth and elevation offsets of every sensor
(bias convention measured = true + bias) and writes them as JSON, with its own wall time (reading
included), so that bench/peer_compare.sh can set it beside `regbench solve --method ml-track`.

usage: peer_scipy_ml.py SENSORS.json PLOTS.csv OUT.json
"""
import json
import sys
import time

import numpy as np
import pandas as pd
import scipy.sparse as sp
from scipy.optimize import least_squares

DEG = np.pi / 180.0


def read(sensors_path, plots_path):
    sensors = json.load(open(sensors_path))
    if sensors.get("frame") != "enu" or sensors.get("dimension") != 3:
        sys.exit(f"{sensors_path}: the peer handles flat-frame 3-D data only")
    ids = [s["id"] for s in sensors["sensors"]]
    plots = pd.read_csv(plots_path, dtype={"sensor": str})
    sensor = plots["sensor"].map({k: i for i, k in enumerate(ids)}).to_numpy()
    target_ids, target = np.unique(plots["target"].to_numpy(), return_inverse=True)
    sites = np.array([s["site"] for s in sensors["sensors"]], dtype=float)
    sigma = np.array([[s["sigma"]["range_m"], s["sigma"]["azimuth_deg"], s["sigma"]["elevation_deg"]]
                      for s in sensors["sensors"]])
    z = plots[["range_m", "azimuth_deg", "elevation_deg"]].to_numpy(dtype=float)
    return ids, sites, sigma, sensor, target, len(target_ids), plots["time_s"].to_numpy(dtype=float), z


class Model:
    def __init__(self, sites, sigma, sensor, target, num_targets, t, z):
        self.S, self.T = len(sites), num_targets
        self.sensor, self.target, self.z = sensor, target, z
        self.site = sites[sensor]
        self.inv_sigma = 1.0 / sigma[sensor]
        t0 = np.full(num_targets, np.inf)
        np.minimum.at(t0, target, t)
        self.dt = t - t0[target]
        n = len(t)
        # Columns: 3 biases per sensor, then 6 per target (position at t0, velocity).
        self.nb = 3 * self.S
        rows = np.repeat(np.arange(3 * n), 7)
        cols = np.empty((n, 3, 7), dtype=np.int64)
        tb = self.nb + 6 * target
        for c in range(3):
            cols[:, c, 0] = 3 * sensor + c
            cols[:, c, 1:4] = tb[:, None] + np.arange(3)
            cols[:, c, 4:7] = tb[:, None] + 3 + np.arange(3)
        self.rows, self.cols = rows, cols.reshape(-1)
        self.shape = (3 * n, self.nb + 6 * num_targets)

    def unpack(self, x):
        b = x[:self.nb].reshape(self.S, 3)
        tr = x[self.nb:].reshape(self.T, 6)
        pos = tr[self.target, :3] + self.dt[:, None] * tr[self.target, 3:]
        return b, pos - self.site

    def residuals(self, x):
        b, l = self.unpack(x)
        h2 = l[:, 0] ** 2 + l[:, 1] ** 2
        r = np.sqrt(h2 + l[:, 2] ** 2)
        az = np.arctan2(l[:, 0], l[:, 1]) / DEG
        el = np.arctan2(l[:, 2], np.sqrt(h2)) / DEG
        pred = np.stack([r, az, el], axis=1) + b[self.sensor]
        e = self.z - pred
        e[:, 1] = (e[:, 1] + 180.0) % 360.0 - 180.0
        return (e * self.inv_sigma).reshape(-1)

    def jacobian(self, x):
        _, l = self.unpack(x)
        h2 = l[:, 0] ** 2 + l[:, 1] ** 2
        h = np.sqrt(h2)
        r2 = h2 + l[:, 2] ** 2
        r = np.sqrt(r2)
        dh = np.zeros((len(r), 3, 3))  # ∂(r, az, el)/∂l
        dh[:, 0, :] = l / r[:, None]
        dh[:, 1, 0] = l[:, 1] / h2 / DEG
        dh[:, 1, 1] = -l[:, 0] / h2 / DEG
        dh[:, 2, 0] = -l[:, 0] * l[:, 2] / (r2 * h) / DEG
        dh[:, 2, 1] = -l[:, 1] * l[:, 2] / (r2 * h) / DEG
        dh[:, 2, 2] = h / r2 / DEG
        dh *= -self.inv_sigma[:, :, None]
        vals = np.empty((len(r), 3, 7))
        vals[:, :, 0] = -self.inv_sigma
        vals[:, :, 1:4] = dh
        vals[:, :, 4:7] = dh * self.dt[:, None, None]
        return sp.csr_matrix((vals.reshape(-1), (self.rows, self.cols)), shape=self.shape)

    def start(self, t):
        """Biases zero; each target the linear least-squares CV fit to its plots in Cartesian."""
        az, el = self.z[:, 1] * DEG, self.z[:, 2] * DEG
        p = self.site + self.z[:, :1] * np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=1)
        x = np.zeros(self.shape[1])
        for k in range(self.T):
            m = self.target == k
            A = np.stack([np.ones(m.sum()), self.dt[m]], axis=1)
            coef, *_ = np.linalg.lstsq(A, p[m], rcond=None)
            x[self.nb + 6 * k:self.nb + 6 * k + 3] = coef[0]
            x[self.nb + 6 * k + 3:self.nb + 6 * k + 6] = coef[1]
        return x


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    clock = time.perf_counter()
    ids, sites, sigma, sensor, target, T, t, z = read(sys.argv[1], sys.argv[2])
    model = Model(sites, sigma, sensor, target, T, t, z)
    fit = least_squares(model.residuals, model.start(t), jac=model.jacobian, method="trf", tr_solver="lsmr",
                        x_scale="jac", xtol=1e-10, ftol=1e-10)
    b = fit.x[:model.nb].reshape(model.S, 3)
    out = {"biases": {sid: {"range_m": b[i, 0], "azimuth_deg": b[i, 1], "elevation_deg": b[i, 2]}
                      for i, sid in enumerate(ids)},
           "cost": 2.0 * fit.cost, "status": int(fit.status), "message": fit.message, "nfev": int(fit.nfev),
           "plots": int(len(t)), "seconds": time.perf_counter() - clock}
    json.dump(out, open(sys.argv[3], "w"), indent=1)


if __name__ == "__main__":
    main()
