"""Axis helpers shared by regbench's plotting scripts (plot_run.py, perf_report.py): log axes whose
labels stay readable however narrow the range, and compact tick numbers."""
import math

from matplotlib import ticker


def compact(v, _pos=None):
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-2 <= a < 1e5:  # below, 1e-3 rather than 0.001: labels 1, 2, 5 × 10^k stay apart
        return f"{v:g}"
    return f"{v:.0e}".replace("e-0", "e-").replace("e+0", "e").replace("e+", "e")


def log_axis(ax, which, lo=None, hi=None):
    """A log axis with labels at 1, 2, 5 × 10^k when it spans less than three decades (so even a
    narrow range has several labelled ticks), at the decades otherwise; plain numbers."""
    getattr(ax, f"set_{which}scale")("log")
    axis = ax.xaxis if which == "x" else ax.yaxis
    if lo is None or hi is None:
        lo, hi = (ax.get_xlim() if which == "x" else ax.get_ylim())
    span = math.log10(hi / lo) if lo > 0 and hi > lo else 0
    subs = (1.0, 2.0, 5.0) if span < 3 else (1.0,)
    if span < 0.7:
        subs = tuple(float(k) for k in range(1, 10))
    axis.set_major_locator(ticker.LogLocator(base=10, subs=subs, numticks=30))
    axis.set_major_formatter(ticker.FuncFormatter(compact))
    axis.set_minor_locator(ticker.LogLocator(base=10, subs=tuple(float(k) for k in range(1, 10)), numticks=30))
    axis.set_minor_formatter(ticker.NullFormatter())
