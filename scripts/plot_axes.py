"""The figure rules shared by regbench's plotting scripts (plot_run.py, perf_report.py, scale_report.py,
plot_drift_*.py, plot_paper.py, real_results.py), so that every figure a paper might take follows them
(docs/running.md §13 states them):

- it fits a page at its natural size: PAGE_W × PAGE_H inches (the text area of an A4 or letter page),
  so that its 6–9 pt text stays 6–9 pt when printed; panels wrap into rows (panel_grid);
- legends sit outside every axes (legend_below), never over data;
- log axes carry several labelled ticks however narrow the range, and no more than their length holds
  (log_axis); a swept quantity is ticked at its swept values (value_ticks);
- methods keep one colour family, marker and order in every figure (method_styles, ordered);
- an interval from fewer than FEW_TRIALS trials says so on the figure (few_trials_note);
- the files carry no version or date (the same data give the same bytes) (save)."""
import io
import math
import os
import sys
import tempfile
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402

PAGE_W, PAGE_H = 7.0, 9.0  # inches: the largest figure a page's text area takes without shrinking
DPI = 150                  # the PNG's resolution: 1050 px across a page; the PDF is vector
LABEL_SPACING = 0.36       # inches between labelled ticks ("5e-3" at 6.5 pt and a gap)
FEW_TRIALS = 20            # an interval from fewer trials is flagged (few_trials_text says why)

plt.rcParams.update({"font.size": 7, "axes.titlesize": 7.5, "axes.labelsize": 7, "xtick.labelsize": 6.5,
                     "ytick.labelsize": 6.5, "legend.fontsize": 6.5, "figure.titlesize": 8.5,
                     "legend.title_fontsize": 6.5, "svg.hashsalt": "regbench"})


# ---- ticks -----------------------------------------------------------------------------------------

def compact(v, _pos=None):
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-2 <= a < 1e5:  # below, 1e-3 rather than 0.001: labels 1, 2, 5 × 10^k stay apart
        return f"{v:g}"
    return f"{v:.0e}".replace("e-0", "e-").replace("e+0", "e").replace("e+", "e")


def axis_length(ax, which):
    """The axes' extent along x or y, in inches (from its position in the figure)."""
    box = ax.get_position()
    w, h = ax.figure.get_size_inches()
    return box.width * w if which == "x" else box.height * h


def log_ticks(lo, hi, subs, step=1):
    """The ticks s × 10^k in [lo, hi] for s in subs and k a multiple of step."""
    return [s * 10.0 ** k for k in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1)
            if k % step == 0 for s in subs if lo <= s * 10.0 ** k <= hi]


