"""Sample matplotlib figures of the figure tests (tests/test_figure_crop.py,
tests/test_save_figure.py): one axes with a legend and a wide title, and a grid of shared axes
with a super title and super y label (the activations figure's layout)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def one_axes(facecolor="white"):
    fig, ax = plt.subplots(figsize=(7, 4), facecolor=facecolor)
    x = np.linspace(0.0, 1.0, 201)
    for k in range(3):
        ax.plot(x, np.sin(2 * np.pi * (x + k / 3)), label=f"component {k}")
    ax.set_xlabel("t / T [-]")
    ax.set_ylabel("force [N]")
    ax.set_title("A title wider than the axes would be with a long text")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


def grid_of_axes():
    # shared axes, per-axes titles, a super title and a super y label (the activations figure)
    fig, axes = plt.subplots(4, 2, figsize=(9, 8), sharex=True, sharey=True)
    x = np.linspace(0.0, 1.0, 201)
    for k, ax in enumerate(axes.ravel()):
        ax.plot(x, 0.5 + 0.5 * np.sin(2 * np.pi * x + k), label="activation a")
        ax.plot(x, 0.5 + 0.4 * np.cos(2 * np.pi * x + k), "--", label="excitation s")
        ax.set_title(f"muscle {k}", fontsize=9)
        ax.set_ylim(-0.05, 1.05)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("wingbeat phase t/T [-]")
    fig.supylabel("activation, excitation [-]")
    fig.suptitle("Activations and excitations, right wing")
    return fig
