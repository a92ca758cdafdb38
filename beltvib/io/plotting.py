"""One figure style for every notebook: response branches, jump markers, captions, deterministic files.

Stable steady states are drawn solid, unstable ones dashed; at each fold speed a dotted vertical
arrow marks the jump from the branch that ends there to the one that survives.  The key to these line
styles is part of every figure that uses them (:func:`line_style_key`, added by :func:`save_figure`), and a
reference line (a value the paper states) is drawn with its legend entry (:func:`reference_line`), so that a
figure read on its own needs no caption to be understood.  The axis labels :data:`SPEED_LABEL`,
:data:`MIDSPAN_LABEL` and :data:`PEAK_LABEL` name one quantity by one symbol across the book: ``w`` is the
belt's displacement less the chord of the moving end, as in the paper.  Nothing here
touches matplotlib's global state at import: the style is applied with :func:`style_context`
around each drawing, figures are created with :class:`matplotlib.figure.Figure` (no pyplot), and
:func:`save_figure` writes PNG/SVG/PDF files that are byte-identical from run to run (no software or
date metadata, a fixed ``svg.hashsalt``), PNG at :data:`DPI` dots per inch.
"""
from __future__ import annotations

import contextlib
import os
import re

import numpy as np

from ..model.parameters import BeltParameters, check_choice, check_mode_number, check_positive
from ..numerics.readout import QUANTITIES, RootBranch, response_branches, response_folds
from ..numerics.readout import response_values  # noqa: F401  (beltvib.figures.hb imports it from here)

__all__ = ["STYLE", "style_context", "new_figure", "plot_response", "plot_folds", "describe_parameters", "caption",
           "save_figure", "SYMBOLS", "LINE_STYLE_LEGEND", "PAGE_WIDTH_PX", "MIN_TEXT_PX", "STACK_COLUMNS",
           "plain_symbols", "DPI", "SPEED_LABEL", "MIDSPAN_LABEL", "PEAK_LABEL", "line_style_key", "reference_line",
           "plot_hb_curve", "stability_gid", "drawn_styles", "read_drawn_styles", "caption_style_problems",
           "DRAWN_KEY", "stability_segments"]

#: rcParams of the beltvib figure style (applied only inside :func:`style_context`).
STYLE = {
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "lines.linewidth": 1.6,
    "svg.hashsalt": "beltvib",   # deterministic SVG ids
    "svg.fonttype": "path",
    "pdf.compression": 6,
    "path.simplify": False,
}

#: What the vertical axis shows: the multiple-scales amplitude alpha_k of A_k = alpha_k e^{i beta_k} / 2
#: (eq. 38), or the physical first-order displacement amplitude alpha_k |psi_k(xi)| at midspan or
#: at its spatial peak (eq. 64).

#: The resolution of every PNG the book shows (dots per inch; a 6.4-inch figure is 1280 pixels wide).
DPI = 200

#: The book's axis labels: the transport speed, and the amplitude of w (the belt's displacement less the chord of
#: the moving end, the paper's unknown) at midspan and at its spatial peak.  One symbol per quantity: w, never v.
SPEED_LABEL = r"transport speed $\gamma$"
MIDSPAN_LABEL = r"midspan amplitude $\max_\tau |w(1/2, \tau)|$"
PEAK_LABEL = r"peak amplitude $\max_{\xi,\tau} |w|$"

_AXIS_LABEL = {"alpha": r"modal amplitude $\alpha_k$ (eq. 38)",
               "midspan": r"midspan amplitude of $w$: $\alpha_k\,|\psi_k(1/2)|$",
               "peak": r"peak amplitude of $w$: $\alpha_k \max_\xi |\psi_k|$"}

# what an artist of a response plot shows, as its gid: read by line_style_key
_GID = {"stable": "beltvib:stable", "unstable": "beltvib:unstable", "jump": "beltvib:jump",
        "reference": "beltvib:reference", "key": "beltvib:line-style-key"}


