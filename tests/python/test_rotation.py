"""rotkit.Rotation as a drop-in for scipy.spatial.transform.Rotation: the
same values (to rounding) at every angle, including 0, 1e-8, pi and
pi - 1e-6, on N-dimensional stacks, with scipy's conventions and errors.
scipy's own test file runs against rotkit in test_scipy_suite.py."""

import pickle
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciPy
from scipy.spatial.transform import Slerp as SciPySlerp

import rotkit
from conftest import same_up_to_sign, unit

SEQUENCES = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
assert len(SEQUENCES) == 12


@pytest.fixture(scope="module")
def xyzw(quaternions):
    """The shared draws (w, x, y, z) in scipy's order x, y, z, w."""
    return np.ascontiguousarray(quaternions[:, [1, 2, 3, 0]])


def edge_rotvecs():
    """Rotation vectors at 0, 1e-8, pi - 1e-6 and pi exactly (np.pi is a hair
    below pi), about the axes and about an oblique axis."""
    axes = np.vstack([np.eye(3), unit(np.array([[1.0, -2.0, 0.5]]))])
    angles = [0.0, 1e-8, np.pi - 1e-6, np.pi]
    return np.vstack([a * angle for angle in angles for a in axes])


def test_quaternions_are_x_y_z_w_and_keep_their_stored_sign(xyzw):
    flipped = xyzw.copy()
    flipped[::2] *= -1
    r = rotkit.Rotation.from_quat(flipped)
    assert np.abs(r.as_quat() - flipped).max() <= 1e-15
    assert np.abs(r.as_quat(canonical=True) - SciPy.from_quat(flipped).as_quat(canonical=True)).max() <= 1e-15
    assert (r.as_quat(canonical=True)[:, 3] >= 0).all()
    wxyz = r.as_quat(scalar_first=True)
    assert np.array_equal(wxyz, np.roll(r.as_quat(), 1, axis=-1))
    assert np.abs(rotkit.Rotation.from_quat(wxyz, scalar_first=True).as_quat() - flipped).max() <= 1e-15
    # A quaternion taken from scipy means the same rotation (the old trap: 143 degrees off).
    q = SciPy.random(100, rng=3).as_quat()
    assert np.abs(rotkit.Rotation.from_quat(q).as_matrix() - SciPy.from_quat(q).as_matrix()).max() <= 1e-15


def test_from_quat_normalises_exactly_as_scipy(xyzw):
    scaled = xyzw[:1000] * np.linspace(1e-3, 1e3, 1000)[:, None]
    assert np.abs(rotkit.Rotation.from_quat(scaled).as_quat() - SciPy.from_quat(scaled).as_quat()).max() <= 2e-16
    one = rotkit.Rotation.from_quat(scaled[7])
    assert one.single and np.abs(one.as_quat() - SciPy.from_quat(scaled[7]).as_quat()).max() <= 2e-16


def test_matrices_agree_with_scipy_to_1e_15_at_every_angle(xyzw):
    ours = rotkit.Rotation.from_quat(xyzw).as_matrix()
    theirs = SciPy.from_quat(xyzw).as_matrix()
    assert np.abs(ours - theirs).max() <= 1e-15
    assert np.array_equal(rotkit.Rotation.from_quat(xyzw[5]).as_matrix(), ours[5])
    back = rotkit.Rotation.from_matrix(theirs).as_quat()
    assert np.abs(back - SciPy.from_matrix(theirs).as_quat()).max() <= 1e-15
    assert same_up_to_sign(back, xyzw) <= 1e-14


def test_from_matrix_orthonormalises_what_scipy_orthonormalises():
    rng = np.random.default_rng(8)
    exact = SciPy.random(100, rng=rng).as_matrix()
    for rough in (exact.astype(np.float32), np.round(exact, 6), exact + rng.normal(scale=1e-3, size=exact.shape)):
        ours = rotkit.Rotation.from_matrix(rough)
        assert ours.as_quat().dtype == np.float64
        assert np.abs(ours.as_quat() - SciPy.from_matrix(rough).as_quat()).max() <= 1e-14
    assume = rotkit.Rotation.from_matrix(exact, assume_valid=True)
    assert np.abs(assume.as_quat() - SciPy.from_matrix(exact, assume_valid=True).as_quat()).max() <= 1e-15
    with pytest.raises(ValueError, match="Non-positive determinant"):
        rotkit.Rotation.from_matrix(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="Non-positive determinant"):
        rotkit.Rotation.from_matrix(np.zeros((3, 3)))


