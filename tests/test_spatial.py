import subprocess
import sys

import numpy as np
import pytest
import sympy

from graspkit import spatial
from graspkit.spatial import (
    FORCE,
    TORQUE,
    adjoint,
    check_rotation,
    check_transform,
    hat,
    inverse_transform,
    is_rotation,
    is_transform,
    random_rotation,
    random_transform,
    rotation_about,
    rotation_and_translation,
    transform_from,
    vee,
)

SEEDS = range(20)


def twist_hat(xi):
    """The 4 x 4 matrix of the twist xi = (v, omega)."""
    out = np.zeros((4, 4))
    out[:3, :3] = hat(xi[3:])
    out[:3, 3] = xi[:3]
    return out


# --- hat and vee ------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_hat_is_the_cross_product_and_vee_inverts_it(seed):
    rng = np.random.default_rng(seed)
    p, q = rng.normal(size=(2, 3))
    np.testing.assert_allclose(hat(p) @ q, np.cross(p, q), atol=1e-12)
    np.testing.assert_allclose(hat(p).T, -hat(p))
    np.testing.assert_allclose(vee(hat(p)), p)


def test_hat_and_vee_return_float_arrays():
    assert hat([1, 2, 3]).dtype == np.float64
    assert vee(hat([1, 2, 3])).shape == (3,)


def test_hat_rejects_bad_vectors():
    with pytest.raises(ValueError, match=r"p: expected a vector of length 3, got shape \(2,\)"):
        hat([1, 2])
    with pytest.raises(ValueError, match="p: expected finite numbers, got NaN or infinity"):
        hat([1, np.nan, 0])
    with pytest.raises(ValueError, match=r"p: expected a 1-D vector, got shape \(3, 3\)"):
        hat(np.eye(3))


def test_vee_rejects_non_skew_and_bad_shapes():
    with pytest.raises(ValueError, match=r"S: expected a skew-symmetric matrix \(S\^T = -S\)"):
        vee(np.eye(3))
    with pytest.raises(ValueError, match=r"S: expected a matrix of shape \(3, 3\)"):
        vee(np.zeros((2, 2)))


# --- rotations --------------------------------------------------------------------------


def test_rotation_about_named_axes_follows_the_right_hand_rule():
    quarter = np.pi / 2
    np.testing.assert_allclose(rotation_about("z", quarter) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rotation_about("x", quarter) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rotation_about("y", quarter) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


@pytest.mark.parametrize("seed", SEEDS)
def test_rotation_about_a_vector_axis(seed):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3) * 3.0
    a, b = rng.uniform(-np.pi, np.pi, 2)
    R = rotation_about(axis, a)
    assert is_rotation(R)
    np.testing.assert_allclose(R @ axis, axis, atol=1e-12)
    np.testing.assert_allclose(R @ rotation_about(axis, b), rotation_about(axis, a + b), atol=1e-12)
    for name, e in zip("xyz", np.eye(3), strict=True):
        np.testing.assert_allclose(rotation_about(e, a), rotation_about(name, a), atol=1e-15)


def test_rotation_about_rejects_bad_input():
    with pytest.raises(ValueError, match="axis: expected 'x', 'y', 'z' or a 3-vector, got 'X'"):
        rotation_about("X", 1.0)
    with pytest.raises(ValueError, match="axis: expected a nonzero 3-vector, got norm 0.0"):
        rotation_about([0, 0, 0], 1.0)
    with pytest.raises(ValueError, match=r"angle: expected a scalar, got shape \(2,\)"):
        rotation_about("z", [1.0, 2.0])
    with pytest.raises(ValueError, match="angle: expected finite numbers"):
        rotation_about("z", np.inf)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_rotation_is_a_rotation_and_reproducible(seed):
    R = random_rotation(seed)
    assert is_rotation(R)
    np.testing.assert_array_equal(R, random_rotation(np.random.default_rng(seed)))