def stability_gid(stable: bool) -> str:
    """The gid of a line that draws stable (``True``) or unstable (``False``) steady states, for a figure that
    draws its branches with :meth:`~matplotlib.axes.Axes.plot` itself: :func:`line_style_key` then lists the
    style in the figure's key."""
    if not isinstance(stable, (bool, np.bool_)):
        raise ValueError(f"stable = {stable!r} is not allowed; allowed: True or False")
    return _GID["stable" if stable else "unstable"]


def style_context(**overrides):
    """Context manager applying :data:`STYLE` (plus ``overrides``) to matplotlib's rcParams."""
    import matplotlib

    return matplotlib.rc_context({**STYLE, **overrides})


#: The width (px) at which the book shows a figure (its text column), and the smallest text height (px)
#: a reader should see there: :func:`save_figure` raises every font to that size for the figure's width.
PAGE_WIDTH_PX = 780
MIN_TEXT_PX = 11
#: A row of this many panels or more is stacked in a column by :func:`new_figure` (at the page width a row
#: of three shrinks its ticks and legends below legibility).
STACK_COLUMNS = 3


def new_figure(nrows: int = 1, ncols: int = 1, figsize=None):
    """A :class:`matplotlib.figure.Figure` in the beltvib style, without pyplot; returns (fig, axes).

    A single row of :data:`STACK_COLUMNS` or more panels is laid out as a column instead (same 1-D
    ``axes``, one panel per row, each the default width and ``figsize[1]`` high), so that the book's
    page width shows every panel at a legible size.
    """
    from matplotlib.figure import Figure

    nrows, ncols = check_mode_number(nrows, "nrows"), check_mode_number(ncols, "ncols")
    if nrows == 1 and ncols >= STACK_COLUMNS:
        height = float(figsize[1]) if figsize is not None else STYLE["figure.figsize"][1]
        nrows, ncols = ncols, 1
        figsize = (STYLE["figure.figsize"][0], min(height, 3.4) * nrows)
    with style_context():
        fig = Figure(figsize=figsize or STYLE["figure.figsize"], layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=True)
    return fig, axes


def _legible_fonts(fig):
    """Raise every text of ``fig`` to :data:`MIN_TEXT_PX` at :data:`PAGE_WIDTH_PX` (the figure fills the column)."""
    from matplotlib.text import Text

    min_points = MIN_TEXT_PX * float(fig.get_figwidth()) * 72.0 / PAGE_WIDTH_PX
    fig.draw_without_rendering()          # tick labels exist only once drawn
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            labels = [t for t in axis.get_ticklabels(which="both") if t.get_text()]
            if labels and min(t.get_fontsize() for t in labels) < min_points:
                axis.set_tick_params(which="both", labelsize=min_points)
    for text in fig.findobj(Text):
        if text.get_text() and text.get_fontsize() < min_points:
            text.set_fontsize(min_points)


def stability_segments(br: RootBranch):
    """Split a branch into runs of constant stability sharing their end points (no gaps)."""
    runs, start = [], 0
    for i in range(1, br.gamma.size + 1):
        if i == br.gamma.size or br.stable[i] != br.stable[start]:
            stop = min(i + 1, br.gamma.size) if i < br.gamma.size else i
            runs.append((br.gamma[start:stop], br.value[start:stop], bool(br.stable[start])))
            start = i
    return runs


def _figure_of(ax):
    """(fig, ax): a new figure's axes when ``ax`` is None, else ``ax`` and the figure holding it."""
    return new_figure() if ax is None else (ax.figure, ax)


def plot_folds(ax, fold_list, color="0.35"):
    """Draw each fold's jump as a dotted vertical arrow from the vanishing to the surviving branch."""
    for f in fold_list:
        ann = ax.annotate("", xy=(f.gamma, f.to_value), xytext=(f.gamma, f.from_value),
                          arrowprops=dict(arrowstyle="->", linestyle=":", color=color, lw=1.2, shrinkA=0, shrinkB=0))
        ann.set_gid(_GID["jump"])