def test_rotation_vectors_agree_with_scipy_including_the_edges(xyzw):
    r = rotkit.Rotation.from_quat(xyzw)
    ours, theirs = r.as_rotvec(), SciPy.from_quat(xyzw).as_rotvec()
    half_turn = xyzw[:, 3] == 0  # the vector's sign is free there
    assert np.abs(ours[~half_turn] - theirs[~half_turn]).max() <= 1e-12
    assert same_up_to_sign(ours[half_turn], theirs[half_turn]) <= 1e-14
    v = edge_rotvecs()
    ours_q, theirs_q = rotkit.Rotation.from_rotvec(v).as_quat(), SciPy.from_rotvec(v).as_quat()
    assert np.abs(ours_q - theirs_q).max() <= 1e-16
    back = rotkit.Rotation.from_rotvec(v).as_rotvec()
    assert same_up_to_sign(back[:-4], v[:-4]) <= 1e-15 * np.pi  # exactly pi may flip sign
    # An input a hair past pi (an oblique axis times np.pi) comes back as the
    # turn the other way, 2 pi - |v|: the angle is in [0, pi].
    norm = np.linalg.norm(v, axis=1)
    assert np.abs(np.linalg.norm(back, axis=1) - np.minimum(norm, 2 * np.pi - norm)).max() <= 4e-16
    assert np.abs(np.linalg.norm(back, axis=1) - np.linalg.norm(SciPy.from_rotvec(v).as_rotvec(), axis=1)).max() <= 4e-16
    tiny = rotkit.Rotation.from_rotvec([1e-8, 0, 0])
    assert abs(tiny.magnitude() - 1e-8) <= 1e-24 and abs(tiny.as_rotvec()[0] - 1e-8) <= 1e-24
    deg = rotkit.Rotation.from_rotvec(np.degrees(theirs[:100]), degrees=True)
    assert same_up_to_sign(deg.as_quat(), SciPy.from_rotvec(theirs[:100]).as_quat()) <= 1e-14
    assert np.abs(r[:100].as_rotvec(degrees=True) - np.degrees(ours[:100])).max() <= 1e-12


def test_magnitude_and_mrp_agree_with_scipy(xyzw):
    xyzw = xyzw * np.where(np.arange(len(xyzw)) % 2 == 0, 1.0, -1.0)[:, None]  # both signs as stored
    r, s = rotkit.Rotation.from_quat(xyzw), SciPy.from_quat(xyzw)
    assert np.abs(r.magnitude() - s.magnitude()).max() <= 1e-15
    assert rotkit.Rotation.identity().magnitude() == 0.0
    assert rotkit.Rotation.from_quat([1, 0, 0, 0]).magnitude() == np.pi
    assert np.abs(r.as_mrp() - s.as_mrp()).max() <= 1e-15
    assert np.abs(rotkit.Rotation.from_mrp(s.as_mrp()).as_quat() - SciPy.from_mrp(s.as_mrp()).as_quat()).max() <= 1e-15


