"""The figure of a sweep: the distributions of its rows (matplotlib, the ``plot`` extra)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..experiments.plotting import pyplot, savefig

__all__ = ["plot_sweep"]


def plot_sweep(df: Any, path: str | os.PathLike[str]) -> Path:
    """Box plots of a sweep's rows per mode and objective: the energy over the selected services
    (MJ), the selected share, and, for a routing sweep, the mean delivery time (min) and the
    served share. Written atomically (PNG, or the format of the name)."""
    plt = pyplot()
    groups = [(m, o) for m in dict.fromkeys(df["mode"]) for o in dict.fromkeys(df["objective"])
              if ((df["mode"] == m) & (df["objective"] == o)).any()]
    labels = [f"{m}\n{o}" for m, o in groups]
    panels: list[tuple[str, str, float]] = [("energy_total_j", "energy over selected services (MJ)", 1e-6)]
    df = df.assign(selected_share=df["selected"] / df["services"].where(df["services"] > 0))
    panels.append(("selected_share", "selected share of services", 1.0))
    if "route_time_mean_s" in df.columns:
        panels += [("route_time_mean_s", "mean delivery time (min)", 1 / 60), ("route_served_share", "served share", 1.0)]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.2), squeeze=False)
    for ax, (col, title, scale) in zip(axes[0], panels, strict=True):
        data = []
        for m, o in groups:
            v = df.loc[(df["mode"] == m) & (df["objective"] == o), col].dropna().to_numpy(dtype=float) * scale
            data.append(v)
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_title(title, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    net = ", ".join(str(x) for x in dict.fromkeys(df["network"])) if "network" in df.columns else ""
    fig.suptitle(f"sweep of {len(df)} scenarios{' on ' + net if net else ''} (per mode and objective)", fontsize=11)
    fig.tight_layout()
    try:
        return savefig(fig, path, dpi=120)
    finally:
        plt.close(fig)