def test_random_rotation_rejects_bad_rng():
    with pytest.raises(TypeError, match="rng: expected a numpy Generator, an integer seed or None"):
        random_rotation("seed")
    with pytest.raises(ValueError, match="rng: expected a non-negative integer seed, got -1"):
        random_rotation(-1)


def test_check_rotation_returns_a_float_copy():
    R = np.eye(3, dtype=int)
    checked = check_rotation(R)
    assert checked.dtype == np.float64
    checked[0, 0] = 5.0
    assert R[0, 0] == 1


def test_check_rotation_messages():
    with pytest.raises(
        ValueError, match=r"^R: expected a rotation \(orthonormal, det \+1\), got det -1\.0$"
    ):
        check_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match=r"got det 8\.0 and max \|R\^T R - I\| = 3$"):
        check_rotation(2 * np.eye(3))
    with pytest.raises(
        ValueError, match=r"R: expected a matrix of shape \(3, 3\), got shape \(2, 2\)"
    ):
        check_rotation(np.eye(2))
    with pytest.raises(ValueError, match="R_oc: expected finite numbers"):
        check_rotation(np.full((3, 3), np.nan), name="R_oc")


def test_check_rotation_tolerance():
    R = np.round(rotation_about("z", 0.3), 4)
    assert not is_rotation(R)
    assert is_rotation(R, atol=1e-3)


@pytest.mark.parametrize(
    "value", [None, "eye", np.eye(2), -np.eye(3), np.full((3, 3), np.nan), [[1, 2, 3]], object()]
)
def test_is_rotation_never_raises(value):
    assert is_rotation(value) is False