def plot_response(curve, ax=None, label=None, quantity: str = "alpha", jumps: bool = True,
                  logy: bool = False, **style):
    """Plot a :class:`beltvib.ResponseCurve`: stable branches solid, unstable dashed, jumps at the folds.

    Parameters
    ----------
    curve : beltvib.ResponseCurve
        The steady states (``gamma``, ``amplitude`` (n, 3) with NaN, ``stable``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new :class:`~matplotlib.figure.Figure` (not pyplot) is made if omitted.
    label : str, optional
        Legend label (attached to the first stable segment).
    quantity : {"alpha", "midspan", "peak"}
        The multiple-scales amplitude alpha_k (eq. 38, default) or the displacement amplitude.
    jumps : bool
        Draw the jump arrows at the fold speeds.
    logy : bool
        Logarithmic amplitude axis.
    **style
        Passed to :meth:`~matplotlib.axes.Axes.plot` (``color``, ``marker``, ``lw``, ...);
        ``linestyle`` is reserved for stability.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding ``ax``.
    """
    check_choice("quantity", quantity, QUANTITIES)
    if "linestyle" in style or "ls" in style:
        raise ValueError("style linestyle is not allowed; allowed: any Axes.plot style except linestyle "
                         "(solid = stable, dashed = unstable)")
    if label is not None and not isinstance(label, str):
        raise ValueError(f"label = {label!r} is not allowed; allowed: a string or None")
    brs = response_branches(curve, quantity)
    with style_context():
        fig, ax = _figure_of(ax)
        color = style.pop("color", None) or style.pop("c", None)
        labelled = False
        for br in brs:
            for g, v, st in stability_segments(br):
                lab = None
                if label is not None and not labelled and st:
                    lab, labelled = label, True
                (line,) = ax.plot(g, v, linestyle="-" if st else "--", color=color, label=lab,
                                  gid=_GID["stable" if st else "unstable"], **style)
                color = line.get_color()   # the first segment takes the next colour of the cycle
        if label is not None and not labelled:   # no stable segment at all: label an empty line
            ax.plot([], [], color=color, label=label)
        fold_list = response_folds(curve, quantity)
        for f in fold_list:   # close the pair born/dying at the fold (they merge between grid speeds)
            ax.plot([f.gamma, f.gamma], [f.from_value, f.middle_value], linestyle="--", color=color,
                    lw=0.8 * float(style.get("lw", style.get("linewidth", STYLE["lines.linewidth"]))),
                    gid=_GID["unstable"])
        if jumps:
            plot_folds(ax, fold_list, color=color)
        ax.set_xlabel(SPEED_LABEL)
        ax.set_ylabel(_AXIS_LABEL[quantity])
        if logy:
            ax.set_yscale("log")
        if label is not None:
            ax.legend()
    return fig


def plot_hb_curve(curve, ax=None, quantity: str = "midspan", label: str | None = "harmonic balance", color="k"):
    """Plot a :class:`beltvib.solvers.harmonic_balance.HarmonicBalanceCurve` in the style of :func:`plot_response`:
    stable runs solid, unstable dashed (Floquet), the located folds as open circles.

    ``quantity`` is ``"midspan"`` (max_tau |w(1/2)|) or ``"peak"`` (max over the span); ``label`` goes to the
    first stable run (None: no legend entries).  Returns the figure holding ``ax``.
    """
    check_choice("quantity", quantity, ("midspan", "peak"))
    with style_context():
        fig, ax = _figure_of(ax)
        labelled = label is None
        for g, v, st in curve.segments(quantity):
            ax.plot(g, v, "-" if st else "--", color=color, lw=1.3, label=label if (st and not labelled) else None,
                    gid=_GID["stable" if st else "unstable"])
            labelled = labelled or st
        values = curve.fold_amplitude if quantity == "midspan" else curve.max_amplitude[curve.is_fold]
        ax.plot(curve.folds, values, "o", ms=4, mfc="white", mec=color, label="HB folds" if label else None)
    return fig


