import functools

import matplotlib
import numpy as np
import pytest

import graspkit.explorers as explorers
from graspkit.explorers import GRAVITY, cone_explorer, grasp_explorer

matplotlib.use("Agg")  # no window: switch before any figure is made


# Stand-ins for the student's functions: small, and wrong where a test needs them to be.
def inscribed(mu, n):
    t = 2 * np.pi * np.arange(n) / n
    return np.vstack([mu * np.cos(t), mu * np.sin(t), np.ones(n)])


def circumscribed(mu, n):
    return inscribed(mu / np.cos(np.pi / n), n)


def soft(mu, gamma, n):
    edges = inscribed(mu, n)
    return np.vstack([np.hstack([edges, edges]), gamma * np.r_[np.ones(n), -np.ones(n)]])


def unwritten(name):
    """A stand-in for an exercise not done yet, named like the student's function."""

    def function(*args):
        raise NotImplementedError

    function.__name__ = name
    return function


def figure_text(explorer):
    return "\n".join(text.get_text() for text in explorer.figure.texts)


def test_cone_explorer_follows_its_sliders():
    explorer = cone_explorer(inscribed)
    assert sorted(explorer.controls) == ["mu", "n"]
    first_png, first = explorer.png, explorer.message
    assert first.startswith("pyramid_edges(mu, 6): 6 edges")
    assert "outside" not in first
    explorer.controls["n"].value = 9  # as the slider would
    assert explorer.updates == 2
    assert explorer.message.startswith("pyramid_edges(mu, 9): 9 edges")
    assert explorer.png != first_png and explorer.png.startswith(b"\x89PNG")
    assert "9 edges" in explorer.status.value and "9 edges" in figure_text(explorer)
    titles = [ax.get_title() for ax in explorer.figure.axes]
    assert "Cone of mu = 0.50" in titles
    explorer.set(mu=1.0)
    assert "Cone of mu = 1.00" in [ax.get_title() for ax in explorer.figure.axes]


def test_cone_explorer_shows_a_circumscribed_pyramid_for_what_it_is():
    explorer = cone_explorer(circumscribed, n=4)
    assert "4 of the tips lie outside the circle" in explorer.message


def test_cone_explorer_with_soft_fingers_has_a_torsion_slider():
    explorer = cone_explorer(inscribed, soft, gamma=0.2)
    assert sorted(explorer.controls) == ["gamma", "mu", "n"]
    assert len(explorer.figure.axes) == 3
    assert "torsion f4/f3 from -0.20 to 0.20" in explorer.message
    explorer.controls["gamma"].value = 0.3
    assert "torsion f4/f3 from -0.30 to 0.30" in explorer.message


def test_cone_explorer_survives_unwritten_and_misshapen_answers():
    explorer = cone_explorer(unwritten("pyramid_edges"), unwritten("soft_finger_edges"))
    assert explorer.message.splitlines() == [
        "pyramid_edges raised NotImplementedError (write it in its exercise first)",
        "soft_finger_edges raised NotImplementedError (write it in its exercise first)",
    ]
    assert explorer.png.startswith(b"\x89PNG")  # the exact cone is still drawn
    transposed = cone_explorer(lambda mu, n: inscribed(mu, n).T)
    assert transposed.message == (
        "pyramid_edges returned an array of shape (6, 3); the figure needs the edges as "
        "the columns of a 3 x m array"
    )
    failing = cone_explorer(lambda mu, n: 1 / 0)
    assert failing.message == "pyramid_edges raised ZeroDivisionError: division by zero"


def test_set_moves_several_sliders_and_redraws_once():
    explorer = cone_explorer(inscribed)
    explorer.set(mu=0.3, n=5)
    assert explorer.updates == 2 and explorer.values == {"mu": 0.3, "n": 5}
    with pytest.raises(KeyError, match="no slider named"):
        explorer.set(gamma=0.1)


def test_display_shows_sliders_then_a_figure_that_slider_moves_replace(monkeypatch):
    shown, updates = [], []

    class Handle:
        def update(self, obj):
            updates.append(obj)

    def fake_display(obj, display_id=False):
        shown.append(obj)
        return Handle() if display_id else None

    monkeypatch.setattr(explorers, "display", fake_display)
    explorer = cone_explorer(inscribed)
    explorer._ipython_display_()
    assert shown[0] is explorer.widget
    assert shown[1].data == explorer.png and shown[1].format == "png"
    explorer.controls["mu"].value = 0.9
    assert len(updates) == 1 and updates[0].data == explorer.png != shown[1].data


