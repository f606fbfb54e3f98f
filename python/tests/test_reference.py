# simulate(problem, reference=...): a callable or arrays through the same minimum-snap spline
# as trajectory = "waypoints"; the survey's waypoints as arrays fly the problem's run bit for bit.
import numpy as np
import pytest

import ftstune
from conftest import SOURCE

SURVEY = str(SOURCE / "problems" / "waypoints-survey.toml")
WAYPOINTS = np.array([[0, 0, -2], [4, 0, -2], [4, 1.5, -2], [0, 1.5, -2], [0, 3, -2], [4, 3, -2], [4, 4.5, -2], [0, 4.5, -2]], float)
TIMES = np.array([0, 5, 7.5, 12.5, 15, 20, 22.5, 27.5])


def test_arrays_equal_the_waypoints_problem_bit_for_bit():
    p = ftstune.load(SURVEY)
    ref = ftstune.simulate(p)
    mine = ftstune.simulate(p, reference=(TIMES, WAYPOINTS))
    assert len(mine) == len(ref)
    for name in ("b", "b_d", "R", "f", "tau"):
        assert np.array_equal(getattr(mine, name), getattr(ref, name)), name
    # the record says which reference flew: the waypoints themselves
    traj = mine.summary["problem"]["trajectory"]
    assert mine.summary["problem"]["scenario"]["trajectory"] == "waypoints"
    assert np.array_equal(np.array(traj["waypoints"]), WAYPOINTS) and np.array_equal(np.array(traj["times"]), TIMES)


def test_a_callable_is_sampled_at_every_step_and_tracked():
    p = ftstune.load(SURVEY, set={"scenario.tf": 10.0})
    circle = lambda t: (np.cos(0.5 * t), np.sin(0.5 * t), -2.0)
    tr = ftstune.simulate(p, reference=circle)
    t = tr.t
    want = np.stack([np.cos(0.5 * t), np.sin(0.5 * t), np.full_like(t, -2.0)], axis=1)
    assert np.abs(tr.b_d - want).max() < 1e-12  # the spline passes every sample
    # natural ends: the velocity is the path's, from the first step to the last (not forced to rest)
    v_true = np.stack([-0.5 * np.sin(0.5 * t), 0.5 * np.cos(0.5 * t), 0 * t], axis=1)
    assert np.abs(tr.v_d - v_true).max() < 1e-6
    assert tr.summary["status"] == "ok" and tr.summary["max_thrust"] < 2 * 1.2 * 9.81
    assert np.linalg.norm(tr.b[-1] - tr.b_d[-1]) < 1e-2


def test_a_yaw_from_the_reference_turns_the_heading():
    p = ftstune.load(str(SOURCE / "problems" / "paper-helix-tuned.toml"), set={"scenario.tf": 8.0})
    psi = lambda t: 0.3 + 0.1 * t
    tr = ftstune.simulate(p, reference=lambda t: (0.4 * np.sin(t), 0.6 * np.cos(t), 0.0, psi(t)))
    heading = np.arctan2(tr.R_d[:, 1, 0], tr.R_d[:, 0, 0])
    # R_d e1 is b1c's part normal to b3d: its yaw is psi when b3d is near vertical
    assert np.abs(heading[-1] - psi(tr.t[-1])) < 0.05
    assert tr.summary["tracking"]["heading_error_final"] < 0.05


@pytest.mark.parametrize(
    "reference, message",
    [
        ((np.array([1.0, 2.0]), np.zeros((2, 3))), "t[0] must be 0"),
        ((np.array([0.0, 2.0, 1.0]), np.zeros((3, 3))), "increase strictly"),
        ((np.array([0.0, 1.0]), np.zeros((3, 3))), "shape (N, 3)"),
        ((np.array([0.0]), np.zeros((1, 3))), "at least 2 points"),
        ((np.array([0.0, 1.0]), np.array([[0, 0, 0], [np.nan, 0, 0]])), "not finite"),
        (lambda t: (t, 0.0), "(x, y, z) or (x, y, z, yaw)"),
        (lambda t: (t, 0.0, float("inf")), "not finite"),
        (lambda t: "abc", "of real numbers"),
        (lambda t: None, "of real numbers"),
        (lambda t: (1j, 0.0, 0.0), "of real numbers"),
        (lambda t: ("1", "2", "3"), "of real numbers"),
        (3.0, "a callable"),
    ],
)
def test_bad_references_are_refused(reference, message):
    p = ftstune.load(str(SOURCE / "problems" / "paper-helix-tuned.toml"), set={"scenario.tf": 1.0})
    with pytest.raises(ValueError, match=None) as e:
        ftstune.simulate(p, reference=reference)
    assert message in str(e.value)


def test_a_yaw_twice_is_refused():
    p = ftstune.load(SURVEY)
    with pytest.raises(ValueError) as e:
        ftstune.simulate(p, reference=(TIMES, WAYPOINTS, np.zeros(len(TIMES))))
    assert "give one" in str(e.value)
