"""``ivsrc.cli.order``: the permutation between ``--joints`` as given and the model's order."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from ivsrc.cli.order import JointOrder

MODEL = ("a", "b", "c")


@given(st.permutations(list(range(5))))
def test_to_given_undoes_to_model(perm):
    """Reading values in the given order and writing them back returns them unchanged."""
    model = [f"j{i}" for i in range(5)]
    order = JointOrder([model[i] for i in perm], model)
    values = [10 * i for i in range(5)]
    assert order.to_given(order.to_model(values)) == values


def test_values_land_on_their_joint():
    """The value given for a joint reaches that joint in model order."""
    order = JointOrder(["c", "a", "b"], MODEL)
    assert order.to_model([3.0, 1.0, 2.0]) == [1.0, 2.0, 3.0]
    assert order.to_given(["A", "B", "C"]) == ["C", "A", "B"]


def test_broadcast_values_are_left_alone():
    """One value for every joint (or a wrong length, left for validation) is not permuted."""
    order = JointOrder(["c", "a", "b"], MODEL)
    assert order.to_model([5.0]) == [5.0] and order.to_model([1.0, 2.0]) == [1.0, 2.0]
    assert order.to_model([3.0, 1.0, 2.0]) == [1.0, 2.0, 3.0]


def test_the_recorded_scenario_is_left_in_the_models_order():
    """A document's scenario is the run itself: it keeps the model's order, to run again."""
    order = JointOrder(["c", "a", "b"], MODEL)
    out = order.document({"kx1": [1, 2, 3], "scenario": {"controller": {"kx1": [1, 2, 3]}}})
    assert out["kx1"] == [3, 1, 2] and out["scenario"] == {"controller": {"kx1": [1, 2, 3]}}


def test_document_permutes_named_keys_only():
    """Per-joint keys permute; a list of the same length under another key (corners) does not."""
    order = JointOrder(["c", "a", "b"], MODEL)
    doc = {"joint_names": list(MODEL), "corners": ["x", "y", "z"],
           "max_deviation_deg": {"x": [1, 2, 3]}, "settings": {"kx1": [1, 2, 3], "h": 0.001},
           "sampled_loop": {"worst_q": [1, 2, 3]}}
    out = order.document(doc)
    assert out["joint_names"] == ["c", "a", "b"] and out["corners"] == ["x", "y", "z"]
    assert out["max_deviation_deg"] == {"x": [3, 1, 2]}
    assert out["settings"] == {"kx1": [3, 1, 2], "h": 0.001}
    assert out["sampled_loop"]["worst_q"] == [1, 2, 3]  # a configuration, in model order
    assert out["model_joint_names"] == list(MODEL)


def test_records_and_matrices():
    """Per-joint records reorder; a noise-gain matrix permutes both axes, a margin does not."""
    order = JointOrder(["b", "a"], ("a", "b"))
    doc = {"joints": [{"name": "a", "position": {"ratio": 1}}, {"name": "b", "position": {}}],
           "noise_gain": {"position": [[1, 2], [3, 4]]}}
    out = order.document(doc)
    assert [j["name"] for j in out["joints"]] == ["b", "a"]
    assert out["joints"][1]["position"] == {"ratio": 1}
    assert out["noise_gain"]["position"] == [[4, 3], [2, 1]]


def test_same_order_is_identity():
    """Joints given in the model's order change nothing and add no key."""
    order = JointOrder(MODEL, MODEL)
    doc = {"joint_names": list(MODEL), "kx1": [1, 2, 3]}
    assert order.identity and order.document(doc) == doc


def test_the_verification_and_the_damping_lag_are_in_the_given_order():
    """A design's verification (worst draw, largest deviations) and the lag permute too."""
    order = JointOrder(["c", "a", "b"], MODEL)
    doc = {"verification": {"worst_deviation_deg": [1, 2, 3], "worst_torque_noise": [4, 5, 6],
                            "largest_deviation_deg": [7, 8, 9], "draws": 3},
           "sampled_loop": {"damping_lag": [0.1, 0.2, 0.3]}}
    out = order.document(doc)
    assert out["verification"] == {"worst_deviation_deg": [3, 1, 2],
                                   "worst_torque_noise": [6, 4, 5],
                                   "largest_deviation_deg": [9, 7, 8], "draws": 3}
    assert out["sampled_loop"]["damping_lag"] == [0.3, 0.1, 0.2]
