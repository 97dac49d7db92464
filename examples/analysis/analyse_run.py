"""Loads a regbench run and draws one figure of it: for every method, each trial's error of each
parameter divided by that trial's raw-plot bound σ (error / σ), a strip per parameter. An
efficient, unbiased method's points scatter like N(0, 1): inside ±2 about 95 % of the time.

    PYTHONPATH=build/python /usr/bin/python3 examples/analysis/analyse_run.py RUN_DIR OUT.png

Prints, per method and parameter, the RMS of error / σ (1 = at the bound), from the tidy frames of
regbench.load, and the share of points inside ±2.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import regbench  # noqa: E402


def main(run_dir, figure):
    run = regbench.load(run_dir)
    t = run.trials[run.trials.status == "ok"].copy()
    t["z"] = t.error / t.crlb_sigma
    table = t.groupby(["method", "parameter"]).z.agg(rms=lambda z: float(np.sqrt(np.mean(z ** 2))),
                                                     inside_2=lambda z: float(np.mean(np.abs(z) <= 2)))
    print(table.to_string(float_format=lambda v: f"{v:.3f}"))
    parameters = list(run.config["parameters"])
    methods = sorted(t.method.unique())
    fig, ax = plt.subplots(figsize=(1.2 + 1.1 * len(parameters), 3.6), layout="constrained")
    width = 0.8 / len(methods)
    for i, m in enumerate(methods):
        for j, p in enumerate(parameters):
            z = t[(t.method == m) & (t.parameter == p)].z
            x = j - 0.4 + width * (i + 0.5) + np.zeros(len(z))
            ax.plot(x, z, "o", ms=3, alpha=0.7, color=f"C{i}", label=m if j == 0 else None)
    ax.axhspan(-2, 2, color="0.9", zorder=0, label="±2 (95 % at the bound)")
    ax.set_xticks(range(len(parameters)), parameters)
    ax.set_ylabel("error / bound σ")
    ax.set_title(f"{run.config['scenario']['name']}: {len(t.trial.unique())} trials")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)
    fig.savefig(figure, dpi=120)
    print(f"wrote {figure}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