#: How a caption (plain text, no math) writes the paper's symbols: Unicode, as the sidebar titles do.
SYMBOLS = {"Ee": "Eₑ", "Ev": "Eᵥ", "e1": "e₁", "r1": "r₁", "gamma": "γ", "mu": "μ", "Ee_values": "Eₑ",
           "Ev_values": "Eᵥ"}


def describe_parameters(params: BeltParameters | None = None, gamma=None, **extra) -> str:
    """All parameters of a computation as one sentence fragment, e.g. for a caption.

    ``params`` gives E_e, E_v, e_1, r_1 and the forcing convention, ``gamma`` the speed grid
    (range and number of points), ``extra`` anything else (``k=1``, ``model="full"``, ...); a name in
    :data:`SYMBOLS` is written as its Unicode symbol (``Ev_values=...`` -> ``Eᵥ = ...``), any other with
    spaces for underscores (``forcing_convention`` -> ``forcing convention``).
    """
    parts = []
    if params is not None:
        if not isinstance(params, BeltParameters):
            raise ValueError(f"params = {params!r} is not allowed; allowed: a BeltParameters instance or None")
        parts += [f"{SYMBOLS['Ee']} = {params.Ee:g}", f"{SYMBOLS['Ev']} = {params.Ev:g}",
                  f"{SYMBOLS['e1']} = {params.e1:g}", f"{SYMBOLS['r1']} = {params.r1:g}",
                  f"forcing convention '{params.forcing_convention}'"]
        if params.kelvin != "partial":
            parts.append(f"Kelvin law '{params.kelvin}'")
    if gamma is not None:
        g = np.atleast_1d(np.asarray(gamma, dtype=float))
        if g.size == 0:
            raise ValueError("gamma = empty array is not allowed; allowed: at least one speed")
        parts.append(f"γ in [{g.min():g}, {g.max():g}] ({g.size} points)" if g.size > 1 else f"γ = {g[0]:g}")
    for key, value in extra.items():
        name = SYMBOLS.get(key, key.replace("_", " "))
        parts.append(f"{name} = {value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool)
                     else f"{name} = {value}")
    return ", ".join(parts)


#: The line-style legend of the response plots in words (:func:`caption` with ``legend=True``); the figures
#: carry it themselves (:func:`line_style_key`), so a caption need not repeat it.
LINE_STYLE_LEGEND = "Solid: stable, dashed: unstable, dotted arrows: jumps at the folds."

#: The entries of :func:`line_style_key`: what an artist shows (its gid) -> legend text and line style.
_KEY = (("stable", "stable", "-"), ("unstable", "unstable", "--"), ("jump", "jump at a fold", ":"))


def line_style_key(fig):
    """Add the key to the line styles ``fig`` shows (solid: stable, dashed: unstable, dotted: jump at a fold) as a
    legend of the figure, below its axes; only the styles drawn by :func:`plot_response`, :func:`plot_hb_curve` or
    :func:`plot_folds` are listed, and a figure with none of them gets no key.  Returns the legend, or None.

    Called by :func:`save_figure` (``key=True``); calling it again does not add a second key."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.lines import Line2D

    if not hasattr(fig, "legends") or not hasattr(fig, "findobj"):
        raise ValueError(f"fig = {type(fig).__name__} is not allowed; allowed: a matplotlib Figure")
    for leg in fig.legends:
        if leg.get_gid() == _GID["key"]:
            return leg
    shown = {a.get_gid() for a in fig.findobj(lambda a: (a.get_gid() or "").startswith("beltvib:"))
             if a.get_visible()}
    handles = [Line2D([], [], color="0.25", linestyle=ls, lw=1.4, label=text)
               for kind, text, ls in _KEY if _GID[kind] in shown]
    if not handles:
        return None
    with style_context():
        if isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
            leg = fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
        else:
            leg = fig.legend(handles=handles, loc="lower center", ncols=len(handles), frameon=False)
    leg.set_gid(_GID["key"])
    return leg


def reference_line(ax, value, label: str, axis: str = "y", **style):
    """Draw a reference value (e.g. one the paper states) as a horizontal (``axis="y"``) or vertical
    (``axis="x"``) line with a legend entry ``label``; dash-dotted grey unless ``style`` says otherwise
    (the dotted style is the jumps').  Returns the line."""
    check_choice("axis", axis, ("x", "y"))
    if not isinstance(label, str) or not label.strip():
        raise ValueError(f"label = {label!r} is not allowed; allowed: a non-empty string (the legend entry)")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"value = {value!r} is not allowed; allowed: a finite number")
    style = {"color": "0.45", "linestyle": "-.", "lw": 1.0, **style}
    line = (ax.axhline if axis == "y" else ax.axvline)(value, label=label, **style)
    line.set_gid(_GID["reference"])
    return line


