"""Figures of robustness studies and design sweeps, from their rows (plain dicts).

- ``histograms.png``: height error, peak current and ZMP margin, one histogram per controller;
- ``success_vs_parameter.png``: the success rate of each controller against the perturbation's main
  figures (trials binned by quantile of the figure);
- ``sweep.png``: a sweep's largest feasible jump (and success rate, when measured) as heat maps over two
  axes, or as lines over one.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save_study_figures", "save_sweep_figures", "STUDY_PARAMETERS"]

#: the world's figures the success-vs-parameter plot shows (column, label)
STUDY_PARAMETERS = (
    ("gear_efficiency", "gear efficiency η"),
    ("supply_fraction", "supply / nominal"),
    ("trunk_mass_scale", "trunk mass / nominal"),
    ("trunk_com_dx_m", "trunk COG shift along, m"),
    ("floor_friction", "floor μ"),
    ("delay_samples", "delay, samples"),
)

_COLOURS = {"paper": "#7f8c8d", "robust": "#2471a3"}


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _column(rows, name) -> np.ndarray:
    return np.array([float(r[name]) if r.get(name) is not None else np.nan for r in rows], dtype=float)


def save_study_figures(tables: dict[str, list[dict]], out: Path) -> list[Path]:
    """``histograms.png`` and ``success_vs_parameter.png`` of a study (controller → rows) into ``out``."""
    out = Path(out)
    written = []
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, (column, label, scale) in zip(
        axes,
        (
            ("height_error_m", "jump height error, mm", 1000.0),
            ("peak_current_A", "peak motor current, A", 1.0),
            ("zmp_margin_m", "ZMP margin at rest (landed), mm", 1000.0),
        ),
        strict=True,
    ):
        for name, rows in tables.items():
            x = (
                _column(rows if column != "zmp_margin_m" else [r for r in rows if r["success"]], column)
                * scale
            )
            x = x[np.isfinite(x)]
            if x.size:
                ax.hist(x, bins=30, alpha=0.55, color=_COLOURS.get(name), label=f"{name} (n={x.size})")
        ax.set_xlabel(label)
        ax.set_ylabel("trials")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle("Monte Carlo outcomes")
    written.append(_save(fig, out / "histograms.png"))

    shown = [
        (c, lab)
        for c, lab in STUDY_PARAMETERS
        if any(np.isfinite(_column(rows, c)).any() for rows in tables.values())
    ]
    shown = [(c, lab) for c, lab in shown if any(np.nanstd(_column(rows, c)) > 0 for rows in tables.values())]
    if shown:
        cols = min(3, len(shown))
        rows_n = math.ceil(len(shown) / cols)
        fig, axes = plt.subplots(rows_n, cols, figsize=(4.3 * cols, 3.2 * rows_n), squeeze=False)
        for ax, (column, label) in zip(axes.flat, shown, strict=False):
            for name, rows in tables.items():
                x, ok = _column(rows, column), np.array([bool(r["success"]) for r in rows])
                keep = np.isfinite(x)
                x, ok = x[keep], ok[keep]
                if x.size < 2:
                    continue
                values = np.unique(x)
                if values.size <= 8:  # a discrete figure (the delay): one point per value
                    centres = [float(v) for v in values]
                    rates = [float(np.mean(ok[x == v])) for v in values]
                else:
                    edges = np.unique(np.quantile(x, np.linspace(0, 1, min(8, x.size // 3) + 1)))
                    index = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
                    bins = [k for k in range(edges.size - 1) if np.any(index == k)]
                    centres = [float(np.mean(x[index == k])) for k in bins]
                    rates = [float(np.mean(ok[index == k])) for k in bins]
                ax.plot(centres, np.array(rates) * 100, "o-", color=_COLOURS.get(name), label=name)
            ax.set_xlabel(label)
            ax.set_ylabel("success, %")
            ax.set_ylim(0, 102)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
        for ax in list(axes.flat)[len(shown) :]:
            ax.axis("off")
        fig.suptitle("Success rate against the perturbation's figures (binned by quantile, or by value)")
        written.append(_save(fig, out / "success_vs_parameter.png"))
    return written


def save_sweep_figures(sweep, rows: list[dict], out: Path) -> list[Path]:
    """``sweep.png``: heat maps (two axes) or lines (one axis) of a sweep; nothing for more axes."""
    from ..robustness.sweep import grid_values

    columns = [("largest_height_m", "largest feasible jump, m")]
    if sweep.samples:
        columns.append(("success_rate", f"success rate ({sweep.samples} perturbed robots)"))
    if len(sweep.axes) > 2:
        return []
    fig, axes = plt.subplots(1, len(columns), figsize=(5.5 * len(columns), 4.2), squeeze=False)
    for ax, (column, label) in zip(axes.flat, columns, strict=True):
        grid = grid_values(rows, sweep, column)
        if len(sweep.axes) == 1:
            a = sweep.axes[0]
            ax.plot(a.values, grid, "o-", color="#2471a3")
            ax.set_xlabel(a.name)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        else:
            a, b = sweep.axes
            image = ax.imshow(
                grid.T,
                origin="lower",
                aspect="auto",
                cmap="viridis",
                extent=(-0.5, len(a.values) - 0.5, -0.5, len(b.values) - 0.5),
            )
            ax.set_xticks(range(len(a.values)), [f"{v:g}" for v in a.values])
            ax.set_yticks(range(len(b.values)), [f"{v:g}" for v in b.values])
            ax.set_xlabel(a.name)
            ax.set_ylabel(b.name)
            for i in range(len(a.values)):
                for j in range(len(b.values)):
                    if np.isfinite(grid[i, j]):
                        ax.text(i, j, f"{grid[i, j]:.3g}", ha="center", va="center", color="w", fontsize=7)
            fig.colorbar(image, ax=ax, label=label)
        ax.set_title(label)
    return [_save(fig, Path(out) / "sweep.png")]
