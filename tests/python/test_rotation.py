"""rotkit.Rotation against scipy.spatial.transform.Rotation, at every angle."""

import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciPy

import rotkit
from conftest import same_up_to_sign, unit

SEQUENCES = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
assert len(SEQUENCES) == 12


def scipy_of(q):
    return SciPy.from_quat(q, scalar_first=True)


def test_quaternions_round_trip_with_w_first_and_scalar_last(quaternions):
    r = rotkit.Rotation.from_quat(quaternions)
    assert len(r) == len(quaternions) and not r.single
    assert np.abs(r.as_quat() - quaternions).max() <= 1e-15
    xyzw = r.as_quat(scalar_first=False)
    assert np.abs(xyzw[:, [3, 0, 1, 2]] - quaternions).max() <= 1e-15
    assert same_up_to_sign(rotkit.Rotation.from_quat(xyzw, scalar_first=False).as_quat(), quaternions) <= 1e-15
    assert (r.as_quat()[:, 0] >= 0).all()


def test_from_quat_normalises_like_scipy(quaternions):
    scaled = quaternions[:1000] * np.linspace(1e-3, 1e3, 1000)[:, None]
    ours = rotkit.Rotation.from_quat(scaled).as_quat()
    theirs = SciPy.from_quat(scaled, scalar_first=True).as_quat(canonical=True, scalar_first=True)
    assert same_up_to_sign(ours, theirs) <= 1e-15


def test_matrices_agree_with_scipy_to_1e_14_everywhere(quaternions):
    ours = rotkit.Rotation.from_quat(quaternions).as_matrix()
    theirs = scipy_of(quaternions).as_matrix()
    assert np.abs(ours - theirs).max() <= 1e-14
    back = rotkit.Rotation.from_matrix(theirs).as_quat()
    scipy_back = SciPy.from_matrix(theirs).as_quat(scalar_first=True)
    assert same_up_to_sign(back, scipy_back) <= 1e-14
    assert same_up_to_sign(back, quaternions) <= 1e-14


def test_rotation_vectors_agree_with_scipy(quaternions):
    r = rotkit.Rotation.from_quat(quaternions)
    ours, theirs = r.as_rotvec(), scipy_of(quaternions).as_rotvec()
    # At exactly pi the vector's sign is free: compare up to sign there.
    half_turn = quaternions[:, 0] == 0
    assert np.abs(ours[~half_turn] - theirs[~half_turn]).max() <= 1e-12
    assert same_up_to_sign(ours[half_turn], theirs[half_turn]) <= 1e-14
    assert np.abs(np.linalg.norm(ours, axis=1) - r.magnitude()).max() <= 1e-14
    again = rotkit.Rotation.from_rotvec(theirs).as_quat()
    assert same_up_to_sign(again, quaternions) <= 1e-14
    deg = rotkit.Rotation.from_rotvec(np.degrees(theirs[:100]), degrees=True).as_quat()
    assert same_up_to_sign(deg, quaternions[:100]) <= 1e-14
    assert np.abs(r[:100].as_rotvec(degrees=True) - np.degrees(ours[:100])).max() <= 1e-12


def test_magnitude_is_exact_at_0_and_pi(quaternions):
    r = rotkit.Rotation.from_quat(quaternions)
    assert np.abs(r.magnitude() - scipy_of(quaternions).magnitude()).max() <= 1e-14
    assert rotkit.Rotation.identity().magnitude() == 0.0
    assert rotkit.Rotation.from_quat([0, 0, 0, 1]).magnitude() == np.pi
    assert abs(rotkit.Rotation.from_rotvec([1e-8, 0, 0]).magnitude() - 1e-8) <= 1e-24


