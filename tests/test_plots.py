"""Figures: signs said on the axes, data not clipped silently, formats written whole."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_POLE, PAPER_TARGET
from ivsrc.viz import plots


@pytest.fixture(scope="module")
def run(two_link) -> ivsrc.SimulationResult:
    ctrl = ivsrc.IVSRC(two_link, np.array(PAPER_TARGET),
                       surfaces=ivsrc.surfaces_from_poles(PAPER_POLE, two_link.nv))
    return ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, np.zeros(2), 0.5)


def test_errors_are_q_minus_qd_and_deviations_q_minus_the_prediction(run):
    """errors_figure's top row is q - q_d (labelled so), its bottom row q - q_s*."""
    fig = plots.errors_figure([("r", run)])
    top, bottom = fig.axes[0], fig.axes[2]
    np.testing.assert_allclose(top.lines[0].get_ydata(),
                               np.degrees(run.theta[:, 0] - run.target[0]))
    np.testing.assert_allclose(bottom.lines[0].get_ydata(), np.degrees(run.deviation[:, 0]))
    assert top.get_ylabel() == "error q - q_d [deg]"
    assert bottom.get_ylabel() == "deviation q - q_s* [deg]"


def test_phase_portrait_uses_the_same_sign(run):
    """phase_figure plots q - q_d against its rate, as the axes say."""
    ax = plots.phase_figure([("r", run)]).axes[0]
    np.testing.assert_allclose(ax.lines[0].get_xdata(), np.degrees(run.theta[:, 0] - run.target[0]))
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees(run.v[:, 0]))
    assert ax.get_xlabel() == "error q - q_d [deg]"


def test_a_run_off_the_zoom_is_named_on_the_panel(run):
    """The reaching figure's zoom names a run that overshoots past it, with its extreme."""
    over = ivsrc.SimulationResult(**{**run.__dict__, "theta": run.theta + np.radians(30.0)
                                     * (run.t[:, None] > 0.4)})
    fig = plots.reaching_figure([("ok", run)], [("ok", run), ("over", over)], run, joint=1)
    notes = [t.get_text() for ax in fig.axes[1:] for t in ax.texts]
    assert any(n.startswith("over: off the axis (reaches") for n in notes), notes
    assert not any("ok:" in n for n in notes)


def test_a_deviation_above_the_log_axis_is_named(run):
    """deviation_grid_figure names a run whose deviation leaves the top of its axis."""
    big = ivsrc.SimulationResult(**{**run.__dict__, "theta_pred": run.theta_pred - 30.0})
    fig = plots.deviation_grid_figure({"c": [("big", big), ("fine", run)]})
    notes = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert notes and all(n.startswith("big: off the axis") for n in notes)


def test_torques_figure_draws_every_joints_torque(run):
    """torques_figure: one panel per joint holding that joint's tau."""
    fig = plots.torques_figure([("r", run)])
    for j, ax in enumerate(fig.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), run.tau[:, j])


@pytest.mark.parametrize("fmt, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"),
                                        ("pdf", b"%PDF")])
def test_save_figure_writes_each_format(run, tmp_path, fmt, magic):
    """save_figure writes PNG, SVG and PDF, each recognisable by its first bytes."""
    path = plots.save_figure(run.plot(), tmp_path / f"f.{fmt}", fmt=fmt, dpi=50)
    assert path.read_bytes().startswith(magic)


@pytest.mark.parametrize("kwargs, message", [({"fmt": "bmp"}, "fmt must be one of png, svg"),
                                             ({"dpi": 0}, "dpi must be an integer from 10"),
                                             ({"dpi": 72.5}, "dpi must be an integer"),
                                             ({"dpi": True}, "dpi must be an integer"),
                                             ({"fmt": "svg"}, r"suffix names \(png\)")])
def test_save_figure_refuses_a_bad_format_or_resolution(run, tmp_path, kwargs, message):
    """A format outside png/svg/pdf or a dpi outside 10-1200 is a ParameterError; no file."""
    with pytest.raises(ivsrc.ParameterError, match=message):
        plots.save_figure(run.plot(), tmp_path / "f.png", **kwargs)
    assert not list(tmp_path.iterdir())