def wrapped(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.filterwarnings("ignore:Gimbal lock detected")
@pytest.mark.parametrize("lower", SEQUENCES)
@pytest.mark.parametrize("intrinsic", [False, True])
def test_euler_angles_agree_with_scipy_in_all_12_sequences(xyzw, lower, intrinsic):
    seq = lower.upper() if intrinsic else lower
    q = xyzw[::20]
    r = rotkit.Rotation.from_quat(q)
    ours, theirs = r.as_euler(seq), SciPy.from_quat(q).as_euler(seq)
    # Away from gimbal lock the angles are well conditioned and agree to
    # 1e-12; near it the rotations they describe must agree instead.
    proper = lower[0] == lower[2]
    middle = theirs[:, 1]
    distance_to_lock = np.minimum(np.abs(middle), np.pi - np.abs(middle)) if proper else np.pi / 2 - np.abs(middle)
    well = distance_to_lock > 1e-3
    assert well.mean() > 0.99
    assert np.abs(wrapped(ours[well] - theirs[well])).max() <= 1e-12
    assert same_up_to_sign(rotkit.Rotation.from_euler(seq, ours).as_quat(), q) <= 1e-14
    assert np.abs(rotkit.Rotation.from_euler(seq, theirs).as_quat() - SciPy.from_euler(seq, theirs).as_quat()).max() <= 1e-15
    assert (np.abs(ours[:, [0, 2]]) <= np.pi).all()
    if proper:
        assert ((ours[:, 1] >= 0) & (ours[:, 1] <= np.pi)).all()
    else:
        assert (np.abs(ours[:, 1]) <= np.pi / 2).all()


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_gimbal_lock_warns_and_zeroes_the_third_angle_as_scipy_does(seq):
    middle = 0.0 if seq[0].lower() == seq[2].lower() else np.pi / 2
    for offset in (0.0, 1e-9, 5e-8):
        angles = np.array([[0.3, middle + offset, 0.4]])
        with pytest.warns(UserWarning, match="Gimbal lock"):
            ours = rotkit.Rotation.from_euler(seq, angles).as_euler(seq)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = SciPy.from_euler(seq, angles).as_euler(seq)
        assert np.abs(ours - theirs).max() <= 1e-12
        assert ours[0, 2] == 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rotkit.Rotation.from_euler(seq, [[0.3, middle + 1e-5, 0.4]]).as_euler(seq)
        rotkit.Rotation.from_euler(seq, [[0.3, middle, 0.4]]).as_euler(seq, suppress_warnings=True)


def test_euler_with_one_or_two_axes_and_scalars():
    for seq, angles in [("z", 0.5), ("z", [0.5]), ("Z", [[0.1], [0.2]]), ("xy", [0.1, 0.2]), ("YZ", [[0.1, 0.2]] * 3)]:
        ours, theirs = rotkit.Rotation.from_euler(seq, angles), SciPy.from_euler(seq, angles)
        assert ours.single == theirs.single and ours.as_quat().shape == theirs.as_quat().shape
        assert np.abs(ours.as_quat() - theirs.as_quat()).max() <= 1e-16
    with pytest.raises(ValueError, match="Expected last dimension"):
        rotkit.Rotation.from_euler("X", [0, 90])


def test_davenport_angles_agree_with_scipy():
    rng = np.random.default_rng(21)
    r = SciPy.random(200, rng=rng)
    ours = rotkit.Rotation.from_quat(r.as_quat())
    e1 = unit(np.array([1.0, 2.0, -0.5]))
    e2 = unit(np.cross(e1, [0.0, 0.0, 1.0]))
    for axes in ([e1, e2, e1], [e1, e2, np.cross(e1, e2)], np.eye(3)):
        for order in ("e", "intrinsic"):
            a, b = ours.as_davenport(axes, order), r.as_davenport(axes, order)
            assert np.abs(wrapped(a - b)).max() <= 1e-12
            back = rotkit.Rotation.from_davenport(axes, order, a).as_quat()
            assert np.abs(back - SciPy.from_davenport(axes, order, a).as_quat()).max() <= 1e-14


def test_composition_applies_the_right_factor_first_and_broadcasts_over_stacks(xyzw):
    q = xyzw[::10]
    a, b = rotkit.Rotation.from_quat(q), rotkit.Rotation.from_quat(q[::-1].copy())
    sa, sb = SciPy.from_quat(q), SciPy.from_quat(q[::-1].copy())
    assert np.abs((a * b).as_quat() - (sa * sb).as_quat()).max() <= 1e-15
    assert np.abs((a[3] * b).as_quat() - (sa[3] * sb).as_quat()).max() <= 1e-15
    assert (a[3] * a[3]).single
    stack = rotkit.Rotation.from_quat(q[:24].reshape(2, 3, 4, 4))
    column = rotkit.Rotation.from_quat(q[:3].reshape(3, 1, 4))
    s_stack, s_column = SciPy.from_quat(q[:24].reshape(2, 3, 4, 4)), SciPy.from_quat(q[:3].reshape(3, 1, 4))
    assert (stack * column).shape == (2, 3, 4) == (s_stack * s_column).shape
    assert np.abs((stack * column).as_quat() - (s_stack * s_column).as_quat()).max() <= 1e-15
    with pytest.raises(ValueError, match="Cannot broadcast"):
        a[:3] * a[:4]
    assert a.__mul__(2) is NotImplemented


def test_apply_inverse_and_power_agree_with_scipy(xyzw):
    q = xyzw[::10]
    v = np.random.default_rng(5).normal(size=(len(q), 3))
    r, s = rotkit.Rotation.from_quat(q), SciPy.from_quat(q)
    assert np.abs(r.apply(v) - s.apply(v)).max() <= 1e-14
    assert np.abs(r.apply(v, inverse=True) - s.apply(v, inverse=True)).max() <= 1e-14
    assert np.abs(r[0].apply(v) - s[0].apply(v)).max() <= 1e-14
    assert np.abs(r.apply(v[0]) - s.apply(v[0])).max() <= 1e-14
    assert r[0].apply(v[0]).shape == (3,)
    nd = rotkit.Rotation.from_quat(q[:6].reshape(2, 3, 4))
    assert np.abs(nd.apply(v[:3]) - SciPy.from_quat(q[:6].reshape(2, 3, 4)).apply(v[:3])).max() <= 1e-14
    assert np.array_equal(r.inv().as_quat(), s.inv().as_quat())
    for n in (0, 1, -1, 2, 0.5, -2.5):
        assert np.abs((r ** n).as_quat() - (s ** n).as_quat()).max() <= 1e-14
    with pytest.raises(ValueError, match="Cannot broadcast"):
        r[:3].apply(v[:4])


def test_approx_equal_mean_and_reduce_agree_with_scipy():
    rng = np.random.default_rng(31)
    s = SciPy.random((40), rng=rng)
    r = rotkit.Rotation.from_quat(s.as_quat())
    other = rotkit.Rotation.from_rotvec(rng.normal(scale=1e-9, size=(40, 3))) * r
    assert np.array_equal(r.approx_equal(other), s.approx_equal(SciPy.from_quat(other.as_quat())))
    w = rng.uniform(0.5, 2, 40)
    assert same_up_to_sign(r.mean(w).as_quat()[None], s.mean(w).as_quat()[None]) <= 1e-14
    grid = rotkit.Rotation.from_quat(s.as_quat().reshape(5, 8, 4))
    s_grid = SciPy.from_quat(s.as_quat().reshape(5, 8, 4))
    assert same_up_to_sign(grid.mean(axis=1).as_quat(), s_grid.mean(axis=1).as_quat()) <= 1e-14
    group = SciPy.create_group("O")
    ours_group = rotkit.Rotation.create_group("O")
    reduced, li, ri = r.reduce(ours_group, ours_group, return_indices=True)
    theirs = s.reduce(group, group)
    assert np.abs(reduced.magnitude() - theirs.magnitude()).max() <= 1e-14


@pytest.mark.parametrize("name", ["T", "O", "I", "C5", "D4"])
def test_create_group_is_scipys_set(name):
    ours = rotkit.Rotation.create_group(name, axis="Y").as_matrix()
    theirs = SciPy.create_group(name, axis="Y").as_matrix()
    assert ours.shape == theirs.shape
    distance = np.abs(ours[:, None] - theirs[None]).max(axis=(2, 3))
    assert distance.min(axis=1).max() <= 1e-14 and distance.min(axis=0).max() <= 1e-14


def test_align_vectors_is_scipys_including_lengths_and_infinite_weights():
    rng = np.random.default_rng(41)
    b = rng.normal(size=(20, 3)) * rng.uniform(0.2, 5, (20, 1))  # not unit: lengths weigh
    truth = SciPy.random(rng=rng)
    a = truth.apply(b) + rng.normal(scale=0.05, size=b.shape)
    w = rng.uniform(0.5, 2, 20)
    ours = rotkit.Rotation.align_vectors(a, b, w, return_sensitivity=True)
    theirs = SciPy.align_vectors(a, b, w, return_sensitivity=True)
    assert same_up_to_sign(ours[0].as_quat()[None], theirs[0].as_quat()[None]) <= 1e-14
    assert abs(ours[1] - theirs[1]) <= 1e-12 and np.abs(ours[2] - theirs[2]).max() <= 1e-12
    w[3] = np.inf
    for args in ((a, b, w), (a[0], b[0]), ([0, 0, 1.0], [0, 0, -2.0]), ([1.0, 0, 0], [-1.0, 1e-7, 0])):
        r, rssd = rotkit.Rotation.align_vectors(*args)
        s, s_rssd = SciPy.align_vectors(*args)
        assert same_up_to_sign(r.as_quat()[None], s.as_quat()[None]) <= 1e-13
        assert abs(rssd - s_rssd) <= 1e-12
    with pytest.raises(ValueError, match="Only one infinite weight"):
        rotkit.Rotation.align_vectors(a[:2], b[:2], [np.inf, np.inf])


def test_slerp_matches_scipy():
    keys = SciPy.random(5, rng=2)
    times = [0, 1, 2.5, 3, 4]
    at = np.linspace(0, 4, 33)
    ours = rotkit.Slerp(times, rotkit.Rotation.from_quat(keys.as_quat()))(at)
    theirs = SciPySlerp(times, keys)(at)
    assert np.abs(ours.as_quat() - theirs.as_quat()).max() <= 1e-14
    assert rotkit.Slerp(times, rotkit.Rotation.from_quat(keys.as_quat()))(1.5).single
    with pytest.raises(ValueError, match="within the range"):
        rotkit.Slerp(times, rotkit.Rotation.from_quat(keys.as_quat()))(4.5)


def test_stacks_indexing_iteration_and_assignment():
    r = rotkit.Rotation.random(shape=(3, 5), rng=1)
    assert r.shape == (3, 5) and len(r) == 3 and r[1].shape == (5,) and r[1, 2].single
    assert r[:, 0].shape == (3,)
    r[0] = rotkit.Rotation.identity(5)
    assert np.array_equal(r[0].as_quat(), np.tile([0, 0, 0, 1.0], (5, 1)))
    assert [x.shape for x in r] == [(5,)] * 3
    with pytest.raises(TypeError, match="Rotation object"):
        r[0] = 1
    flat = rotkit.Rotation.random(10, rng=2)
    assert len(flat[flat.magnitude() > 2]) == int((flat.magnitude() > 2).sum())
    with pytest.raises(IndexError):
        flat[np.array([True, False])]
    with pytest.raises(TypeError, match="not subscriptable"):
        flat[0][0]


def test_random_identity_concatenate_pickle_and_repr():
    # The same rng gives scipy's rotations, by num or by shape.
    assert np.array_equal(rotkit.Rotation.random(6, rng=42).as_quat(), SciPy.random(6, rng=42).as_quat())
    assert np.array_equal(rotkit.Rotation.random(shape=(2, 3), rng=42).as_quat().reshape(6, 4),
                          SciPy.random(6, rng=42).as_quat())
    assert np.array_equal(rotkit.Rotation.random(random_state=7).as_quat(), SciPy.random(random_state=7).as_quat())
    angles = rotkit.Rotation.random(20000, rng=1).magnitude()  # uniform on SO(3)
    assert abs(angles.mean() - (np.pi / 2 + 2 / np.pi)) < 0.02
    assert rotkit.Rotation.identity(shape=(2, 2)).shape == (2, 2)
    a = rotkit.Rotation.random(4, rng=3)
    assert len(rotkit.Rotation.concatenate([a, a[0], a[:3]])) == 8
    for r in (a, a[0], rotkit.Rotation.identity(0), rotkit.Rotation.random(shape=(2, 2), rng=0)):
        again = pickle.loads(pickle.dumps(r))
        assert again.single == r.single and np.array_equal(again.as_quat(), r.as_quat())
    assert repr(a) == repr(SciPy.from_quat(a.as_quat()))


def test_inputs_of_any_layout_and_dtype_give_float64_rotations(xyzw):
    q = np.asfortranarray(xyzw[:50])
    strided = np.repeat(xyzw[:50], 2, axis=0)[::2]
    for view in (q, strided, q.tolist(), q.astype(np.float32), q.astype(np.longdouble)):
        r = rotkit.Rotation.from_quat(view)
        assert r.as_quat().dtype == np.float64
        assert np.abs(r.as_quat() - SciPy.from_quat(np.asarray(view, dtype=np.float64)).as_quat()).max() <= 1e-15
    assert np.array_equal(rotkit.Rotation.from_quat(np.array([[0, 0, 0, 2]])).as_quat(), [[0, 0, 0, 1]])
    readonly = np.array([0, 0, 0, 1.0])
    readonly.flags.writeable = False
    assert rotkit.Rotation.from_quat(readonly).as_quat().flags.writeable
    empty = rotkit.Rotation.from_quat(np.zeros((0, 4)))
    assert len(empty) == 0 and empty.as_matrix().shape == (0, 3, 3) and empty.magnitude().shape == (0,)


@pytest.mark.parametrize("make, error, message", [
    (lambda: rotkit.Rotation.from_quat([1, 2, 3]), ValueError, r"Expected `quat` to have shape \(..., 4\)"),
    (lambda: rotkit.Rotation.from_quat([0, 0, 0, 0]), ValueError, "zero norm"),
    (lambda: rotkit.Rotation.from_quat([[0, 0, 0, 0]]), ValueError, "zero norm"),
    (lambda: rotkit.Rotation.from_quat("wxyz"), ValueError, "could not convert"),
    (lambda: rotkit.Rotation.from_matrix(np.eye(4)), ValueError, r"shape \(..., 3, 3\)"),
    (lambda: rotkit.Rotation.from_rotvec([[1, 2]]), ValueError, "Expected `rot_vec` to have shape"),
    (lambda: rotkit.Rotation.from_euler("xyx y", [1, 2, 3]), ValueError, "up to 3 characters"),
    (lambda: rotkit.Rotation.from_euler("xxy", [1, 2, 3]), ValueError, "consecutive axes"),
    (lambda: rotkit.Rotation.from_euler("xYz", [1, 2, 3]), ValueError, "Expected axes from `seq`"),
    (lambda: rotkit.Rotation.from_euler("xyz", [1, 2]), ValueError, "Expected last dimension of `angles`"),
    (lambda: rotkit.Rotation.identity(3).as_euler("xy"), ValueError, "Expected 3 axes"),
    (lambda: rotkit.Rotation.from_axis_angle([0, 0, 0], 1.0), ValueError, "non-zero"),
    (lambda: rotkit.Rotation.identity(3).apply(np.ones((3, 2))), ValueError, r"Expected input of shape \(..., 3\)"),
    (lambda: rotkit.Rotation.identity(3) ** np.ones(2), ValueError, "Array exponent must be a scalar"),
    (lambda: rotkit.Rotation.identity(3).mean(axis=2), ValueError, "out of bounds"),
    (lambda: rotkit.Rotation.identity(0).mean(), ValueError, "empty rotation set"),
    (lambda: rotkit.Rotation.identity(shape=2.5), ValueError, "must be an int or a tuple of ints"),
    (lambda: len(rotkit.Rotation.identity()), TypeError, "Single rotation has no len"),
    (lambda: rotkit.Rotation.identity(3) * 2, TypeError, "unsupported operand"),
    (lambda: rotkit.Rotation.identity(3)[3], IndexError, "out of bounds"),
    (lambda: rotkit.Rotation.from_quat([1, 0, 0, 0]).as_cayley(), ValueError, "half turn"),
])
def test_bad_input_raises_scipys_exception_types(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_rotkit_representations_axis_angle_rodrigues_and_cayley():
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
    assert abs(rotkit.Rotation.from_axis_angle(axis[0], 90.0, degrees=True).magnitude() - np.pi / 2) <= 1e-15
    assert np.abs(rotkit.Rotation.from_axis_angle([0, 0, 1], angle).magnitude() - angle).max() <= 1e-14
    axes, angle0 = rotkit.Rotation.identity().as_axis_angle()
    assert angle0 == 0.0 and np.array_equal(axes, [1.0, 0, 0])


def test_the_readme_example_runs_as_written():
    import pathlib
    import re
    readme = (pathlib.Path(__file__).parents[2] / "README.md").read_text()
    example = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    scope = {}
    exec(compile(example, "README.md", "exec"), scope)
    assert scope["q"].shape == (100000, 4) and scope["R"].approx_equal(scope["r"][0])
    assert 0.1 < scope["dispersion"] < 0.3


def test_the_package_ships_type_stubs_and_docstrings():
    import pathlib
    stub = pathlib.Path(rotkit.__file__).with_name("_core.pyi")
    assert (stub.parent / "py.typed").exists()
    text = stub.read_text()
    for name in ("def mean", "def align_vectors", "def detect_segments", "class FiniteGroup"):
        assert name in text, name
    for method in ("from_quat", "as_quat", "from_matrix", "as_euler", "align_vectors", "mean", "reduce"):
        assert getattr(rotkit.Rotation, method).__doc__, method
    assert "x, y, z, w" in rotkit.Rotation.from_quat.__doc__
