"""save_figure's fallback (ibis_pin.outputs.files._tight_png), for figures with content beyond
their canvas: the tight box measured in one layout pass gives the very image of
``savefig(bbox_inches="tight")`` (issue 15). The crop of one drawing, the path every figure
inside its canvas takes, is tested in tests/test_figure_crop.py."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from ibis_pin.outputs.files import _tight_png, canvas_rgba, ink_box, save_figure  # noqa: E402


def _one_axes():
    fig, ax = plt.subplots(figsize=(7, 4))
    x = np.linspace(0.0, 1.0, 201)
    for k in range(3):
        ax.plot(x, np.sin(2 * np.pi * (x + k / 3)), label=f"component {k}")
    ax.set_xlabel("t / T [-]")
    ax.set_ylabel("force [N]")
    ax.set_title("A title wider than the axes would be with a long text")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


def _grid_of_axes():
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


@pytest.mark.parametrize("make", [_one_axes, _grid_of_axes])
def test_same_pixels_as_bbox_tight(make, tmp_path):
    # property: the same image size and pixels as matplotlib's bbox_inches="tight" at 120 dpi
    fig = make()
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
        expected = np.asarray(Image.open(io.BytesIO(buf.getvalue())))
        got = np.asarray(Image.open(io.BytesIO(_tight_png(fig, 120, None))))
    finally:
        plt.close(fig)
    assert got.shape == expected.shape
    np.testing.assert_array_equal(got, expected)


def _beyond_the_canvas():
    # a y label pushed left across the canvas edge (axes x = -0.16: 0.87 in left of the axes,
    # whose left is at 0.875 in) and a note centred on the bottom edge: ink on the canvas edge
    fig = _one_axes()
    fig.axes[0].yaxis.set_label_coords(-0.16, 0.5)
    fig.text(0.5, 0.0, "a note across the bottom edge", ha="center", va="center")
    return fig


def test_content_beyond_the_canvas_takes_the_tight_path(tmp_path):
    # property: ink on the canvas edge -> save_figure writes the bbox_inches="tight" image,
    # which keeps what lies beyond the canvas (the label's and the note's other halves)
    fig = _beyond_the_canvas()
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
        expected = np.asarray(Image.open(io.BytesIO(buf.getvalue())))
        got = np.asarray(Image.open(save_figure(fig, tmp_path / "figure.png")))
        canvas = canvas_rgba(fig, 120)
        box = fig.get_tightbbox()
    finally:
        plt.close(fig)
    assert ink_box(canvas, np.array([255.0, 255.0, 255.0, 255.0])) is None  # ink on the edge: no crop
    assert box.x0 < 0.0 and box.y0 < 0.0  # the figure's content does reach beyond the canvas
    np.testing.assert_array_equal(got, expected)
