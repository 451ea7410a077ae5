"""The reproduction of Section 3: the table's claims, the baselines, the files."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_TARGET
from ivsrc.control.baselines import (
    ComputedTorque,
    ConventionalSMC,
    PDGravity,
    first_order_rate_matching,
)
from ivsrc.paper.report import write_reproduction
from ivsrc.paper.reproduce import CASES, SURFACES, reproduce, settling_time

IVSRC_RUNS = ("IVSRC (paper gains)", "IVSRC (designed gains)")


#: The reproduction's progress calls, ``(done, total, label)``.
PROGRESS: list[tuple[int, int, str]] = []


@pytest.fixture(scope="module")
def reproduction():
    return reproduce(with_design=True, progress=lambda *call: PROGRESS.append(call))


def test_the_progress_total_is_known_from_the_first_step(reproduction):
    """Every progress call carries one total, steps count by one, and the last reaches it."""
    assert {total for _, total, _ in PROGRESS} == {len(PROGRESS)}
    assert [done for done, _, _ in PROGRESS] == list(range(1, len(PROGRESS) + 1))


def test_ivsrc_has_no_reaching_phase_and_no_overshoot(reproduction):
    """IVSRC: |s(0)| <= 1e-9 and no overshoot in every regulation scenario, both gains."""
    runs = [(k, r) for k, r in reproduction.results.items()
            if k[0] in IVSRC_RUNS and not k[1].startswith("tracking")]
    assert len(runs) == len(CASES) + len(SURFACES) + len(CASES)
    for key, r in runs:
        assert np.all(r.s0 <= 1e-9), key
        assert np.all(np.rad2deg(r.overshoot) <= 1e-6), key


def test_conventional_smc_has_reaching_phase(reproduction):
    """Conventional SMC: |s(0)| > 0 and >= 10x IVSRC's deviation from the prediction (case 1)."""
    smc = reproduction.results[("conventional SMC", "case 1")]
    ivs = reproduction.results[("IVSRC (paper gains)", "case 1")]
    assert np.all(smc.s0 > 0.1)
    assert np.max(smc.max_deviation) >= 10 * np.max(ivs.max_deviation)


def test_integral_smc_with_zero_start_overshoots(reproduction):
    """Integral SMC with X0(0) = 0 overshoots the target on at least one joint."""
    r = reproduction.results[("integral SMC, X0(0) = 0", "case 1")]
    assert np.max(np.rad2deg(r.overshoot)) > 1.0


def test_surfaces_settle_in_pole_order(reproduction):
    """Double poles -6, -8, -12 settle (2 %) in that order on both joints."""
    t = [settling_time(reproduction.results[("IVSRC (paper gains)", s)])
         for s in ("case 1", "surface 2", "surface 3")]
    assert np.all(t[0] > t[1]) and np.all(t[1] > t[2])


def test_designed_gains_meet_eps1_in_every_case(reproduction):
    """IVSRC with designed gains stays within 0.2 deg of the prediction in cases 1-3."""
    for case in CASES:
        r = reproduction.results[("IVSRC (designed gains)", case)]
        assert np.all(np.rad2deg(r.max_deviation) <= 0.2), case


