"""Figure style shared by granheat.plot and the validation report
(validation/granheat_report/figures.py): what a referee checks first.

    with styled():                        # fonts, line widths, marker sizes
        fig, axs = figure(2, 3)           # two-column width, constrained layout
        errorbars(ax, x, y, se)           # +- 2 SE with caps
        readable_log(ax, "x")             # >= 3 labelled ticks on short ranges
        panel_letters(axs)                # bold a, b, c ... above each panel
        place_legends(axs)                # corners free of data, else outside
        save(fig, "fig.png")              # warns of clipped or crowded labels

    clipped_labels(fig)       names of text outside the saved figure
    overlapping_ticklabels(fig) axes whose tick labels run into each other
    legend_covers_data(ax)    whether the axes' legend covers a data point

Captions belong in the text that shows the figure, not in titles."""
import contextlib
import math
import sys

import numpy as np

ONE_COLUMN = 3.4  # inches, 86 mm: one journal column
TWO_COLUMN = 7.0  # inches, 178 mm: the full page width
DPI = 200
ERROR_SE = 2.0  # error bars are +- this many standard errors
PANEL_LETTERS = "abcdefghijklmnopqrstuvwxyz"

RC = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 6.5,
    "legend.framealpha": 0.9,
    "legend.handlelength": 1.6,
    "lines.linewidth": 1.0,
    "lines.markersize": 4.0,
    "errorbar.capsize": 2.5,
    "axes.linewidth": 0.7,
    "savefig.dpi": DPI,
}

# inside-the-axes legend positions, tried in this order
_CORNERS = ["upper right", "upper left", "lower right", "lower left", "center right", "center left",
            "upper center", "lower center"]


@contextlib.contextmanager
def styled():
    """The report's rc parameters for what is drawn inside the block
    (tick labels take their size when the figure is first drawn, so draw or
    save inside it)."""
    import matplotlib

    with matplotlib.rc_context(RC):
        yield


def figure(nrows=1, ncols=1, width=TWO_COLUMN, height=None, **subplots_kw):
    """A figure of a journal width (ONE_COLUMN or TWO_COLUMN) with
    constrained layout, and its axes as a 2-D array."""
    import matplotlib.pyplot as plt

    if height is None:
        height = min(width / ncols * 0.78 * nrows, 9.0)
    subplots_kw.setdefault("squeeze", False)
    fig, axs = plt.subplots(nrows, ncols, figsize=(width, height), layout="constrained", **subplots_kw)
    return fig, axs


def panel_letters(axes, letters=PANEL_LETTERS):
    """Bold lower-case letters just above the top-left corner of each axes,
    outside the data. Returns the text artists."""
    out = []
    for letter, ax in zip(letters, np.ravel(axes)):
        out.append(ax.annotate(letter, xy=(0, 1), xycoords="axes fraction", xytext=(-3, 4),
                               textcoords="offset points", ha="right", va="bottom", fontweight="bold",
                               fontsize=9))
    return out


def errorbars(ax, x, y, se, xse=None, marker="o", filled=True, color=None, ls="-", label=None, ms=None, **kw):
    """Points with +- ERROR_SE standard errors (caps; the bars drawn over the
    marker face so that a bar shorter than the marker still shows). Open
    markers when filled is False. Returns the ErrorbarContainer."""
    kw.setdefault("capsize", RC["errorbar.capsize"])
    y = np.asarray(y, dtype=float)
    yerr = None if se is None else ERROR_SE * np.asarray(se, dtype=float)
    xerr = None if xse is None else ERROR_SE * np.asarray(xse, dtype=float)
    c = ax.errorbar(x, y, yerr=yerr, xerr=xerr, marker=marker, ls=ls, color=color, label=label,
                    mfc=color if filled else "white", ms=ms, elinewidth=0.8, capthick=0.8, **kw)
    line, caps, bars = c.lines
    for artist in list(caps) + list(bars):
        artist.set_zorder(line.get_zorder() + 0.1)
    if not filled:
        line.set_markerfacecolor("white")
        line.set_markeredgecolor(line.get_color())
    return c


# ---------------------------------------------------------------------------
# log axes

def _mantissa_sets():
    return [(1.0,), (1.0, 3.0), (1.0, 2.0, 5.0), (1.0, 2.0, 3.0, 5.0), tuple(float(m) for m in range(1, 10))]


