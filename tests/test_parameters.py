"""Nominal vs true parameter sets: scaling and payloads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc

L, G = 0.23, 9.8


def mass_matrix(model: pin.Model, q: np.ndarray) -> np.ndarray:
    m = pin.crba(model, model.createData(), q)
    return np.triu(m) + np.triu(m, 1).T


def gravity(model: pin.Model, q: np.ndarray) -> np.ndarray:
    return pin.computeGeneralizedGravity(model, model.createData(), q)


Q = np.array([0.4, -1.1])


@settings(max_examples=25, deadline=None)
@given(e=st.floats(-0.9, 3.0))
def test_global_mass_error_scales_dynamics(two_link, e):
    """mass_scale = 1 + e scales M(q) and G(q) by exactly 1 + e (same centres of mass)."""
    true = ivsrc.build_model(two_link, ivsrc.ParameterSet.from_errors(mass_error=e))
    np.testing.assert_allclose(mass_matrix(true, Q), (1 + e) * mass_matrix(two_link.model, Q),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gravity(true, Q), (1 + e) * gravity(two_link.model, Q),
                               rtol=1e-12, atol=1e-14)


def test_tip_payload_adds_point_mass_gravity(two_link):
    """1 kg at the tip of link 2 adds m g l (C1 + C12) and m g l C12 to G."""
    true = ivsrc.build_model(two_link, ivsrc.ParameterSet.from_errors(payload=1.0))
    c1, c12 = np.cos(Q[0]), np.cos(Q.sum())
    extra = np.array([G * L * (c1 + c12), G * L * c12])
    np.testing.assert_allclose(gravity(true, Q) - gravity(two_link.model, Q), extra, atol=1e-12)


def test_tip_payload_adds_point_mass_inertia(two_link):
    """A point mass m at the tip adds m J^T J (J its position Jacobian) to M."""
    true = ivsrc.build_model(two_link, ivsrc.ParameterSet.from_errors(payload=1.0))
    c2 = np.cos(Q[1])
    extra = L**2 * np.array([[2 + 2 * c2, 1 + c2], [1 + c2, 1.0]])
    np.testing.assert_allclose(mass_matrix(true, Q) - mass_matrix(two_link.model, Q), extra,
                               atol=1e-12)


def test_payload_offset_moves_the_mass(two_link):
    """A payload at frame link2 with offset (0.23, 0, 0) equals one at the tip."""
    at_tip = ivsrc.ParameterSet(payloads=(ivsrc.Payload(1.0),))
    offset = ivsrc.ParameterSet(payloads=(ivsrc.Payload(1.0, "link2", (0.23, 0, 0)),))
    np.testing.assert_allclose(gravity(ivsrc.build_model(two_link, at_tip), Q),
                               gravity(ivsrc.build_model(two_link, offset), Q), atol=1e-12)


def test_link_scale_changes_only_that_link(two_link):
    """link_scales={'link2': 2} doubles link 2's mass and leaves link 1's."""
    true = ivsrc.build_model(two_link, ivsrc.ParameterSet(link_scales={"link2": 2.0}))
    assert true.inertias[1].mass == pytest.approx(0.782)
    assert true.inertias[2].mass == pytest.approx(2 * 0.782)
    by_joint = ivsrc.build_model(two_link, ivsrc.ParameterSet(link_scales={"joint2": 2.0}))
    assert by_joint.inertias[2].mass == pytest.approx(2 * 0.782)


def test_build_model_copies(two_link):
    """build_model never changes the robot's own model."""
    before = two_link.model.inertias[1].mass
    ivsrc.build_model(two_link, ivsrc.ParameterSet(mass_scale=3.0))
    assert two_link.model.inertias[1].mass == before


@pytest.mark.parametrize("e", [-1.0, -2.0, float("nan"), float("inf")])
def test_non_physical_mass_error_is_rejected(e):
    """mass_error <= -1 (or non-finite) would make masses non-positive."""
    with pytest.raises(ivsrc.ParameterError, match="mass_error must be"):
        ivsrc.ParameterSet.from_errors(mass_error=e)


def test_negative_payload_is_rejected():
    """A negative payload mass is rejected, naming the unit."""
    with pytest.raises(ivsrc.ParameterError, match=r"payload must be >= 0 \[kg\], got -1.0"):
        ivsrc.ParameterSet.from_errors(payload=-1.0)


def test_unknown_payload_frame_is_rejected(two_link):
    """A payload frame that is not in the model is named."""
    with pytest.raises(ivsrc.ParameterError, match="payload frame must be a frame"):
        ivsrc.build_model(two_link, ivsrc.ParameterSet.from_errors(payload=1.0,
                                                                   payload_frame="hand"))


def test_unknown_link_scale_is_rejected(two_link):
    """link_scales naming a missing link is an UnknownJointError."""
    with pytest.raises(ivsrc.UnknownJointError, match="'link9'"):
        ivsrc.build_model(two_link, ivsrc.ParameterSet(link_scales={"link9": 2.0}))


@pytest.mark.parametrize("field, attr", [("viscous", "damping"), ("coulomb", "friction"),
                                         ("armature", "armature")])
def test_joint_fields_set_the_model_and_broadcast(two_link, field, attr):
    """A number applies to every joint, a sequence per joint; None keeps the URDF's."""
    one = ivsrc.build_model(two_link, ivsrc.ParameterSet(**{field: 0.7}))
    each = ivsrc.build_model(two_link, ivsrc.ParameterSet(**{field: (0.1, 0.2)}))
    kept = ivsrc.build_model(two_link, ivsrc.ParameterSet())
    assert getattr(one, attr).tolist() == [0.7, 0.7]
    assert getattr(each, attr).tolist() == [0.1, 0.2]
    assert getattr(kept, attr).tolist() == getattr(two_link.model, attr).tolist()


@pytest.mark.parametrize("kwargs, error, match", [
    ({"viscous": -1.0}, ivsrc.ParameterError, "viscous must be >= 0"),
    ({"coulomb": [1.0, float("nan")]}, ivsrc.ParameterError, "coulomb must be finite"),
    ({"armature": "heavy"}, ivsrc.ParameterError, "armature must be None, a number"),
])
def test_bad_joint_fields_are_refused(kwargs, error, match):
    """Negative, non-finite or non-numeric friction and armature are refused by name."""
    with pytest.raises(error, match=match):
        ivsrc.ParameterSet(**kwargs)


def test_joint_field_of_the_wrong_length_is_refused_at_build(two_link):
    """Three viscous values on a two-joint arm: a ShapeError naming viscous."""
    with pytest.raises(ivsrc.ShapeError, match="viscous"):
        ivsrc.build_model(two_link, ivsrc.ParameterSet(viscous=(1.0, 2.0, 3.0)))


def test_friction_in_the_box_doubles_the_corners():
    """Friction up to a value: each mass/payload corner comes without it and with it."""
    plain = ivsrc.UncertaintySet(mass_error=0.1)
    boxed = ivsrc.UncertaintySet(mass_error=0.1, coulomb=1.0, viscous=0.5)
    labels = [label for label, _ in boxed.corners()]
    assert len(labels) == 2 * len(plain.corners())
    by_label = dict(boxed.corners())
    assert by_label["mass_error=+0.1 payload=0kg friction=max"].coulomb == 1.0
    assert by_label["mass_error=+0.1 payload=0kg friction=0"].viscous == 0.0