@pytest.mark.slow
def test_files_are_written(reproduction, tmp_path):
    """results.json (strict JSON), results.md (one row per run) and the PNG figures."""
    paths = write_reproduction(reproduction, tmp_path / "out", dpi=50)
    names = {p.name for p in paths}
    for fig in ("fig3_position_errors.png", "fig4_phase.png", "fig5_torque_link1.png",
                "fig6_torque_link2.png", "fig7_surfaces.png", "fig8_surfaces_phase.png",
                "fig_deviation_all.png", "fig_reaching_overshoot.png"):
        assert fig in names
        assert (tmp_path / "out" / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((tmp_path / "out" / "results.json").read_text(),
                      parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    assert len(data["runs"]) == len(reproduction.results)
    md = (tmp_path / "out" / "results.md").read_text()
    assert md.count("\n| ") == len(reproduction.results)  # one row per run


def test_baselines_are_scored_against_their_own_nominal_loop(reproduction):
    """own ideal: IVSRC's is q_s*; a baseline's is its case-1 run (0 in case 1 itself)."""
    rows = {(r["controller"], r["scenario"]): r for r in reproduction.table()}
    res = reproduction.results
    for ctrl in ("conventional SMC", "PD + gravity", "computed torque"):
        assert rows[(ctrl, "case 1")]["max_deviation_own_ideal_deg"] == [0.0, 0.0]
        want = np.degrees(np.max(np.abs(res[(ctrl, "case 3")].theta
                                        - res[(ctrl, "case 1")].theta), axis=0))
        np.testing.assert_allclose(rows[(ctrl, "case 3")]["max_deviation_own_ideal_deg"], want)
    for case in CASES:
        row = rows[("IVSRC (paper gains)", case)]
        assert row["max_deviation_own_ideal_deg"] == row["max_deviation_deg"]
        assert row["own_ideal"] == "its prediction q_s*"


@pytest.mark.slow
def test_figures_carry_no_baked_title_and_results_md_has_every_caption(reproduction, tmp_path):
    """Captions go to results.md under each figure; the images themselves have no title."""
    from ivsrc.paper.figures import FIGURES

    for stem, (_caption, draw) in FIGURES.items():
        assert draw(reproduction)._suptitle is None, stem
    write_reproduction(reproduction, tmp_path / "o", fmt="svg", dpi=60)
    md = (tmp_path / "o" / "results.md").read_text()
    for stem, (caption, _) in FIGURES.items():
        assert f"![{stem}]({stem}.svg)\n\n{caption}\n" in md
        assert (tmp_path / "o" / f"{stem}.svg").read_bytes().startswith(b"<?xml")


def test_a_symlink_among_the_outputs_is_refused_before_anything_is_written(reproduction,
                                                                           tmp_path):
    """A symlink at one figure's name: OutputPathError, and nothing else lands in out."""
    out = tmp_path / "trap"
    out.mkdir()
    (out / "fig_tracking.svg").symlink_to(tmp_path / "victim")
    with pytest.raises(ivsrc.OutputPathError, match="fig_tracking.svg' is a symbolic link"):
        write_reproduction(reproduction, out, fmt="svg", dpi=50)
    assert [p.name for p in out.iterdir()] == ["fig_tracking.svg"]
    assert not (tmp_path / "victim").exists()


def test_unwritable_out_is_clear(reproduction, tmp_path):
    """An output folder under a file is an OutputPathError naming the parameter ``out``."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ivsrc.OutputPathError, match="out must be a writable folder"):
        write_reproduction(reproduction, blocker / "sub")


def test_rate_matching_equalizes_settling_time():
    """lambda = -ln(0.02)/t_s makes exp(-lambda t) settle when the double pole -6 does."""
    surface = ivsrc.IntegralSlidingSurface.from_double_pole(6.0)
    lam = first_order_rate_matching(surface)
    t = np.linspace(0, 3, 300001)
    e = (1 + 6 * t) * np.exp(-6 * t)
    t_s = t[np.flatnonzero(e > 0.02)[-1] + 1]
    assert np.exp(-lam * t_s) == pytest.approx(0.02, rel=1e-4)


def test_conventional_smc_surface_starts_at_lambda_e0(two_link):
    """s(0) = X2(0) + lambda X1(0): the reaching phase is built in."""
    ctrl = ConventionalSMC(two_link, [1.0, -0.5], lam=4.0)
    ctrl.reset(np.zeros(2), np.zeros(2))
    ctrl.step(0.0, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(ctrl.surface_values, [4.0, -2.0])


def test_pd_gravity_holds_the_target(two_link):
    """At the target and at rest, PD + gravity returns the gravity torque: an equilibrium."""
    import pinocchio as pin

    q = np.array([0.4, -0.3])
    ctrl = PDGravity(two_link, q, kp=5.0, kd=1.0)
    tau = ctrl.step(0.0, q, np.zeros(2))
    g = pin.computeGeneralizedGravity(two_link.model, two_link.model.createData(), q)
    np.testing.assert_allclose(tau, g, atol=1e-12)


def test_computed_torque_follows_double_pole_when_sampled_fast(two_link):
    """With the exact model and h = 0.1 ms, computed torque tracks e'' + 12 e' + 36 e = 0."""
    target = np.array(PAPER_TARGET)
    ctrl = ComputedTorque(two_link, target, kp=36.0, kd=12.0, h=1e-4)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0.0, 0.0], 1.0)
    pred = ivsrc.predict_trajectory(ivsrc.surfaces_from_poles(6, 2), [0, 0], target, res.t)
    assert np.max(np.abs(res.theta - pred.theta)) < np.deg2rad(0.03)


def test_tracking_scenario_holds_the_prediction_and_the_baselines_report_theirs(reproduction):
    """Tracking, case 1: IVSRC within 0.02 deg of q_s*; every tracker reports max |q - q_d|."""
    ivsrc_run = reproduction.results[("IVSRC (paper gains)", "tracking, case 1")]
    assert np.all(np.rad2deg(ivsrc_run.max_deviation) < 0.02)
    rows = [r for r in reproduction.table() if r["scenario"].startswith("tracking")]
    assert {r["controller"] for r in rows} == {"IVSRC (paper gains)", "computed torque",
                                              "PD + gravity"}
    assert all(len(r["max_tracking_error_deg"]) == 2 for r in rows)