def readable_log_ticks(vmin, vmax, min_ticks=3):
    """Tick positions for a log axis over [vmin, vmax]: under a decade, evenly
    spaced round numbers (0.4, 0.6, 0.8, ...); else the sparsest of decades,
    1-3, 1-2-5 and 1-2-3-5 mantissas that puts at least min_ticks inside (so
    a range under two decades is not left with one labelled tick)."""
    from matplotlib.ticker import MaxNLocator

    lo, hi = sorted((float(vmin), float(vmax)))
    if not (lo > 0 and math.isfinite(hi)):
        return np.array([])

    def inside(ticks):
        ticks = np.asarray(ticks, dtype=float)
        return ticks[(ticks >= lo * (1 - 1e-9)) & (ticks <= hi * (1 + 1e-9)) & (ticks > 0)]

    if math.log10(hi / lo) < 1:
        for nbins in (4, 6, 9):
            ticks = inside(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi))
            if ticks.size >= min_ticks:
                return ticks
        return ticks
    best = np.array([])
    for subs in _mantissa_sets():
        ticks = inside([m * 10.0 ** e for e in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1)
                        for m in subs])
        if ticks.size > best.size:
            best = ticks
        if ticks.size >= min_ticks:
            return ticks
    return best


def log_tick_label(v, plain=True):
    """v as a plain number (0.003, 0.25, 20) when plain, else as mantissa
    times a power of ten in mathtext (3 x 10^-4, 10^-3)."""
    if v <= 0 or not math.isfinite(v):
        return ""
    if plain:
        return f"{v:.6g}"
    e = math.floor(math.log10(v) + 1e-9)
    m = round(v / 10.0 ** e, 6)
    if m == 1:
        return rf"$10^{{{e}}}$"
    return rf"${m:g}\times10^{{{e}}}$"


def readable_log(ax, which="x", min_ticks=3):
    """Log scale on ax's x or y axis with labelled ticks chosen at draw time
    from the view limits (readable_log_ticks), all plain numbers when they
    lie in [0.001, 10000), else all powers of ten; unlabelled minor ticks at
    every integer mantissa."""
    from matplotlib.ticker import Formatter, Locator, LogLocator, NullFormatter

    class _Readable(Locator):
        def __call__(self):
            vmin, vmax = self.axis.get_view_interval()
            return self.tick_values(vmin, vmax)

        def tick_values(self, vmin, vmax):
            return readable_log_ticks(vmin, vmax, min_ticks)

    class _Labels(Formatter):
        def __call__(self, v, pos=None):
            locs = np.asarray(self.locs if len(self.locs) else [v], dtype=float)
            lo, hi = sorted(self.axis.get_view_interval()) if self.axis is not None else (v, v)
            shown = locs[(locs >= lo * (1 - 1e-9)) & (locs <= hi * (1 + 1e-9))]
            shown = shown if shown.size else np.array([v])
            return log_tick_label(v, plain=bool(np.all((shown >= 1e-3) & (shown < 1e4))))

    axis = ax.xaxis if which == "x" else ax.yaxis
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    axis.set_major_locator(_Readable())
    axis.set_major_formatter(_Labels())
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(1.0, 10.0)))
    axis.set_minor_formatter(NullFormatter())


# ---------------------------------------------------------------------------
# legends

def _lay_out(fig):
    """Lay fig out and place its texts as a draw would, without rasterising."""
    fig.draw_without_rendering()