def caption(text: str, params: BeltParameters | None = None, gamma=None, legend: bool = False, **extra) -> str:
    """A figure caption: ``text`` (what the figure shows), optionally the line-style legend in words
    (``legend=True``; the figure shows it in its key, :func:`line_style_key`) and every parameter, in plain text
    (Unicode symbols: ``Eₑ = 400``)."""
    if not isinstance(text, str):
        raise ValueError(f"text = {text!r} is not allowed; allowed: a string")
    if not isinstance(legend, bool):
        raise ValueError(f"legend = {legend!r} is not allowed; allowed: True or False")
    body = text.rstrip(". ") + "." + (f" {LINE_STYLE_LEGEND}" if legend else "")
    desc = describe_parameters(params, gamma, **extra)
    return f"{body} Parameters: {desc}." if desc else body


#: The PNG text chunk in which :func:`save_figure` records what a figure draws (:func:`drawn_styles`), so that a
#: caption can be checked against its figure from the file alone (:func:`caption_style_problems`).
DRAWN_KEY = "beltvib-drawn"

_LINESTYLE_WORD = {"-": "solid", "solid": "solid", "--": "dashed", "dashed": "dashed", ":": "dotted",
                   "dotted": "dotted", "-.": "dash-dotted", "dashdot": "dash-dotted"}
_MARKER_WORD = {"o": "circles", "s": "squares", "^": "triangles", "v": "triangles", "<": "triangles",
                ">": "triangles", "x": "crosses", "+": "crosses", "X": "crosses", "*": "stars", "D": "diamonds",
                "d": "diamonds", ".": "dots"}
# how a caption names a style: (word of drawn_styles, pattern); "dash-dotted" before "dotted"
_CAPTION_WORDS = (("dash-dotted", r"\bdash-dot(?:ted)?\b"), ("dotted", r"(?<!dash-)\bdotted\b"),
                  ("dashed", r"\bdashed\b"), ("solid", r"\bsolid\b"), ("circles", r"\bcircles?\b"),
                  ("squares", r"\bsquares?\b"), ("triangles", r"\btriangles?\b"), ("crosses", r"\bcross(?:es)?\b"),
                  ("stars", r"\bstars?\b"), ("diamonds", r"\bdiamonds?\b"), ("hatched", r"\bhatched\b"),
                  ("shaded", r"\bshaded\b"))


def _has_data(line) -> bool:
    x, y = (np.asarray(v, dtype=float) if np.size(v) else np.zeros(0) for v in line.get_data())
    return bool(x.size and y.size and np.any(np.isfinite(x) & np.isfinite(y)))


