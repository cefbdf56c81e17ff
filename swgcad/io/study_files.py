"""Figures of a design study (issue 16): the catalogue's heat maps, size class × ratio.

Plain arrays in, PNGs out: :mod:`swgcad.study` is of the same rank and is not imported here (its
:func:`~swgcad.study.catalogue_grids` gives the arrays).  Every figure carries the study's
settings in a footer line (SPEC.md §9); a cell without a value (a failed design, or a value not
defined for it) is drawn hatched and labelled, never left blank.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .plots import _footer, _mpl, save_figure

__all__ = ["plot_heatmap", "write_heatmaps"]


def _fmt(v: float) -> str:
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 1:
        return f"{v:.3g}"
    return f"{v:.3f}"


def plot_heatmap(values: NDArray[np.float64], sizes: Sequence[int], ratios: Sequence[int], label: str,
                 settings: Mapping[str, Any], *, title: str | None = None):  # fmt: skip
    """A size × ratio heat map of ``values`` ((len(sizes), len(ratios)); NaN = no value), each
    cell annotated; returns the figure."""
    plt = _mpl()
    v = np.asarray(values, dtype=float)
    if v.shape != (len(sizes), len(ratios)):
        raise ValueError(f"values of shape {v.shape}, expected {(len(sizes), len(ratios))}")
    height = 0.62 * len(sizes) + 2.4
    fig, ax = plt.subplots(figsize=(1.3 * len(ratios) + 3.2, height))
    finite = v[np.isfinite(v)]
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        if hi == lo:
            lo, hi = lo - 0.5 * (abs(lo) or 1.0), hi + 0.5 * (abs(hi) or 1.0)
    else:
        lo, hi = 0.0, 1.0
    masked = np.ma.masked_invalid(v)
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    im = ax.imshow(masked, cmap=cmap, vmin=lo, vmax=hi, aspect="auto", origin="lower")
    for i in range(len(sizes)):
        for j in range(len(ratios)):
            x = v[i, j]
            if math.isfinite(x):
                shade = (x - lo) / (hi - lo)
                ax.text(j, i, _fmt(x), ha="center", va="center", fontsize=8, color="white" if shade < 0.55 else "black")
            else:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", color="0.6", lw=0))
                ax.text(j, i, "no value", ha="center", va="center", fontsize=7, color="0.3")
    ax.set_xticks(range(len(ratios)), [str(r) for r in ratios])
    ax.set_yticks(range(len(sizes)), [str(s) for s in sizes])
    ax.set_xlabel("ratio z_flex / (z_circ − z_flex)")
    ax.set_ylabel("size (pitch diameter, 0.1 in)")
    fig.colorbar(im, ax=ax, label=label)
    ax.set_title(title or label)
    fig.subplots_adjust(bottom=min(0.3, 1.0 / height))  # room for the axis label and the settings footer
    _footer(fig, settings)
    return fig


def write_heatmaps(grids: Mapping[str, NDArray[np.float64]], sizes: Sequence[int], ratios: Sequence[int],
                   labels: Mapping[str, str], out: str | Path, settings: Mapping[str, Any]) -> list[Path]:  # fmt: skip
    """One PNG per column of ``grids`` (``heatmap_<column>.png`` in ``out``, dots as ``_``);
    returns the paths."""
    paths: list[Path] = []
    for key, g in grids.items():
        name = "heatmap_" + key.replace(".", "_")
        fig = plot_heatmap(g, sizes, ratios, labels.get(key, key), settings,
                           title=f"{settings.get('study', 'catalogue')}: {labels.get(key, key)}")  # fmt: skip
        paths += save_figure(fig, Path(out) / name, ("png",))
    return paths
