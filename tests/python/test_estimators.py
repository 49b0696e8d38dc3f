"""rotkit.mean, rotkit.align_vectors and the finite groups, against scipy
where it has them and against their defining properties where it does not."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciPy

import rotkit
from conftest import same_up_to_sign, unit


def scattered(rng, center, n, sigma):
    noise = rotkit.Rotation.from_rotvec(rng.normal(scale=sigma, size=(n, 3)))
    return noise * center


def test_chordal_mean_is_scipys_mean():
    rng = np.random.default_rng(1)
    center = rotkit.Rotation.random(rng=2)
    r = scattered(rng, center, 200, 0.2)
    w = rng.uniform(0.5, 2.0, 200)
    for weights in (None, w):
        ours, sigma = rotkit.mean(r, weights=weights)
        theirs = SciPy.from_quat(r.as_quat()).mean(weights=weights)
        assert ours.single
        assert same_up_to_sign(ours.as_quat(), theirs.as_quat()) <= 1e-12
        assert 0.2 * np.sqrt(3) * 0.8 < sigma < 0.2 * np.sqrt(3) * 1.2


def test_geodesic_mean_zeroes_the_mean_log_and_l1_resists_outliers():
    rng = np.random.default_rng(3)
    center = rotkit.Rotation.random(rng=4)
    r = scattered(rng, center, 300, 0.1)
    g, sigma = rotkit.mean(r, kind="geodesic")
    residual = (g.inv() * r).as_rotvec()
    assert np.abs(residual.mean(axis=0)).max() <= 1e-9
    assert abs(sigma - np.sqrt((residual ** 2).sum(axis=1).sum() / 299)) <= 1e-9
    q, _ = rotkit.mean(r, kind="quaternion")
    assert (q.inv() * g).magnitude() < 0.01  # the quaternion mean (3.2.2) is close to the geodesic one
    outliers = rotkit.Rotation.concatenate([r, rotkit.Rotation.random(200, rng=5)])
    robust, _ = rotkit.mean(outliers, kind="l1")
    chordal, _ = rotkit.mean(outliers, kind="chordal")
    robust_error, chordal_error = (robust.inv() * center).magnitude(), (chordal.inv() * center).magnitude()
    # 40 % uniform outliers. The inliers alone fix the centre to about
    # 0.1·√3/√300 = 0.01 rad (the median's efficiency costs a little more):
    # 0.03 is three of those.
    assert robust_error < 0.03 and robust_error < 0.6 * chordal_error


def test_align_vectors_is_scipys_and_its_covariance_is_true():
    rng = np.random.default_rng(6)
    truth = rotkit.Rotation.random(rng=7)
    b = unit(rng.normal(size=(40, 3)))
    sigma = 1e-3
    errors, covariances = [], []
    for trial in range(400):
        a = unit(truth.apply(b) + rng.normal(scale=sigma, size=b.shape))
        for method in ("svd", "quaternion", "cayley") if trial == 0 else ("svd",):
            r, covariance, rms = rotkit.align_vectors(a, b, method=method)
            theirs, _ = SciPy.align_vectors(a, b)
            assert same_up_to_sign(r.as_quat(), theirs.as_quat()) <= 1e-12
            assert covariance.shape == (3, 3) and np.allclose(covariance, covariance.T, rtol=0, atol=1e-20)
            assert 0 < rms < 5 * sigma
        errors.append((r * truth.inv()).as_rotvec())
        covariances.append(covariance)
    # Monte Carlo: the left error's scatter matches the reported covariance
    empirical = np.cov(np.array(errors).T)
    reported = np.mean(covariances, axis=0)
    ratio = np.trace(empirical) / np.trace(reported)
    assert 0.85 < ratio < 1.15
    w = rng.uniform(0.1, 1, 40)
    a = truth.apply(b)
    r, _, rms = rotkit.align_vectors(a, b, weights=w)
    assert (r.inv() * truth).magnitude() <= 1e-14 * 8 and rms <= 1e-14


def test_finite_groups_match_scipys_and_reduce_to_the_central_cell():
    for make, name, order, cell in ((rotkit.tetrahedral, "T", 12, np.pi / 2),
                                    (rotkit.octahedral, "O", 24, np.radians(62.7994)),
                                    (rotkit.icosahedral, "I", 60, np.radians(44.4775))):
        g = make()
        assert len(g) == order
        ours = g.elements().as_matrix()
        theirs = SciPy.create_group(name).as_matrix()
        # the same set as scipy's, in scipy's orientation, whatever the order
        distance = np.abs(ours[:, None] - theirs[None]).max(axis=(2, 3))
        assert distance.min(axis=1).max() <= 1e-14 and distance.min(axis=0).max() <= 1e-14
        r = rotkit.Rotation.random(2000, rng=8)
        reduced, index = g.reduce(r)
        assert reduced.magnitude().max() <= cell + 1e-9
        rebuilt = r * g.elements()[index]
        assert same_up_to_sign(rebuilt.as_quat(), reduced.as_quat()) <= 1e-15 * 8
        one, i = g.reduce(r[0])
        assert one.single and isinstance(i, int)
        d = g.distance(r, r * g.elements()[3])
        assert d.max() <= 1e-7
        assert abs(g.distance(r[0], r[1]) - g.distance(r[1], r[0])) <= 1e-12


@pytest.mark.parametrize("make, message", [
    (lambda: rotkit.mean(rotkit.Rotation.identity(0)), "no rotations|empty|at least"),
    (lambda: rotkit.mean(rotkit.Rotation.identity(3), kind="median"), "none of"),
    (lambda: rotkit.mean(rotkit.Rotation.identity(3), weights=[1, 2]), r"weights must have shape \(3,\)"),
    (lambda: rotkit.mean(rotkit.Rotation.identity(3), weights=[1, -2, 1]), "weight"),
    (lambda: rotkit.align_vectors(np.eye(3), np.eye(3)[:2]), "3 vectors and b has 2"),
    (lambda: rotkit.align_vectors(np.eye(3), np.eye(3), method="lsq"), "none of"),
    (lambda: rotkit.align_vectors(np.ones((3, 3)), np.ones((3, 3))), "degenerate|parallel"),
    (lambda: rotkit.align_vectors(np.zeros((3, 3)), np.eye(3)), "zero"),
    (lambda: rotkit.align_vectors(np.ones((3, 2)), np.ones((3, 2))), r"a must have shape"),
])
def test_estimator_errors(make, message):
    with pytest.raises(ValueError, match=message):
        make()