def _data_points(ax, per_segment=12):
    """Every drawn data point of ax (lines with their segments sampled,
    errorbar bars, scatter offsets) in axes coordinates, inside the axes."""
    from matplotlib.collections import LineCollection, PathCollection

    to_axes = ax.transAxes.inverted()
    chunks = []

    def sampled(xy, joined):
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if joined and len(xy) > 1:
            t = np.linspace(0, 1, per_segment, endpoint=False)
            seg = xy[:-1, None, :] + (xy[1:, None, :] - xy[:-1, None, :]) * t[None, :, None]
            xy = np.vstack([seg.reshape(-1, 2), xy[-1:]])
        return xy

    for line in ax.get_lines():
        if not line.get_visible() or line.get_transform() != ax.transData:
            continue  # axhline / axvline span the axes: not data a legend hides
        xy = ax.transData.transform(np.column_stack(line.get_data()).astype(float))
        joined = line.get_linestyle() not in ("None", "none", " ", "")
        chunks.append(to_axes.transform(sampled(xy, joined)))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if isinstance(coll, LineCollection):
            for seg in coll.get_segments():
                if len(seg):
                    chunks.append(to_axes.transform(sampled(coll.get_transform().transform(seg), True)))
        elif isinstance(coll, PathCollection):
            off = coll.get_offsets()
            if len(off):
                chunks.append(to_axes.transform(coll.get_offset_transform().transform(off)))
    if not chunks:
        return np.zeros((0, 2))
    pts = np.vstack(chunks)
    inside = np.all((pts >= -1e-9) & (pts <= 1 + 1e-9), axis=1)
    return pts[inside]


def _legend_box(ax, legend, renderer, pad=0.01):
    bb = legend.get_window_extent(renderer).transformed(ax.transAxes.inverted())
    return bb.x0 - pad, bb.y0 - pad, bb.x1 + pad, bb.y1 + pad


def legend_covers_data(ax, renderer=None):
    """True when ax has a legend inside the axes that covers a data point
    (a legend outside the axes covers none)."""
    legend = ax.get_legend()
    if legend is None:
        return False
    if renderer is None:
        _lay_out(ax.figure)
        renderer = ax.figure.canvas.get_renderer()
    x0, y0, x1, y1 = _legend_box(ax, legend, renderer, pad=0.0)
    pts = _data_points(ax)
    return bool(np.any((pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)))


def place_legend(ax, outside="right", headroom=(1.0, 1.25, 1.5), drawn=False, **legend_kw):
    """A legend for ax where it covers no data: the first free corner (one
    column, then two), then with the y range raised by headroom factors,
    else outside the axes (outside="right": beside it, "top": above it).
    drawn: the figure has been drawn with its final layout. Returns the
    legend (None without labelled artists)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    fig = ax.figure
    if not drawn:
        _lay_out(fig)
    renderer = fig.canvas.get_renderer()
    ncols = (1, 2) if len(handles) > 2 else (1,)
    y0, y1 = ax.get_ylim()
    log = ax.get_yscale() == "log"
    for factor in headroom:
        if factor != 1.0:
            ax.set_ylim(y0, y0 * (y1 / y0) ** factor if log else y0 + (y1 - y0) * factor)
        locs = _CORNERS if factor == 1.0 else [loc for loc in _CORNERS if loc.startswith("upper")]
        pts = _data_points(ax)
        for loc in locs:
            for ncol in ncols:
                legend = ax.legend(loc=loc, ncol=ncol, **legend_kw)
                x0, b0, x1, b1 = _legend_box(ax, legend, renderer)
                fits = x0 >= -0.02 and b0 >= -0.02 and x1 <= 1.02 and b1 <= 1.02  # inside the axes
                if fits and not np.any((pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > b0) & (pts[:, 1] < b1)):
                    return legend
    ax.set_ylim(y0, y1)
    return legend_outside(ax, outside, **legend_kw)


def place_legends(axes, outside="right", passes=3, **legend_kw):
    """place_legend on every axes, then again on those whose legend covers
    data once the whole figure is laid out (a legend placed outside one
    axes, or a panel letter, shrinks the others). Call it after everything
    else is drawn, panel letters included."""
    moved = [ax for ax in np.ravel(axes) if ax.get_legend_handles_labels()[0]]
    for _ in range(passes):
        if not moved:
            break
        fig = moved[0].figure
        _lay_out(fig)  # one layout for all: a legend inside its axes does not change it
        for ax in moved:
            place_legend(ax, outside=outside, drawn=True, **legend_kw)
        _lay_out(fig)
        renderer = fig.canvas.get_renderer()
        moved = [ax for ax in moved if legend_covers_data(ax, renderer)]


def legend_outside(ax, where="right", handles=None, labels=None, **legend_kw):
    """A legend beside (where="right") or above ("top") the axes; constrained
    layout makes room for it."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if where == "right":
        return ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                         **legend_kw)
    renderer = ax.figure.canvas.get_renderer()
    for ncol in ([legend_kw.pop("ncol")] if "ncol" in legend_kw else [2, 1]):
        legend = ax.legend(handles, labels, loc="lower right", bbox_to_anchor=(1.0, 1.02), borderaxespad=0.0,
                           ncol=ncol, **legend_kw)
        if legend.get_window_extent(renderer).width <= ax.get_window_extent(renderer).width:
            break
    return legend