class Grasp:
    """Stand-ins for the grasp functions; they record what they are called with."""

    def __init__(self):
        self.frames = None

    def grasp_map_of(self, frames):
        self.frames = frames
        rng = np.random.default_rng(0)
        return rng.standard_normal((6, 8)) + sum(np.sum(p) for _, p in frames)

    def is_force_closure(self, G, mu, gamma):
        return bool(np.linalg.matrix_rank(G) == 6 and mu > 0.4)

    def two_finger_test(self, frames, mu):
        (R1, p1), (R2, p2) = frames
        line = (p2 - p1) / np.linalg.norm(p2 - p1)
        return bool(np.arccos(line @ R1[:, 2]) < np.arctan(mu))

    def min_norm_forces(self, G, w, mu, gamma):
        if mu < 0.2:
            raise ValueError("no contact forces in the cones balance the wrench (infeasible)")
        return np.linalg.lstsq(G, -np.asarray(w), rcond=None)[0]


def test_grasp_explorer_places_the_contacts_from_the_sliders():
    grasp = Grasp()
    explorer = grasp_explorer(grasp.grasp_map_of)
    (R1, p1), (R2, p2) = grasp.frames
    np.testing.assert_allclose(p1, [0, -1, 0])
    np.testing.assert_allclose(p2, [0, 1, 0])
    np.testing.assert_allclose(R1[:, 2], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(R2[:, 2], [0, -1, 0], atol=1e-12)
    explorer.set(x1=0.5, z1=-0.25, tilt1=30.0)
    (R1, p1), _ = grasp.frames
    np.testing.assert_allclose(p1, [0.5, -1, -0.25])
    np.testing.assert_allclose(R1[:, 2], [0, np.cos(np.pi / 6), np.sin(np.pi / 6)], atol=1e-12)
    assert np.isclose(np.linalg.det(R1), 1.0)


def test_grasp_explorer_tilts_each_normal_about_its_own_axis():
    grasp = Grasp()
    explorer = grasp_explorer(grasp.grasp_map_of)
    explorer.set(tilt1=30.0, axis1=0.0, tilt2=30.0, axis2=90.0)
    (R1, _), (R2, _) = grasp.frames
    half = np.sin(np.pi / 6), np.cos(np.pi / 6)
    np.testing.assert_allclose(R1[:, 2], [0, half[1], half[0]], atol=1e-12)  # about x
    np.testing.assert_allclose(R2[:, 2], [half[0], -half[1], 0], atol=1e-12)  # about z
    for R, _ in grasp.frames:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(R), 1.0)
    # skew: the two normals and the segment between the contacts span all of R^3
    segment = grasp.frames[1][1] - grasp.frames[0][1]
    assert abs(np.linalg.det(np.column_stack([R1[:, 2], R2[:, 2], segment]))) > 0.1
    np.testing.assert_allclose(explorers.tilt_axis(45.0), [np.sqrt(0.5), 0, np.sqrt(0.5)])


def test_grasp_explorer_updates_its_verdicts():
    grasp = Grasp()
    explorer = grasp_explorer(
        grasp.grasp_map_of, grasp.is_force_closure, grasp.two_finger_test, grasp.min_norm_forces
    )
    lines = explorer.message.splitlines()
    assert lines[0] == "force closure by the LP test (pyramids): yes"
    assert lines[1] == "the two-finger condition (sufficient): yes"
    assert lines[2].startswith("minimum-norm contact forces: |f| = ")
    assert "|G f + w| = " in lines[2]
    before = explorer.png
    explorer.controls["tilt1"].value = 40.0
    assert explorer.message.splitlines()[1] == "the two-finger condition (sufficient): no"
    assert explorer.png != before
    explorer.controls["mu"].value = 0.1
    lines = explorer.message.splitlines()
    assert lines[0] == "force closure by the LP test (pyramids): no"
    assert lines[2] == (
        "min_norm_forces raised ValueError: no contact forces in the cones balance the "
        "wrench (infeasible)"
    )
    assert lines[2] in figure_text(explorer) and "infeasible" in explorer.status.value


def test_grasp_explorer_survives_unwritten_and_misshapen_answers():
    explorer = grasp_explorer(
        *map(unwritten, ["grasp_map_of", "is_force_closure", "two_finger_test", "min_norm"])
    )
    assert explorer.message.splitlines() == [
        "grasp_map_of raised NotImplementedError (write it in its exercise first)",
        "force closure by the LP test (pyramids): needs the grasp map",
        "two_finger_test raised NotImplementedError (write it in its exercise first)",
        "minimum-norm contact forces: need the grasp map",
    ]
    narrow = grasp_explorer(lambda frames: np.zeros((6, 4)), None, lambda f, mu: "yes")
    assert narrow.message.splitlines()[:3] == [
        "grasp_map_of returned shape (6, 4); expected 6 x 8",
        "force closure by the LP test (pyramids): needs the grasp map",
        "two_finger_test returned a str; expected True or False",
    ]
    absent = grasp_explorer(Grasp().grasp_map_of)
    assert absent.message.splitlines() == [
        "is_force_closure: not given",
        "two_finger_test: not given",
        "min_norm_forces: not given",
    ]


