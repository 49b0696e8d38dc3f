"""Rotation.align_vectors, with scipy's meaning and results: R minimises
Σ w_i |a_i − R b_i|² over the vectors as given (a longer vector weighs
more), by the SVD of B = Σ w a bᵀ (Kabsch, with the reflection removed), or,
for one pair or one infinite weight, that pair aligned exactly and the others
fitted by the rotation about it (Markley's "primary and secondary" case).

rotkit.align_vectors (the module function) is rotkit's estimator of
directions with a covariance; this is scipy's. It works on unit quaternions
x, y, z, w through the native kernels, and Rotation.align_vectors wraps the
result: this module does not import Rotation."""

import numpy as np

from . import _core

# Below this angle (rad) from 0 or π the aligning rotation's axis comes from
# its own series/flip, as scipy does, so that near-parallel and
# near-antiparallel pairs keep full accuracy.
_SMALL_ANGLE = 1e-3


def _vectors(x, name):
    v = np.asarray(x, dtype=np.float64)
    out = np.atleast_2d(v)
    if out.shape[-1] != 3:
        raise ValueError(f"Expected input `{name}` to have shape (3,) or (N, 3), got {v.shape}")
    return v, out


def _quat_of_rotvec(v: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    _core._rotvec_to_quat(np.ascontiguousarray(v, dtype=np.float64).reshape(1, 3), 1.0, out.reshape(1, 4))
    return out


def _quat_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """p q: q first."""
    out = np.empty(4)
    _core._quat_compose(p.reshape(1, 4), q.reshape(1, 4), out.reshape(1, 4))
    return out


def _quat_apply(q: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    v = np.ascontiguousarray(vectors, dtype=np.float64).reshape(-1, 3)
    out = np.empty_like(v)
    _core._quat_apply(q.reshape(1, 4), v, False, out)
    return out


def _quat_of_matrix(m: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    _core._matrix_to_quat(np.ascontiguousarray(m).reshape(1, 3, 3), True, out.reshape(1, 4), np.empty(1, dtype=np.int8))
    return out


def _rotvec_between(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The quaternion of the smallest rotation taking unit b onto unit a
    (a half turn about the axis e_i × a, i a's smallest component, when they
    are exactly antiparallel)."""
    cross = np.cross(b, a)
    s = np.linalg.norm(cross)
    theta = np.arctan2(s, np.dot(a, b))
    flip = np.array([0.0, 0.0, 0.0, 1.0])
    if np.pi - theta < _SMALL_ANGLE:
        # Turn a half turn first, then the small rest π − θ back.
        if s == 0:
            axis = np.cross(np.eye(3)[np.argmin(np.abs(a))], a)
        else:
            axis = cross
        flip = _quat_of_rotvec(axis / np.linalg.norm(axis) * np.pi)
        theta, cross = np.pi - theta, -cross
    if abs(theta) < _SMALL_ANGLE:
        t2 = theta * theta
        r = cross * (1 + t2 / 6 + t2 * t2 * 7 / 360)  # θ / sin θ
    else:
        r = cross * theta / np.sin(theta)
    return _quat_product(_quat_of_rotvec(r), flip)


def align_vectors_scipy(a, b, weights=None, return_sensitivity=False):
    """scipy's align_vectors: the quaternion (x, y, z, w) of R, the root of
    Σ w |a_i − R b_i|², and with return_sensitivity the sensitivity matrix."""
    a_in, a2 = _vectors(a, "a")
    b_in, b2 = _vectors(b, "b")
    if a2.shape != b2.shape:
        raise ValueError(
            f"Expected inputs `a` and `b` to have same shapes, got {a_in.shape} and {b_in.shape} respectively."
        )
    if a2.ndim > 2:
        raise ValueError(
            f"Expected inputs `a` and `b` to have shape (3,) or (N, 3), got {a_in.shape} and {b_in.shape} "
            "respectively."
        )
    n = a2.shape[0]
    if weights is None:
        w = np.ones(n)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.ndim != 1:
            raise ValueError(f"Expected `weights` to be 1 dimensional, got shape {w.shape}.")
        if n > 1 and w.shape[0] != n:
            raise ValueError(
                "Expected `weights` to have number of values equal to number of input vectors, got "
                f"{w.shape[0]} values and {n} vectors."
            )
        if np.any(w < 0):
            raise ValueError("`weights` may not contain negative values")
    infinite = np.array([True]) if n == 1 else w == np.inf
    if infinite.sum() > 1:
        raise ValueError("Only one infinite weight is allowed")
    if infinite.any():
        if return_sensitivity:
            raise ValueError("Cannot return sensitivity matrix with an infinite weight or one vector pair")
        return _align_primary(a2, b2, w, infinite)

    big_b = (w[:, None] * a2).T @ b2
    u, s, vt = np.linalg.svd(big_b)
    if np.linalg.det(u @ vt) < 0:
        s[-1] = -s[-1]
        u[:, -1] = -u[:, -1]
    rotation = _quat_of_matrix(u @ vt)
    ssd = np.sum(w * np.sum(a2**2 + b2**2, axis=1)) - 2 * np.sum(s)
    rssd = float(np.sqrt(max(ssd, 0.0)))
    if not return_sensitivity:
        return rotation, rssd
    # Markley's sensitivity: the covariance of the rotation vector up to the
    # noise variance, mean(w) / ζ (κ I + B Bᵀ).
    zeta = (s[0] + s[1]) * (s[1] + s[2]) * (s[2] + s[0])
    kappa = s[0] * s[1] + s[1] * s[2] + s[2] * s[0]
    sensitivity = np.mean(w) / zeta * (kappa * np.eye(3) + big_b @ big_b.T)
    return rotation, rssd, sensitivity


def _align_primary(a, b, w, infinite):
    k = int(np.argmax(infinite))
    a_pri, b_pri = a[k], b[k]
    na, nb = np.linalg.norm(a_pri), np.linalg.norm(b_pri)
    if na == 0 or nb == 0:
        raise ValueError("Cannot align zero length primary vectors")
    a_pri, b_pri = a_pri / na, b_pri / nb
    primary = _rotvec_between(b_pri, a_pri)
    rotation = primary
    others = np.arange(a.shape[0]) != k
    if others.any():
        # The secondary vectors, once the primary pair is aligned, fitted by a
        # rotation φ about a_pri: φ = atan2(Σ w (c × a)·p, Σ w (c·a − (c·p)(a·p))).
        c = _quat_apply(primary, b[others])
        a_sec, w_sec = a[others], w[others]
        sin_term = np.cross(c, a_sec) @ a_pri
        cos_term = np.sum(c * a_sec, axis=1) - (c @ a_pri) * (a_sec @ a_pri)
        phi = np.arctan2(np.sum(w_sec * sin_term), np.sum(w_sec * cos_term))
        rotation = _quat_product(_quat_of_rotvec(phi * a_pri), primary)
    # The exactly aligned pair adds nothing to the residual (a single pair of
    # finite weight keeps its own, from the lengths).
    w_rest = w.copy()
    if a.shape[0] > 1 or w[0] == np.inf:
        w_rest[infinite] = 0
    rssd = float(np.sqrt(np.sum(w_rest @ (a - _quat_apply(rotation, b)) ** 2)))
    return rotation, rssd