def drawn_styles(fig) -> tuple:
    """What ``fig`` draws in its axes, as the words a caption would use: line styles ("solid", "dashed", "dotted",
    "dash-dotted", the jump arrows' included), markers ("circles", "squares", "triangles", "crosses", "stars",
    "diamonds", "dots"), areas ("shaded", "hatched"), and the meaning of the lines of :func:`plot_response`,
    :func:`plot_hb_curve` and :func:`reference_line` ("stable", "unstable", "jump", "reference").  Legends are
    not read, nor lines without data (a legend's proxy).  Returns a sorted tuple of words."""
    from matplotlib.text import Annotation

    if not hasattr(fig, "axes") or not hasattr(fig, "findobj"):
        raise ValueError(f"fig = {type(fig).__name__} is not allowed; allowed: a matplotlib Figure")
    words = set()
    for ax in fig.axes:
        for line in ax.get_lines():
            if not (line.get_visible() and _has_data(line)):
                continue
            if float(line.get_linewidth()) > 0 and line.get_linestyle() in _LINESTYLE_WORD:
                words.add(_LINESTYLE_WORD[line.get_linestyle()])
            if line.get_marker() in _MARKER_WORD:
                words.add(_MARKER_WORD[line.get_marker()])
        for text in ax.texts:
            arrow = getattr(text, "arrow_patch", None) if isinstance(text, Annotation) else None
            if arrow is not None and text.get_visible() and arrow.get_linestyle() in _LINESTYLE_WORD:
                words.add(_LINESTYLE_WORD[arrow.get_linestyle()])
        for area in [*ax.patches, *ax.collections]:
            if not area.get_visible() or area is ax.patch:
                continue
            if area.get_hatch():
                words.add("hatched")
            elif type(area).__name__ in ("Polygon", "Rectangle", "PolyCollection", "FillBetweenPolyCollection"):
                words.add("shaded")
    for a in fig.findobj(lambda a: (a.get_gid() or "").startswith("beltvib:")):
        kind = a.get_gid().split(":", 1)[1]
        if kind != "line-style-key" and a.get_visible():
            words.add(kind)
    return tuple(sorted(words))


def read_drawn_styles(path):
    """What the PNG at ``path`` draws, as :func:`save_figure` recorded it (:func:`drawn_styles`); None for a PNG
    without the record (not saved by :func:`save_figure`)."""
    from PIL import Image

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"path = {path!r} is not allowed; allowed: an existing PNG file")
    with Image.open(path) as im:
        value = getattr(im, "text", {}).get(DRAWN_KEY)
    return None if value is None else tuple(w for w in value.split(",") if w)


def caption_style_problems(text: str, drawn) -> list:
    """The styles a caption ``text`` names ("solid", "dashed", "dotted", "dash-dotted", "circles", "triangles",
    "shaded", ...) that its figure does not draw (``drawn``: :func:`drawn_styles` or :func:`read_drawn_styles`),
    one sentence each; empty when the caption names only what the figure shows."""
    if not isinstance(text, str):
        raise ValueError(f"text = {text!r} is not allowed; allowed: a string")
    if isinstance(drawn, str) or not all(isinstance(w, str) for w in drawn):
        raise ValueError(f"drawn = {drawn!r} is not allowed; allowed: a sequence of words (drawn_styles)")
    drawn = set(drawn)
    out = []
    for word, pattern in _CAPTION_WORDS:
        m = re.search(pattern, text, flags=re.IGNORECASE)
        if m and word not in drawn:
            i = m.start()
            out.append(f"the caption names {word!r} but the figure draws none: ...{text[max(0, i - 40):i + 40]}...")
    return out