def test_grasp_explorer_passes_gamma_to_the_exact_test():
    seen = []

    def exact(G, mu, gamma):
        seen.append((mu, gamma))
        return gamma > 0.05

    explorer = grasp_explorer(Grasp().grasp_map_of, exact_test=exact, gamma=0.1)
    assert explorer.message.splitlines()[1] == "force closure by the exact cones: yes"
    explorer.set(gamma=0.02, mu=0.7)
    assert explorer.message.splitlines()[1] == "force closure by the exact cones: no"
    assert seen == [(0.5, 0.1), (0.7, 0.02)]


def test_failures_name_the_function_a_lambda_called():
    def min_norm_contact_forces(G, w, mu, gamma, n):
        raise NotImplementedError

    explorer = grasp_explorer(
        Grasp().grasp_map_of,
        min_norm_forces=lambda G, w, mu, gamma: min_norm_contact_forces(G, w, mu, gamma, 8),
    )
    assert explorer.message.splitlines()[-1] == (
        "min_norm_contact_forces raised NotImplementedError (write it in its exercise first)"
    )
    wrong = grasp_explorer(Grasp().grasp_map_of, two_finger_test=lambda frames, mu: 1 / 0)
    assert "two_finger_test raised ZeroDivisionError" in wrong.message


def test_grasp_explorer_checks_its_wrench():
    assert len(GRAVITY) == 6
    with pytest.raises(ValueError, match="wrench"):
        grasp_explorer(Grasp().grasp_map_of, wrench=(0, 0, -1))


def test_failures_of_a_partial_name_the_function_it_wraps():
    def two_soft_finger_force_closure(frames, mu, strict):
        raise ValueError("frames: expected two contacts")

    explorer = grasp_explorer(
        Grasp().grasp_map_of,
        two_finger_test=functools.partial(two_soft_finger_force_closure, strict=True),
    )
    assert explorer.message.splitlines()[1] == (
        "two_soft_finger_force_closure raised ValueError: frames: expected two contacts"
    )


def _exact_closure(G, mu, gamma):
    """Force closure with the round cones: rank G = 6 and an SOCP margin t* > 0."""
    import cvxpy as cp

    k = G.shape[1] // 4
    f, t = cp.Variable((4, k)), cp.Variable()
    constraints = [G @ cp.vec(f, order="F") == 0, cp.sum(f[2]) <= 1]
    for i in range(k):
        constraints.append(cp.norm(f[:2, i]) <= mu * f[2, i] - t)
        constraints.append(cp.abs(f[3, i]) <= gamma * f[2, i] - t)
    cp.Problem(cp.Maximize(t), constraints).solve(solver=cp.CLARABEL)
    return bool(np.linalg.matrix_rank(G) == 6 and t.value > 1e-7)


def _soft_grasp_map(frames):
    from graspkit.spatial import adjoint, inverse_transform, transform_from

    basis = np.eye(6)[:, [0, 1, 2, 5]]
    blocks = [adjoint(inverse_transform(transform_from(R, p))).T @ basis for R, p in frames]
    return np.hstack(blocks)


def _segment_condition(frames, mu):
    (R1, p1), (R2, p2) = frames
    line = (p2 - p1) / np.linalg.norm(p2 - p1)
    angles = np.arccos(line @ R1[:, 2]), np.arccos(-line @ R2[:, 2])
    return bool(max(angles) < np.arctan(mu))


def test_skew_tilts_show_the_band_the_notebook_describes():
    # 05 says: at 27 deg about x (C1) and about z (C2), mu = 0.5, gamma = 0.1, the
    # condition says no and the exact cones yes; at 28 deg, or about one axis, both no.
    explorer = grasp_explorer(
        _soft_grasp_map, two_finger_test=_segment_condition, exact_test=_exact_closure
    )
    verdicts = {}
    for tilt, axis2 in [(26.0, 90.0), (27.0, 90.0), (28.0, 90.0), (27.0, 0.0)]:
        explorer.set(tilt1=tilt, axis1=0.0, tilt2=tilt, axis2=axis2)
        verdicts[tilt, axis2] = explorer.message.splitlines()[1:3]
    yes = "force closure by the exact cones: yes"
    no = "force closure by the exact cones: no"
    inside = "the two-finger condition (sufficient): yes"
    outside = "the two-finger condition (sufficient): no"
    assert verdicts[26.0, 90.0] == [yes, inside]
    assert verdicts[27.0, 90.0] == [yes, outside]
    assert verdicts[28.0, 90.0] == [no, outside]
    assert verdicts[27.0, 0.0] == [no, outside]
    explorer.set(gamma=0.2, tilt1=28.0, tilt2=28.0, axis2=90.0)
    assert explorer.message.splitlines()[1:3] == [yes, outside]