def log_axis(ax, which, lo=None, hi=None):
    """A log axis over [lo, hi] with as many labelled ticks as its length holds (LABEL_SPACING apart)
    and at least two: the densest of 1–9, 1-2-5, 1-3, decades, every second or third decade × 10^k
    that fits, or round numbers on a range too narrow for those; the rest minor ticks without
    labels; plain numbers (compact)."""
    getattr(ax, f"set_{which}scale")("log")
    axis = ax.xaxis if which == "x" else ax.yaxis
    if lo is None or hi is None:
        lo, hi = (ax.get_xlim() if which == "x" else ax.get_ylim())
    lo, hi = min(lo, hi), max(lo, hi)
    if not (lo > 0 and hi > lo):
        return
    per_decade = axis_length(ax, which) / math.log10(hi / lo)  # inches

    def fits(ticks):  # at least two labels, none closer than LABEL_SPACING
        gaps = [math.log10(b / a) * per_decade for a, b in zip(ticks, ticks[1:])]
        return len(ticks) >= 2 and min(gaps) >= LABEL_SPACING

    choices = [(tuple(float(k) for k in range(1, 10)), 1), ((1.0, 2.0, 5.0), 1), ((1.0, 3.0), 1),
               ((1.0,), 1), ((1.0,), 2), ((1.0,), 3)]
    fitting = [c for c in choices if fits(log_ticks(lo, hi, *c))]
    if fitting:
        ticks = log_ticks(lo, hi, *fitting[0])
    else:  # a range too narrow for any of them: plain round numbers, as many as fit
        room = max(2, int(axis_length(ax, which) / LABEL_SPACING))
        for bins in range(room, 0, -1):
            ticks = [t for t in ticker.MaxNLocator(nbins=bins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
                     if lo <= t <= hi]
            if fits(ticks) or bins == 1:
                break
    axis.set_major_locator(ticker.FixedLocator(ticks))
    axis.set_major_formatter(ticker.FuncFormatter(compact))
    axis.set_minor_locator(ticker.LogLocator(base=10, subs=tuple(float(k) for k in range(1, 10)), numticks=60))
    axis.set_minor_formatter(ticker.NullFormatter())
    (ax.set_xlim if which == "x" else ax.set_ylim)(*((lo, hi) if ax_direction(ax, which) > 0 else (hi, lo)))


def ax_direction(ax, which):
    a, b = ax.get_xlim() if which == "x" else ax.get_ylim()
    return 1 if b >= a else -1


def log_axis_of_data(ax, which, pad=1.25):
    """log_axis over the range of the lines drawn in ax (positive, finite values), padded."""
    vals = [float(v) for line in ax.get_lines() for v in (line.get_xdata() if which == "x" else line.get_ydata())]
    vals = [v for v in vals if math.isfinite(v) and v > 0]
    if vals:
        log_axis(ax, which, min(vals) / pad, max(vals) * pad)


def value_ticks(ax, which, values):
    """Ticks at the values a quantity was swept over (not at 1, 2, 5 × 10^k beside them) when the axis
    holds their labels apart; otherwise log_axis's choice on a log axis. Call it after the limits."""
    axis = ax.xaxis if which == "x" else ax.yaxis
    vals = sorted(set(values))
    log = axis.get_scale() == "log"
    where = (lambda v: math.log10(v)) if log else (lambda v: v)
    lo, hi = sorted(ax.get_xlim() if which == "x" else ax.get_ylim())
    per_inch = axis_length(ax, which) / ((where(hi) - where(lo)) or 1.0)
    widest = max(len(compact(v)) for v in vals)
    need = 0.055 * widest + 0.08 if which == "x" else 0.14  # a label's width (x) or height (y), a gap
    gaps = [(where(b) - where(a)) * per_inch for a, b in zip(vals, vals[1:])]
    if gaps and min(gaps) < need:
        if log:
            log_axis(ax, which, lo, hi)
        return
    axis.set_major_locator(ticker.FixedLocator(vals))
    axis.set_major_formatter(ticker.FuncFormatter(compact))
    axis.set_minor_locator(ticker.NullLocator())


def time_unit(seconds):
    """(factor, unit) that writes the given times (s) as plain numbers: s, ms or µs."""
    finite = sorted(s for s in seconds if math.isfinite(s) and s > 0)
    if not finite:
        return 1.0, "s"
    mid = finite[len(finite) // 2]
    for factor, unit in ((1.0, "s"), (1e3, "ms"), (1e6, "µs")):
        if mid * factor >= 0.1:
            return factor, unit
    return 1e9, "ns"


# ---- methods: one family, one hue --------------------------------------------------------------------

# Methods are grouped by family; a family has one hue, its members shades of it and their own
# marker, so that twenty lines stay readable and a method keeps its colour in every figure.
FAMILIES = [
    ("paper GA", ("paper-ga", "paper-objective"), plt.cm.Reds),
    ("pagmo2", ("pagmo-",), plt.cm.Oranges),
    ("NLopt", ("nlopt-",), plt.cm.Greens),
    ("Ceres LS / ML", ("ceres-", "ml-track"), plt.cm.Blues),
    ("linearised", ("rtqc", "ls-linear", "gls", "median"), plt.cm.Purples),
    ("Kalman", ("ekf-", "askf"), plt.cm.Greys),
]
MARKERS = ["o", "s", "^", "v", "D", "P", "X"]
LINESTYLES = ["-", "--", "-.", ":"]


def family_of(method):
    for i, (_, prefixes, _) in enumerate(FAMILIES):
        if method.startswith(prefixes):
            return i
    return len(FAMILIES)


def method_styles(methods):
    """Colour, marker and line style per method, by family and rank within the family."""
    members = {}
    for m in sorted(methods, key=lambda m: (family_of(m), m)):
        members.setdefault(family_of(m), []).append(m)
    styles = {}
    for f, ms in members.items():
        cmap = FAMILIES[f][2] if f < len(FAMILIES) else plt.cm.copper
        for k, m in enumerate(ms):
            shade = 0.9 - 0.45 * k / max(1, len(ms) - 1) if len(ms) > 1 else 0.7
            styles[m] = {"color": cmap(shade), "marker": MARKERS[k % len(MARKERS)],
                         "linestyle": LINESTYLES[k % len(LINESTYLES)]}
    return styles


def ordered(methods):
    """Method indices in family order (the order of every legend and axis)."""
    return sorted(range(len(methods)), key=lambda i: (family_of(methods[i]), methods[i]))


# ---- layout ------------------------------------------------------------------------------------------

def legend_size(labels, title=None):
    """(columns, height in inches) of a legend of these labels across the page."""
    longest = max([len(str(x)) for x in labels] + [len(title or "") * 0.8, 1])
    col_w = 0.42 + 0.052 * longest  # handle and gap, then 6.5 pt characters
    cols = max(1, min(len(labels), int(PAGE_W / col_w)))
    rows = math.ceil(len(labels) / cols)
    return cols, 0.14 * rows + (0.16 if title else 0) + 0.1


def panel_grid(n, panel_h=2.1, min_panel_w=2.0, label_w=0.0, legend=None, share_y=False, share_x=False,
               note=False):
    """A figure PAGE_W wide with n panels wrapped into rows of as many as fit (each at least min_panel_w
    inches, besides label_w inches of tick labels on the left), each panel_h tall, shrunk together so
    that the whole, with a title, the legend below (its labels) and a note, stays within PAGE_H.
    Returns (figure, panels)."""
    cols = max(1, min(n, int((PAGE_W - label_w - 0.3) / min_panel_w)))
    rows = math.ceil(n / cols)
    legend_h = legend_size(legend)[1] if legend else 0.0
    fixed = 0.55 + legend_h + (0.2 if note else 0.0)
    panel_h = min(panel_h, (PAGE_H - fixed) / rows)
    fig, axes = plt.subplots(rows, cols, figsize=(PAGE_W, panel_h * rows + fixed - legend_h),
                             squeeze=False, sharey=share_y, sharex=share_x)
    # Close to what tight_layout will make of it, so that tick choices made before it hold.
    fig.subplots_adjust(left=min(0.4, (label_w + 0.55) / PAGE_W), right=0.98, wspace=0.3, hspace=0.45)
    flat = list(axes.flat)
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def legend_below(fig, handles, labels, title=None):
    """One legend for the figure, under every panel (never over data), in as many columns as fit."""
    if not handles:
        return
    cols, _ = legend_size(labels, title)
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=cols, title=title,
               frameon=False, handlelength=2.2, columnspacing=1.0)


def few_trials_text(trials, detail=""):
    """The warning a figure or summary carries when its intervals come from fewer than FEW_TRIALS
    trials ('' otherwise): a percentile bootstrap (or a binomial interval) from so few trials covers
    less than its nominal 95 %, and its width is itself uncertain. detail says whose intervals they
    are when not every method's (a method that answered only some trials)."""
    if trials >= FEW_TRIALS:
        return ""
    return (f"⚠ intervals from {trials} trials per point{f' ({detail})' if detail else ''}: an interval "
            f"from fewer than {FEW_TRIALS} trials is unreliable (its coverage falls below 95 %)")


def few_trials_note(fig, trials, detail=""):
    text = few_trials_text(trials, detail)
    if text:
        fig.text(0.01, 1.0, text, fontsize=6.5, color="firebrick", ha="left", va="bottom")


def wrap_to_width(text_artist, renderer, width_in):
    """Rewraps a title (a Text) whose lines are wider than width_in inches (wrap_at_commas), so that
    a long title (a grid point of several sweep axes in words) neither widens the figure past the
    page nor runs into the next panel's."""
    width = text_artist.get_window_extent(renderer).width / text_artist.figure.dpi
    if width <= width_in:
        return
    lines = text_artist.get_text().split("\n")
    longest = max(len(line) for line in lines)
    chars = max(20, int(longest * width_in / width))
    text_artist.set_text("\n".join(wrap_at_commas(line, chars) for line in lines))


def wrap_at_commas(line, chars):
    """line in lines of at most chars characters, broken after its commas where it can ('noise scale =
    1 × every σ, bias scale = 2 × every true bias' keeps each axis whole), else at spaces."""
    out, current = [], ""
    for part in line.split(", "):
        joined = f"{current}, {part}" if current else part
        if len(joined) <= chars or not current:
            current = joined
        else:
            out.append(current + ",")
            current = part
    out.append(current)
    return "\n".join(textwrap.fill(piece, chars) for piece in out)


def fit_to_page(fig):
    """Lays the figure out (tight_layout) and, where its tight box still exceeds the page (a title
    wrapped into more lines than panel_grid allowed for), shrinks the figure by the excess and lays it
    out again, so that the panels give way, not the page. Returns the final tight box (inches)."""
    for _ in range(3):
        fig.tight_layout()
        box = fig.get_tightbbox(fig.canvas.get_renderer())  # what bbox_inches="tight" keeps, less its pad
        over_w, over_h = box.width - PAGE_W, box.height - PAGE_H
        if over_w <= 0.02 and over_h <= 0.02:
            return box
        w, h = fig.get_size_inches()
        fig.set_size_inches(w - max(0.0, over_w + 0.03), h - max(0.0, over_h + 0.03))
    fig.tight_layout()
    return fig.get_tightbbox(fig.canvas.get_renderer())


UMASK = os.umask(0o022)
os.umask(UMASK)


class OutputRefused(Exception):
    """A figure's path is a directory: refused (as every regbench output is)."""


def figure_target(d, name, fmt):
    """Where d/name.fmt is written, as every regbench output is (docs/running.md §4): a symbolic
    link is followed (it stays a link and its target receives the file); a directory is refused."""
    path = os.path.join(d, f"{name}.{fmt}")
    target = os.path.realpath(path)
    if os.path.isdir(target):
        raise OutputRefused(f"{path}: is a directory, not a file")
    return target


def write_bytes(target, data):
    """data into target: a device or FIFO is written into, never replaced; otherwise a temporary
    file beside the target, renamed onto it (never left half-written), with the target's
    permissions where it exists."""
    if os.path.exists(target) and not os.path.isfile(target):
        with open(target, "wb") as out:
            out.write(data)
        return
    mode = os.stat(target).st_mode & 0o7777 if os.path.exists(target) else 0o666 & ~UMASK
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(target), prefix=f".{os.path.basename(target)}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise


def save(fig, d, name, formats):
    """Writes d/name.<format> for each format, without version or date (same data, same bytes), and
    says on stderr when the figure came out larger than a page. A title wider than the page, or a
    panel's wider than its panel, is wrapped first (wrap_to_width), then the figure is fitted to the
    page (fit_to_page). Each file is written as every regbench output is (figure_target,
    write_bytes): renamed into place, links followed, a directory refused before drawing."""
    targets = [figure_target(d, name, f) for f in formats]
    renderer = fig.canvas.get_renderer()
    suptitle = getattr(fig, "_suptitle", None)
    if suptitle is not None and suptitle.get_text():
        wrap_to_width(suptitle, renderer, PAGE_W - 0.2)
    fig_w = fig.get_size_inches()[0]
    for ax in fig.axes:
        if ax.get_visible() and ax.title.get_text():
            wrap_to_width(ax.title, renderer, min(PAGE_W - 0.2, max(1.5, ax.get_position().width * fig_w + 0.2)))
    box = fit_to_page(fig)
    metadata = {"png": {"Software": None}, "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
                "svg": {"Creator": None, "Date": None}}
    if box.width > PAGE_W + 0.05 or box.height > PAGE_H + 0.05:
        print(f"{os.path.basename(sys.argv[0])}: warning: {name} is {box.width:.1f} × {box.height:.1f} in, "
              f"larger than a page ({PAGE_W:g} × {PAGE_H:g} in)", file=sys.stderr)
    for f, target in zip(formats, targets):
        data = io.BytesIO()
        fig.savefig(data, format=f, dpi=DPI, bbox_inches="tight", metadata=metadata[f])
        write_bytes(target, data.getvalue())
    plt.close(fig)