# ---------------------------------------------------------------------------
# checks and saving

def _text_boxes(fig, renderer):
    """(name, window extent) of every drawn text-bearing part of fig."""
    out = []
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            for t in _drawn_ticklabels(ax, axis):
                out.append((f"axes {i} {name} tick label '{t.get_text()}'", t.get_window_extent(renderer)))
            if axis.label.get_visible() and axis.label.get_text():
                out.append((f"axes {i} {name} label '{axis.label.get_text()}'", axis.label.get_window_extent(renderer)))
        for t in list(ax.texts) + [ax.title]:
            if t.get_visible() and t.get_text():
                out.append((f"axes {i} text '{t.get_text()}'", t.get_window_extent(renderer)))
        if ax.get_legend() is not None:
            out.append((f"axes {i} legend", ax.get_legend().get_window_extent(renderer)))
    for t in fig.texts:
        if t.get_visible() and t.get_text():
            out.append((f"figure text '{t.get_text()}'", t.get_window_extent(renderer)))
    for lg in fig.legends:
        out.append(("figure legend", lg.get_window_extent(renderer)))
    return out


def _drawn_ticklabels(ax, axis):
    """The tick labels drawn (inside the view interval, visible, not empty)."""
    lo, hi = sorted(axis.get_view_interval())
    locs = axis.get_majorticklocs()
    labels = axis.get_majorticklabels()
    out = []
    for loc, t in zip(locs, labels):
        if lo - 1e-12 * abs(hi - lo) <= loc <= hi + 1e-12 * abs(hi - lo) and t.get_visible() and t.get_text():
            out.append(t)
    minor = [t for loc, t in zip(axis.get_minorticklocs(), axis.get_minorticklabels())
             if lo <= loc <= hi and t.get_visible() and t.get_text()]
    return out + minor


def labelled_ticks(ax, which="x"):
    """The texts of the drawn tick labels of ax's x or y axis."""
    _lay_out(ax.figure)
    return [t.get_text() for t in _drawn_ticklabels(ax, ax.xaxis if which == "x" else ax.yaxis)]


def clipped_labels(fig, tol=0.5, drawn=False):
    """Names of the texts (tick and axis labels, panel letters, titles,
    legends) that reach outside the figure as it is saved (drawn: fig has
    been drawn since its last change)."""
    if not drawn:
        _lay_out(fig)
    renderer = fig.canvas.get_renderer()
    fb = fig.bbox
    return [name for name, bb in _text_boxes(fig, renderer)
            if bb.x0 < fb.x0 - tol or bb.y0 < fb.y0 - tol or bb.x1 > fb.x1 + tol or bb.y1 > fb.y1 + tol]


def overlapping_ticklabels(fig, drawn=False):
    """Names of axes whose neighbouring tick labels overlap."""
    if not drawn:
        _lay_out(fig)
    renderer = fig.canvas.get_renderer()
    out = []
    for i, ax in enumerate(fig.axes):
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            boxes = sorted((t.get_window_extent(renderer) for t in _drawn_ticklabels(ax, axis)),
                           key=lambda b: b.x0 if name == "x" else b.y0)
            for a, b in zip(boxes, boxes[1:]):
                if (name == "x" and a.x1 > b.x0 + 0.5) or (name == "y" and a.y1 > b.y0 + 0.5):
                    out.append(f"axes {i} {name}")
                    break
    return out


def save(fig, path, dpi=DPI, close=True):
    """Save fig (tight_layout first when it has no layout engine) and warn on
    stderr about labels outside the figure or overlapping tick labels."""
    import matplotlib.pyplot as plt

    if fig.get_layout_engine() is None:
        fig.tight_layout()
    problems = clipped_labels(fig) + [f"{n}: tick labels overlap" for n in overlapping_ticklabels(fig, drawn=True)]
    fig.savefig(path, dpi=dpi)
    for p in problems:
        print(f"{path}: {p}", file=sys.stderr)
    if close:
        plt.close(fig)
    return problems