def save_figure(fig, path, dpi: int = DPI, key: bool = True):
    """Save ``fig`` deterministically (PNG/SVG/PDF chosen by suffix; no date or software metadata; PNG at ``dpi``).

    ``key`` adds the key to the line styles the figure shows (:func:`line_style_key`) before saving; a PNG records
    what the figure draws (:func:`drawn_styles`) in its text chunk :data:`DRAWN_KEY`, for a check of its caption
    (:func:`read_drawn_styles`, :func:`caption_style_problems`)."""
    check_positive("dpi", dpi)
    if not isinstance(key, bool):
        raise ValueError(f"key = {key!r} is not allowed; allowed: True or False")
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    check_choice("path suffix", ext, (".png", ".svg", ".pdf"))
    metadata = {".png": {"Software": None, DRAWN_KEY: ",".join(drawn_styles(fig))},
                ".svg": {"Date": None, "Creator": None},
                ".pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}}[ext]
    if key:
        line_style_key(fig)
    _legible_fonts(fig)
    with style_context(), contextlib.ExitStack():
        fig.savefig(path, dpi=dpi, metadata=metadata)
    return path


_PLAIN_SYMBOLS = (("h_omega", "h ωₘₐₓ"), ("E_e", "Eₑ"), ("E_v", "Eᵥ"), ("e_1", "e₁"), ("r_1", "r₁"), ("Omega", "Ω"),
                  ("omega", "ω"), ("gamma", "γ"), ("sqrt(2)", "√2"), ("alpha", "α"), ("tau", "τ"),
                  ("xi", "ξ"), ("psi", "ψ"), ("sigma", "σ"), ("mu", "μ"))
# Unicode sub- and superscripts (the letters that have one: no subscript b, c, d, f, g, q, w, y, z)
_SUBSCRIPT = str.maketrans("0123456789aehijklmnoprstuvx", "₀₁₂₃₄₅₆₇₈₉ₐₑₕᵢⱼₖₗₘₙₒₚᵣₛₜᵤᵥₓ")
_SUPERSCRIPT = str.maketrans("0123456789abcdefghijklmnoprstuvwxyz", "⁰¹²³⁴⁵⁶⁷⁸⁹ᵃᵇᶜᵈᵉᶠᵍʰⁱʲᵏˡᵐⁿᵒᵖʳˢᵗᵘᵛʷˣʸᶻ")
_HAS_SUBSCRIPT = {chr(c) for c in _SUBSCRIPT}
_HAS_SUPERSCRIPT = {chr(c) for c in _SUPERSCRIPT}
# an index written with "_" (omega_k, gamma_max, m_2k, c_1) and an optional "^" (m_2k^v): digits and at most
# one letter, or max/min; a base that is one of the names above or a single letter
_INDEX = r"(?:_(?P<sub>[0-9]{1,2}[a-z]?|[a-z]|max|min))?(?:\^(?P<sup>[0-9]|[a-z]))?"


def _indexed(base: str, match) -> str:
    sub, sup = match.group("sub") or "", match.group("sup") or ""
    if not (set(sub) <= _HAS_SUBSCRIPT and set(sup) <= _HAS_SUPERSCRIPT):
        return match.group(0)      # no Unicode form of this index: left as it is
    return base + sub.translate(_SUBSCRIPT) + sup.translate(_SUPERSCRIPT)


def plain_symbols(text: str) -> str:
    """``text`` with the ASCII names of the book's symbols (E_e, E_v, e_1, r_1, gamma, Omega, ...) as Unicode
    letters, and indices written with ``_``/``^`` (omega_k, gamma_max, m_2k^v, c_1) as Unicode sub- and
    superscripts, for captions and table headers that are shown as plain text (no raw markup on the page)."""
    if not isinstance(text, str):
        raise ValueError(f"text = {text!r} is not allowed; allowed: a string")
    # math ($...$) is left to MathJax: only the text between the dollars is rewritten
    return "$".join(_plain(part) if i % 2 == 0 else part for i, part in enumerate(text.split("$")))


def _plain(text: str) -> str:
    for old, new in _PLAIN_SYMBOLS:
        text = re.sub(rf"(?<![A-Za-z0-9_\\]){re.escape(old)}{_INDEX}(?![A-Za-z0-9_^])",
                      lambda m, new=new: _indexed(new, m), text)
    # a single letter with an index (the names above are done)
    return re.sub(rf"(?<![A-Za-z0-9_\\])(?P<base>[A-Za-z]){_INDEX}(?![A-Za-z0-9_^])",
                  lambda m: _indexed(m.group("base"), m) if m.group("sub") or m.group("sup") else m.group(0), text)
