"""Plotting helpers for sweep results, in the papers' formats: quantile bands over time and
heat maps over two grid keys. Figures are written as PNG (matplotlib, Agg)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def quantile_band(
    ax,
    series: Sequence[pd.DataFrame],
    column: str,
    quantiles=(0.01, 0.5, 0.99),
    label: str = "",
    colour: str = "0.2",
    scale: float = 1.0,
) -> np.ndarray:
    """Median line and a (low, high) quantile band of ``column`` over runs' metric series.

    The series must share their ``t`` column. Returns the (3, T) quantiles drawn.
    """
    t = series[0]["t"].to_numpy()
    values = np.stack([s[column].to_numpy(float)[: len(t)] for s in series]) * scale
    q = np.quantile(values, quantiles, axis=0)
    ax.fill_between(t / 60.0, q[0], q[-1], color=colour, alpha=0.25, linewidth=0)
    ax.plot(t / 60.0, q[len(quantiles) // 2], color=colour, label=label or column)
    ax.set_xlabel("time (min)")
    return q


def heat_map(ax, summary: pd.DataFrame, x: str, y: str, value: str, cmap: str = "Greys_r", fmt: str = "{:.2f}"):
    """A grid-point heat map of ``value`` (e.g. a median column of summary.csv) over keys x, y."""
    table = summary.pivot_table(index=y, columns=x, values=value, aggfunc="first").sort_index(ascending=False)
    im = ax.imshow(table.to_numpy(float), cmap=cmap, aspect="auto")
    ax.set_xticks(range(len(table.columns)), [f"{c:g}" for c in table.columns])
    ax.set_yticks(range(len(table.index)), [f"{r:g}" for r in table.index])
    ax.set_xlabel(x.split(".")[-1])
    ax.set_ylabel(y.split(".")[-1])
    for i in range(table.shape[0]):
        for j in range(table.shape[1]):
            v = table.iloc[i, j]
            if np.isfinite(v):
                ax.text(j, i, fmt.format(v), ha="center", va="center", fontsize=6, color="tab:red")
    plt.colorbar(im, ax=ax)
    return table


def save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
