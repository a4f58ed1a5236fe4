"""What every picture shares: a new Axes, the slice of a Dataset a picture shows, its
colours and its title (used by ``sweep.plot`` and ``sweep.plot.branches``)."""

from __future__ import annotations

import re
import textwrap

import numpy as np
import xarray as xr

from .._names import label as _label
from .._names import unit as _unit


def new_axes(ax=None, **subplot_kw):
    """``ax``, or the Axes of a new figure of the usual size."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 4.4), **subplot_kw)
    return ax


def swept(ds: xr.Dataset) -> list[str]:
    """The swept inputs of a sweep or response file, in order."""
    return [n for n in str(ds.attrs.get("swept", "")).split() if n in ds.coords]


def line_axis(dims, along, sel, picture: str):
    """The dimension a picture draws across (its lines, or an image's rows): ``along``
    where given (one of ``dims``), otherwise the first of ``dims`` that ``sel`` does not
    pick (None when it picks every one).  ValueError where ``along`` is not one of
    ``dims``, or where ``sel`` picks it too."""
    sel = sel or {}
    if along is not None and along not in dims:
        raise ValueError(f"along must be one of the swept dimensions {list(dims)}, got "
                         f"{along!r}")
    if along is not None and along in sel:
        raise ValueError(f"--sel {along} picks one value of {along}, across which "
                         f"{picture} is drawn (--along {along}): give one or the other")
    return along if along is not None else next((d for d in dims if d not in sel), None)


def slice_of(obj, keep, sel):
    """``obj`` at the ``sel`` values (nearest) and every other dimension not in ``keep``
    at its first value: (the slice, notes saying which values were used)."""
    sel = dict(sel or {})
    notes = []
    for name, value in sel.items():
        if name not in obj.dims:
            raise ValueError(f"--sel {name}: not a dimension of this picture's data "
                             f"(dimensions: {', '.join(map(str, obj.dims))})")
        chosen = float(obj[name].sel({name: value}, method="nearest"))
        notes.append(f"{name} = {chosen:.4g} {_unit(name)}"
                     + ("" if chosen == value else f" (nearest to {value:g})"))
        obj = obj.sel({name: chosen})
    rest = [d for d in obj.dims if d not in keep and d not in sel]
    for name in rest:
        if name in ("cycle", "strobe", "direction", "case"):
            continue
        notes.append(f"{name} = {float(obj[name][0]):.4g} {_unit(name)}" + (
            f" (first of {obj.sizes[name]}; --sel {name}=VALUE picks another)"
            if obj.sizes[name] > 1 else ""))
        obj = obj.isel({name: 0})
    return obj, notes


def colours(n):
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]


#: A space that is no place to break a line (textwrap breaks at ASCII white space only).
_KEEP = "\u00a0"


def wrap(text: str, where, fontsize: float) -> str:
    """``text`` wrapped to the width of ``where`` (a Figure, or Axes for their own
    title): a title is never cut at the figure's edge.  A line of settings ("c = 0.2 N
    s/m, ffmax = 0.1 N") breaks only after a comma or semicolon, never inside
    "name = value unit", and no line breaks inside parentheses."""
    fig = getattr(where, "figure", where)
    share = where.get_position().width if where is not fig else 0.95
    chars = max(30, int(share * fig.get_figwidth() * 72 / (0.62 * fontsize)))

    def fill(line: str) -> str:
        if "=" in line:
            line = re.sub(r"(?<![,;]) ", _KEEP, line)
        # nor inside parentheses: "(white: not covered)" stays whole
        line = re.sub(r"\([^()]*\)", lambda m: m.group(0).replace(" ", _KEEP), line)
        return textwrap.fill(line, chars, break_long_words=False).replace(_KEEP, " ")

    return "\n".join(fill(line) for line in text.split("\n"))


def fixed_title(ds: xr.Dataset) -> str:
    """The fixed inputs of a file (those not swept), for a title."""
    varied = set(swept(ds)) | set(ds.dims)
    names = [n for n in ("m", "k1", "k2", "l", "c", "ffmax", "f0", "omega", "x0", "v0")
             if n in ds.attrs and n not in varied]
    if float(ds.attrs.get("f0", 0.0)) == 0.0 and "f0" not in varied:
        names = [n for n in names if n not in ("f0", "omega")]
    return ", ".join(f"{n} = {float(ds.attrs[n]):.4g} {_unit(n)}" for n in names)


def title(ax, heading: str, ds, notes=(), fontsize: float = 9):
    """A wrapped title: the heading, the fixed parameters and the slices chosen."""
    text = heading + "\n" + "; ".join([fixed_title(ds), *notes]).strip("; ")
    ax.set_title(wrap(text, ax, fontsize), fontsize=fontsize)


def value_range(values):
    finite = np.asarray(values, float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return 0.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


#: Most lines that get a legend entry each; more get a colour bar.
MAX_LEGEND = 8


def line_colours(ax, name, values):
    """Colours for the lines of ``values`` of ``name``, and whether they get legend
    entries: up to ``MAX_LEGEND`` do, more get a colour bar of their values."""
    import matplotlib

    if name is None or len(values) <= MAX_LEGEND:
        return colours(len(values)), True
    values = np.asarray(values, float)
    norm = matplotlib.colors.Normalize(*value_range(values))
    cmap = matplotlib.colormaps["viridis"]
    ax.figure.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax,
                       label=_label(name))
    return [cmap(norm(v)) for v in values], False