# --- transforms -------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_transform_round_trips_and_inverse(seed):
    rng = np.random.default_rng(seed)
    R, p = random_rotation(rng), rng.normal(size=3)
    g = transform_from(R, p)
    R2, p2 = rotation_and_translation(g)
    np.testing.assert_array_equal(R2, R)
    np.testing.assert_array_equal(p2, p)
    np.testing.assert_allclose(inverse_transform(g) @ g, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(g @ inverse_transform(g), np.eye(4), atol=1e-12)
    q_b = rng.normal(size=3)
    np.testing.assert_allclose((g @ np.append(q_b, 1))[:3], R @ q_b + p)


def test_random_transform_is_a_transform_within_scale():
    g = random_transform(3, scale=0.1)
    assert is_transform(g)
    assert np.all(np.abs(g[:3, 3]) <= 0.1)
    with pytest.raises(ValueError, match="scale: expected a non-negative scalar"):
        random_transform(0, scale=-1.0)


def test_check_transform_messages():
    bad_bottom = np.eye(4)
    bad_bottom[3, 2] = 1.0
    with pytest.raises(
        ValueError,
        match=r"g: expected a 4x4 homogeneous transform with bottom row \(0, 0, 0, 1\), "
        r"got bottom row \(0, 0, 1, 1\)",
    ):
        check_transform(bad_bottom)
    with pytest.raises(
        ValueError,
        match=r"g_oc: expected a 4x4 homogeneous transform whose top-left block is "
        r"a rotation \(orthonormal, det \+1\), got det -1\.0",
    ):
        check_transform(np.diag([1.0, -1.0, 1.0, 1.0]), name="g_oc")
    with pytest.raises(
        ValueError, match=r"g: expected a matrix of shape \(4, 4\), got shape \(3, 3\)"
    ):
        adjoint(np.eye(3))
    with pytest.raises(ValueError, match="g: expected finite numbers"):
        inverse_transform(np.full((4, 4), np.inf))
    assert not is_transform(bad_bottom)


def test_transform_from_names_its_arguments():
    with pytest.raises(ValueError, match=r"R: expected a rotation"):
        transform_from(-np.eye(3), [0, 0, 0])
    with pytest.raises(ValueError, match=r"p: expected a vector of length 3"):
        transform_from(np.eye(3), [0, 0])


# --- adjoint ----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_adjoint_blocks(seed):
    g = random_transform(seed)
    R, p = rotation_and_translation(g)
    Ad = adjoint(g)
    np.testing.assert_array_equal(Ad[FORCE, FORCE], R)
    np.testing.assert_array_equal(Ad[TORQUE, TORQUE], R)
    np.testing.assert_array_equal(Ad[TORQUE, FORCE], np.zeros((3, 3)))
    np.testing.assert_allclose(Ad[FORCE, TORQUE], hat(p) @ R)


@pytest.mark.parametrize("seed", SEEDS)
def test_adjoint_is_a_homomorphism(seed):
    rng = np.random.default_rng(seed)
    g1, g2 = random_transform(rng), random_transform(rng)
    np.testing.assert_allclose(adjoint(g1 @ g2), adjoint(g1) @ adjoint(g2), atol=1e-12)
    np.testing.assert_allclose(
        adjoint(inverse_transform(g1)), np.linalg.inv(adjoint(g1)), atol=1e-10
    )
    np.testing.assert_allclose(adjoint(np.eye(4)), np.eye(6))


@pytest.mark.parametrize("seed", SEEDS)
def test_adjoint_moves_twists_in_v_omega_order(seed):
    rng = np.random.default_rng(seed)
    g, xi = random_transform(rng), rng.normal(size=6)
    np.testing.assert_allclose(
        twist_hat(adjoint(g) @ xi), g @ twist_hat(xi) @ inverse_transform(g), atol=1e-12
    )


def test_named_slices():
    assert (FORCE, TORQUE) == (slice(0, 3), slice(3, 6))
    assert list(np.arange(6)[TORQUE]) == [3, 4, 5]


# --- symbols ----------------------------------------------------------------------------

x, y, z, t = sympy.symbols("x y z t", real=True)
a, b, c = sympy.symbols("a b c", real=True)


def evaluate(matrix, values):
    return np.array(matrix.subs(values).evalf(), dtype=float)


def test_symbolic_hat_and_vee():
    S = hat([x, y, z])
    assert isinstance(S, sympy.MatrixBase)
    assert S == sympy.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    assert vee(S) == sympy.Matrix([x, y, z])
    assert hat(sympy.Matrix([[x, y, z]])) == S  # a row vector works too
    assert sympy.simplify(
        S * sympy.Matrix([a, b, c]) - sympy.Matrix([x, y, z]).cross(sympy.Matrix([a, b, c]))
    ) == sympy.zeros(3, 1)


def test_symbolic_path_is_exact():
    R = rotation_about("z", t)
    assert R == sympy.Matrix(
        [[sympy.cos(t), -sympy.sin(t), 0], [sympy.sin(t), sympy.cos(t), 0], [0, 0, 1]]
    )
    g = transform_from(np.eye(3), [a, 1.0, 0.5])  # numbers and symbols mixed
    assert isinstance(g, sympy.MatrixBase)
    assert g[:3, :3] == sympy.eye(3)  # whole floats became exact integers
    assert g[1, 3] == 1 and isinstance(g[1, 3], sympy.Integer)


def test_symbolic_rotation_checks():
    assert check_rotation(rotation_about([1, 1, 0], t)) is not None
    assert is_rotation(rotation_about("y", t))
    with pytest.raises(
        ValueError, match=r"R: expected a rotation \(orthonormal, det \+1\), got det -1$"
    ):
        check_rotation(sympy.diag(1, 1, -1))
    with pytest.raises(ValueError, match=r"got det 8 and R\^T R != I"):
        check_rotation(2 * sympy.eye(3))
    with pytest.raises(ValueError, match="expected a skew-symmetric matrix"):
        vee(sympy.diag(x, 0, 0) + sympy.eye(3))
    undecidable = sympy.Matrix(3, 3, sympy.symbols("r0:9"))
    assert is_rotation(undecidable)  # documented: accepted when sympy cannot decide
    with pytest.raises(ValueError, match="p: expected finite numbers, got NaN or infinity"):
        hat(sympy.Matrix([sympy.oo, 0, 0]))
    with pytest.raises(ValueError, match=r"p: expected a vector of length 3 \(column or row\)"):
        hat(sympy.Matrix([x, y]))
    with pytest.raises(
        ValueError, match=r"g: expected a 4x4 homogeneous transform with bottom row"
    ):
        check_transform(sympy.diag(1, 1, 1, 2))


@pytest.mark.parametrize("seed", range(5))
def test_symbolic_results_agree_with_numbers(seed):
    rng = np.random.default_rng(seed)
    values = dict(zip((t, a, b, c), rng.uniform(-2, 2, 4), strict=True))
    axis = rng.integers(-3, 4, size=3) + [0, 0, 5]  # exact, nonzero: keeps sympy fast
    R_num = rotation_about(axis, values[t])
    p_num = np.array([values[a], values[b], values[c]])
    g_num = transform_from(R_num, p_num)

    g_sym = transform_from(rotation_about(axis, t), [a, b, c])
    assert isinstance(g_sym, sympy.MatrixBase)
    np.testing.assert_allclose(evaluate(g_sym, values), g_num, atol=1e-12)
    np.testing.assert_allclose(evaluate(adjoint(g_sym), values), adjoint(g_num), atol=1e-12)
    np.testing.assert_allclose(
        evaluate(inverse_transform(g_sym), values), inverse_transform(g_num), atol=1e-12
    )
    np.testing.assert_allclose(evaluate(hat([a, b, c]), values), hat(p_num))
    R_sym, p_sym = rotation_and_translation(g_sym)
    assert p_sym.shape == (3, 1)
    np.testing.assert_allclose(evaluate(vee(hat(p_sym)), values).ravel(), p_num)


def test_symbolic_path_tolerates_float_round_off():
    rounded = sympy.Matrix(np.round(rotation_about("z", 0.3), 8))
    assert is_rotation(rounded)
    assert not is_rotation(sympy.Matrix(np.round(rotation_about("z", 0.3), 3)))
    R = rotation_about([0.3, -1.2, 0.4], t)  # float axis, symbolic angle
    np.testing.assert_allclose(
        evaluate(adjoint(transform_from(R, [a, 0, 0])), {t: 0.7, a: 2.0}),
        adjoint(transform_from(rotation_about([0.3, -1.2, 0.4], 0.7), [2.0, 0, 0])),
        atol=1e-12,
    )


def test_symbolic_axis():
    R = rotation_about([x, 0, 0], t)
    assert evaluate(R, {x: 2.0, t: 0.5}) == pytest.approx(rotation_about("x", 0.5))
    with pytest.raises(ValueError, match="axis: expected a nonzero 3-vector, got norm 0"):
        rotation_about(sympy.zeros(3, 1), t)


def test_symbolic_inverse_and_adjoint_identities():
    g = transform_from(rotation_about("x", t), [a, b, c])
    assert sympy.simplify(inverse_transform(g) * g) == sympy.eye(4)
    assert sympy.simplify(adjoint(inverse_transform(g)) * adjoint(g)) == sympy.eye(6)


def test_importing_the_numeric_modules_does_not_import_sympy_or_matplotlib():
    code = (
        "import sys, graspkit.spatial, graspkit.shapes, graspkit.contacts\n"
        "import numpy as np\n"
        "graspkit.spatial.adjoint(np.eye(4))\n"
        "print(sorted(m for m in ('sympy', 'matplotlib', 'cvxpy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_public_names():
    assert set(spatial.__all__) <= set(dir(spatial))
    forbidden = {"wrench_transform", "coadjoint", "transform_wrench", "grasp_map"}
    assert not forbidden & set(spatial.__all__)