def wrapped(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.filterwarnings("ignore:Gimbal lock detected")
@pytest.mark.parametrize("lower", SEQUENCES)
@pytest.mark.parametrize("intrinsic", [False, True])
def test_euler_angles_agree_with_scipy_in_all_12_sequences(quaternions, lower, intrinsic):
    seq = lower.upper() if intrinsic else lower
    q = quaternions[::20]
    r = rotkit.Rotation.from_quat(q)
    ours, theirs = r.as_euler(seq), scipy_of(q).as_euler(seq)
    # Away from gimbal lock the angles are well conditioned and agree to
    # 1e-12; within 1e-3 of it the decomposition is ill-posed, so there the
    # rotations they describe must agree instead.
    proper = lower[0] == lower[2]
    middle = theirs[:, 1]
    distance_to_lock = np.minimum(np.abs(middle), np.pi - np.abs(middle)) if proper else np.pi / 2 - np.abs(middle)
    well = distance_to_lock > 1e-3
    assert well.mean() > 0.99
    assert np.abs(wrapped(ours[well] - theirs[well])).max() <= 1e-12
    rebuilt = rotkit.Rotation.from_euler(seq, ours).as_quat()
    assert same_up_to_sign(rebuilt, q) <= 1e-14
    scipy_rebuilt = SciPy.from_euler(seq, theirs).as_quat(scalar_first=True)
    assert same_up_to_sign(rotkit.Rotation.from_euler(seq, theirs).as_quat(), scipy_rebuilt) <= 1e-14
    # scipy's ranges: the middle angle in [0, pi] or [-pi/2, pi/2], the others in [-pi, pi]
    assert (np.abs(ours[:, [0, 2]]) <= np.pi).all()
    if proper:
        assert ((ours[:, 1] >= 0) & (ours[:, 1] <= np.pi)).all()
    else:
        assert (np.abs(ours[:, 1]) <= np.pi / 2).all()


@pytest.mark.parametrize("seq", ["xyz", "ZXZ", "zyx", "YXY"])
def test_euler_angles_in_degrees(seq):
    angles = np.random.default_rng(3).uniform(-80, 80, size=(500, 3))
    ours = rotkit.Rotation.from_euler(seq, angles, degrees=True)
    theirs = SciPy.from_euler(seq, angles, degrees=True)
    assert np.abs(ours.as_matrix() - theirs.as_matrix()).max() <= 1e-14
    assert np.abs(wrapped(np.radians(ours.as_euler(seq, degrees=True) - theirs.as_euler(seq, degrees=True)))).max() <= 1e-12
    single = rotkit.Rotation.from_euler(seq, [10, 20, 30], degrees=True)
    assert single.single and single.as_euler(seq, degrees=True).shape == (3,)


def test_composition_applies_the_right_factor_first_and_broadcasts(quaternions):
    q = quaternions[::10]
    a, b = rotkit.Rotation.from_quat(q), rotkit.Rotation.from_quat(q[::-1].copy())
    ours = (a * b).as_quat()
    theirs = (scipy_of(q) * scipy_of(q[::-1])).as_quat(scalar_first=True)
    assert same_up_to_sign(ours, theirs) <= 1e-14
    one = a[3]
    assert same_up_to_sign((one * b).as_quat(), (scipy_of(q[3]) * scipy_of(q[::-1])).as_quat(scalar_first=True)) <= 1e-14
    assert same_up_to_sign((b * one).as_quat(), (scipy_of(q[::-1]) * scipy_of(q[3])).as_quat(scalar_first=True)) <= 1e-14
    assert (one * one).single
    with pytest.raises(ValueError, match="broadcast"):
        a[:3] * a[:4]


def test_apply_and_inverse_agree_with_scipy(quaternions):
    q = quaternions[::10]
    v = np.random.default_rng(5).normal(size=(len(q), 3))
    r, s = rotkit.Rotation.from_quat(q), scipy_of(q)
    assert np.abs(r.apply(v) - s.apply(v)).max() <= 1e-14 * np.abs(v).max() * 4
    assert np.abs(r.apply(v, inverse=True) - s.apply(v, inverse=True)).max() <= 1e-13
    assert np.abs(r[0].apply(v) - s[0].apply(v)).max() <= 1e-13
    assert np.abs(r.apply(v[0]) - s.apply(v[0])).max() <= 1e-13
    assert r[0].apply(v[0]).shape == (3,)
    assert same_up_to_sign(r.inv().as_quat(), s.inv().as_quat(scalar_first=True)) <= 1e-15
    assert np.abs((r * r.inv()).magnitude()).max() <= 1e-15 * 8
    with pytest.raises(ValueError, match="broadcast"):
        r[:3].apply(v[:4])


def test_axis_angle_rodrigues_and_cayley():
    rng = np.random.default_rng(11)
    axis = unit(rng.normal(size=(1000, 3)))
    angle = rng.uniform(0, np.pi - 1e-6, 1000)
    r = rotkit.Rotation.from_axis_angle(axis, angle)
    assert np.abs(r.as_matrix() - SciPy.from_rotvec(axis * angle[:, None]).as_matrix()).max() <= 1e-14
    axes, angles = r.as_axis_angle()
    assert np.abs(angles - angle).max() <= 1e-14 and np.abs(axes - axis).max() <= 1e-9
    m = r.as_rodrigues()
    assert np.abs(m - 2 * axis * np.tan(angle / 2)[:, None]).max() <= 1e-8 * np.abs(m).max()
    u = r.as_cayley()
    assert np.abs(u - m / 2).max() <= 1e-15 * np.abs(u).max() * 4
    assert same_up_to_sign(rotkit.Rotation.from_rodrigues(m).as_quat(), r.as_quat()) <= 1e-14
    assert same_up_to_sign(rotkit.Rotation.from_cayley(u).as_quat(), r.as_quat()) <= 1e-14
    deg = rotkit.Rotation.from_axis_angle(axis[0], 90.0, degrees=True)
    assert abs(deg.magnitude() - np.pi / 2) <= 1e-15
    many_angles = rotkit.Rotation.from_axis_angle([0, 0, 1], angle)
    assert np.abs(many_angles.magnitude() - angle).max() <= 1e-14
    half = rotkit.Rotation.from_quat([0, 0, 0, 1])  # exactly pi (np.pi is not)
    for convert in (half.as_rodrigues, half.as_cayley):
        with pytest.raises(ValueError, match="180|half|pi|π"):
            convert()


def test_identity_random_indexing_concatenate_and_pickle():
    assert rotkit.Rotation.identity().single
    assert len(rotkit.Rotation.identity(5)) == 5
    a, b = rotkit.Rotation.random(100, seed=4), rotkit.Rotation.random(100, seed=4)
    assert np.array_equal(a.as_quat(), b.as_quat())
    assert not np.array_equal(a.as_quat(), rotkit.Rotation.random(100, seed=5).as_quat())
    # uniform on SO(3): the angle's mean is pi/2 + 2/pi
    angles = rotkit.Rotation.random(20000, seed=1).magnitude()
    assert abs(angles.mean() - (np.pi / 2 + 2 / np.pi)) < 0.02
    assert a[-1].approx_equal(a[99]) and a[2:5].approx_equal(a[[2, 3, 4]]) == [True] * 3
    assert len(a[a.magnitude() > 2]) == int((a.magnitude() > 2).sum())
    assert len(rotkit.Rotation.concatenate([a, b[0], b[:3]])) == 104
    for r in (a, a[0], rotkit.Rotation.identity(0)):
        again = pickle.loads(pickle.dumps(r))
        assert again.single == r.single and np.array_equal(again.as_quat(), r.as_quat())
    assert "Rotation.from_quat" in repr(a) and "100 rotations" in repr(a)


def test_inputs_of_any_layout_and_dtype_give_the_same_rotations(quaternions):
    q = np.asfortranarray(quaternions[:50])
    strided = np.repeat(quaternions[:50], 2, axis=0)[::2]
    for view in (q, strided, q.tolist(), q.astype(np.longdouble)):
        assert np.abs(rotkit.Rotation.from_quat(view).as_quat() - quaternions[:50]).max() <= 1e-15
    ints = rotkit.Rotation.from_quat(np.array([[0, 0, 0, 2]]))
    assert np.array_equal(ints.as_quat(), [[0, 0, 0, 1]])
    empty = rotkit.Rotation.from_quat(np.zeros((0, 4)))
    assert len(empty) == 0 and empty.as_matrix().shape == (0, 3, 3) and empty.magnitude().shape == (0,)


@pytest.mark.parametrize("make, message", [
    (lambda: rotkit.Rotation.from_quat([1, 2, 3]), r"quat must have shape \(4,\) or \(N, 4\), got \(3,\)"),
    (lambda: rotkit.Rotation.from_quat(np.zeros((2, 2, 4))), r"got \(2, 2, 4\)"),
    (lambda: rotkit.Rotation.from_quat("wxyz"), r"quat must be an array of numbers of shape \(4,\) or \(N, 4\)"),
    (lambda: rotkit.Rotation.from_quat([0, 0, 0, 0]), "zero quaternion"),
    (lambda: rotkit.Rotation.from_quat([np.nan, 0, 0, 1]), "finite|NaN|nan"),
    (lambda: rotkit.Rotation.from_matrix(np.eye(3) * 2), "not a rotation"),
    (lambda: rotkit.Rotation.from_matrix(np.diag([1.0, 1.0, -1.0])), "not a rotation"),
    (lambda: rotkit.Rotation.from_matrix(np.eye(4)), r"matrix must have shape \(3, 3\) or \(N, 3, 3\)"),
    (lambda: rotkit.Rotation.from_rotvec([[1, 2]]), r"rotvec must have shape \(3,\) or \(N, 3\)"),
    (lambda: rotkit.Rotation.from_rotvec([np.inf, 0, 0]), "finite"),
    (lambda: rotkit.Rotation.from_euler("xyx y", [1, 2, 3]), "sequence|axes"),
    (lambda: rotkit.Rotation.from_euler("xxy", [1, 2, 3]), "sequence|axes|consecutive"),
    (lambda: rotkit.Rotation.from_euler("xYz", [1, 2, 3]), "sequence|case"),
    (lambda: rotkit.Rotation.from_euler("xyz", [1, 2]), r"angles must have shape \(3,\) or \(N, 3\)"),
    (lambda: rotkit.Rotation.from_axis_angle([0, 0, 0], 1.0), "zero|axis"),
    (lambda: rotkit.Rotation.from_axis_angle(np.eye(3), [1.0, 2.0]), "broadcast"),
    (lambda: rotkit.Rotation.from_rodrigues([1, np.nan, 0]), "finite"),
    (lambda: rotkit.Rotation.identity(3).apply(np.ones((3, 2))), r"vectors must have shape \(3,\) or \(N, 3\)"),
])
def test_bad_input_is_a_value_error_that_says_what_was_expected(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_misuse_is_a_type_or_index_error():
    one, many = rotkit.Rotation.identity(), rotkit.Rotation.identity(3)
    with pytest.raises(TypeError):
        len(one)
    with pytest.raises(TypeError):
        one[0]
    with pytest.raises(IndexError):
        many[3]
    with pytest.raises(IndexError):
        many[np.array([True, False])]
    with pytest.raises(TypeError):
        many * 2
    with pytest.raises(TypeError):
        many["a"]


def test_the_package_ships_type_stubs_and_docstrings():
    import pathlib
    stub = pathlib.Path(rotkit.__file__).with_name("_core.pyi")
    text = stub.read_text()
    assert (stub.parent / "py.typed").exists()
    for name in ("class Rotation", "def from_quat", "def as_euler", "def mean", "def align_vectors",
                 "def detect_segments", "class FiniteGroup"):
        assert name in text, name
    assert "w >= 0" in rotkit.Rotation.as_quat.__doc__


def test_the_readme_example_runs_as_written():
    import pathlib
    import re
    readme = (pathlib.Path(__file__).parents[2] / "README.md").read_text()
    example = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    scope = {}
    exec(compile(example, "README.md", "exec"), scope)
    assert scope["q"].shape == (100000, 4) and scope["R"].approx_equal(scope["r"][0])
    assert 0.1 < scope["dispersion"] < 0.3
