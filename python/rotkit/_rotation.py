"""rotkit.Rotation and rotkit.Slerp: scipy.spatial.transform's classes, same
names, arguments, defaults, shapes, dtypes, errors and warnings, over rotkit's
conversions (accurate at 0 and 180 degrees) and batch loops in C++.

Storage is scipy's: a float64 array of shape (..., 4) of unit quaternions
x, y, z, w (scalar last), with the sign as it was given, and a flag for a
single rotation. The kernels (``_core._quat_*``) take the leading dimensions
flattened to rows; this module owns shapes, broadcasting and the checks.

What rotkit adds keeps names scipy does not use: from_axis_angle /
as_axis_angle, from_rodrigues / as_rodrigues (paper eq. 3), from_cayley /
as_cayley (eq. 5), and the module-level ``rotkit.mean`` (four kinds, with a
dispersion) and ``rotkit.align_vectors`` (with a covariance).
"""

from __future__ import annotations

import math
import operator
import re
import warnings
from typing import Iterator, Optional

import numpy as np

from . import _core
from ._align import align_vectors_scipy
from ._groups import group_elements

_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_new_object = object.__new__

# Rotations are "the same" within this angle unless told (rad): scipy's.
_DEFAULT_ATOL = 1e-8
# The middle Euler (or Davenport) angle counts as at gimbal lock within this
# distance of its singular value (rad): scipy's threshold, so that rotkit
# warns, and zeroes the third angle, where scipy does.
_GIMBAL_LOCK = 1e-7
# Consecutive Davenport axes count as orthogonal below this |cos| (scipy's).
_ORTHOGONAL_AXES = 1e-7


def _float_array(value) -> np.ndarray:
    """value as a float64 array (scipy promotes every numpy input to float64)."""
    return np.asarray(value, dtype=np.float64)


def _rows(a: np.ndarray, k: int) -> np.ndarray:
    """The C-contiguous (M, k) rows of an array (..., k) (a view when it can)."""
    return np.ascontiguousarray(a.reshape(-1, k))


def _kernel(kernel, lead: tuple, item: tuple, *args) -> np.ndarray:
    """A new array lead + item, written by a _core kernel (which takes the
    output last: numpy allocates it faster than the native module exports
    one, and for one rotation that is most of the call)."""
    out = np.empty(lead + item)
    kernel(*args, out)
    return out


# One rotation is converted here in Python (this normalisation, and
# Rotation.as_matrix's single branch): a call into the native module costs
# more than these few operations. Same formulas, same order, as the kernels
# (python/src/rotation.cpp), so the results are identical.
def _normalized_one(q: np.ndarray) -> tuple:
    x, y, z, w = q.tolist()
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not 0 < n < math.inf:
        raise ValueError("Found zero norm quaternions in `quat`.")
    return (x / n, y / n, z / n, w / n)


def _stored_quat(quat, normalize: bool, copy: bool, scalar_first: bool) -> np.ndarray:
    """The array a Rotation keeps for quaternions given as (..., 4)."""
    q = np.asarray(quat, dtype=np.float64)
    if q.shape == (4,):
        if scalar_first:
            q = q[[1, 2, 3, 0]]
        if normalize:
            return np.array(_normalized_one(q))
        return q.copy() if copy or not q.flags.writeable else q
    if q.ndim == 0 or q.shape[-1] != 4:
        raise ValueError(f"Expected `quat` to have shape (..., 4), got {q.shape}.")
    if scalar_first:
        q = np.roll(q, -1, axis=-1)
    if normalize:
        return _kernel(_core._quat_normalize, q.shape[:-1], (4,), _rows(q, 4))
    return np.array(q, copy=True) if copy or not q.flags.writeable else q


def _check_shape(shape) -> tuple:
    if isinstance(shape, (int, np.integer)) and not isinstance(shape, bool):
        return (int(shape),)
    if isinstance(shape, tuple) and all(isinstance(s, (int, np.integer)) for s in shape):
        return tuple(int(s) for s in shape)
    raise ValueError("`shape` must be an int or a tuple of ints.")


def _leading_shape(num, shape) -> Optional[tuple]:
    """The leading shape of identity() and random(); None for a single one."""
    if num is not None and shape is not None:
        raise ValueError("Only one of `num` or `shape` can be specified.")
    if shape is not None:
        shape = _check_shape(shape)
        return None if shape == () else shape
    if num is None:
        return None
    return (operator.index(num),)


def _broadcast(a_shape, b_shape, message: str) -> tuple:
    try:
        return np.broadcast_shapes(a_shape, b_shape)
    except ValueError:
        raise ValueError(message) from None


def _pair_rows(a: np.ndarray, b: np.ndarray, ka: int, kb: int, shape: tuple):
    """Rows of a and b for a kernel that broadcasts a single row: each is its
    own rows when it already has the full leading shape or a single item, else
    it is broadcast to it first."""

    def rows(x, k):
        lead = x.shape[:-1]
        if lead == shape or int(np.prod(lead)) == 1:
            return _rows(x, k)
        return _rows(np.broadcast_to(x, shape + (k,)), k)

    return rows(a, ka), rows(b, kb)


def _canonical(q: np.ndarray) -> np.ndarray:
    """q with w >= 0; at w = 0, the first non-zero of x, y, z positive."""
    flip = q[..., 3] < 0
    zero = q[..., 3] == 0
    for k in range(3):
        flip |= zero & (q[..., k] < 0)
        zero &= q[..., k] == 0
    return np.where(flip[..., None], -q, q)


def _compose(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """p q for arrays (..., 4) that broadcast (numpy; for the small cases)."""
    pv, pw, qv, qw = p[..., :3], p[..., 3:], q[..., :3], q[..., 3:]
    v = pw * qv + qw * pv + np.cross(pv, qv)
    w = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    return np.concatenate([v, w], axis=-1)


def _parse_sequence(seq: str, exactly_three: bool):
    """(intrinsic, axes) of an Euler sequence, scipy's checks and messages."""
    if not isinstance(seq, str):
        raise ValueError(f"Expected `seq` to be a string, got {type(seq).__name__}")
    if exactly_three and len(seq) != 3:
        raise ValueError(f"Expected 3 axes, got {seq}.")
    if not 1 <= len(seq) <= 3:
        raise ValueError(f"Expected axis specification to be a non-empty string of up to 3 characters, got {seq}")
    intrinsic = re.match(r"^[XYZ]{1,3}$", seq) is not None
    extrinsic = re.match(r"^[xyz]{1,3}$", seq) is not None
    if not (intrinsic or extrinsic):
        raise ValueError(f"Expected axes from `seq` to be from ['x', 'y', 'z'] or ['X', 'Y', 'Z'], got {seq}")
    if any(seq[i] == seq[i + 1] for i in range(len(seq) - 1)):
        raise ValueError(f"Expected consecutive axes to be different, got {seq}")
    return intrinsic, ["xyz".index(c) for c in seq.lower()]


def _three_axis_sequence(seq: str) -> str:
    """A three-letter sequence that begins with seq: the padded axes get angle
    0, whose elementary quaternion (0, 0, 0, 1) multiplies exactly."""
    letters = "XYZ" if seq.isupper() else "xyz"
    out = seq
    while len(out) < 3:
        out += next(c for c in letters if c != out[-1])
    return out


def _angles_of_b_v(a, b, c, d, extrinsic: bool, symmetric: bool, sign: float, lamb, warn: bool):
    """Angles (..., 3) from the four Bernardes–Viollet components (a, b, c, d)
    of a quaternion in a sequence's frame (the generalised form behind
    as_davenport): middle = 2 atan2(|(c, d)|, |(a, b)|) − lamb, the outer
    angles atan2(b, a) ± atan2(d, c); at gimbal lock the third angle is 0 and
    a warning is issued, as scipy does."""
    half_sum = np.arctan2(b, a)
    half_diff = np.arctan2(d, c)
    middle = 2 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    at_zero = np.abs(middle) <= _GIMBAL_LOCK
    at_pi = np.abs(middle - np.pi) <= _GIMBAL_LOCK
    regular = ~(at_zero | at_pi)
    if warn and not np.all(regular):
        warnings.warn(
            "Gimbal lock detected. Setting third angle to zero since it is not possible to uniquely "
            "determine all angles.",
            stacklevel=4,
        )
    first_i, third_i = (0, 2) if extrinsic else (2, 0)
    angles = np.zeros(np.shape(a) + (3,))
    angles[..., 0] = np.where(at_zero, 2 * half_sum, 2 * half_diff * (-1 if extrinsic else 1))
    angles[..., first_i] = np.where(regular, half_sum - half_diff, angles[..., first_i])
    third = np.where(regular, half_sum + half_diff, angles[..., third_i])
    angles[..., 1] = middle
    if not symmetric:
        third = third * sign
        angles[..., 1] = middle - lamb
    angles[..., third_i] = third
    return (angles + np.pi) % (2 * np.pi) - np.pi


class Rotation:
    """One rotation or a stack of them (active: y = R x), as unit quaternions.

    A drop-in for ``scipy.spatial.transform.Rotation``: the same constructors
    and methods, quaternions x, y, z, w unless ``scalar_first=True``, stacks
    of any shape (..., 4), ``a * b`` applies b first. Every conversion is
    rotkit's, accurate at 0 and at 180 degrees.
    """

    # _array: the (..., 4) float64 quaternions, or None while a single
    # rotation made by from_quat is still only the tuple _one (x, y, z, w):
    # building a numpy array is most of such a call, and as_matrix needs none.
    __slots__ = ("_array", "_one", "_single")
    _array: Optional[np.ndarray]
    _one: Optional[tuple]
    _single: bool

    @property
    def _quat(self) -> np.ndarray:
        q = self._array
        if q is None:
            q = self._array = np.array(self._one)
        return q

    @_quat.setter
    def _quat(self, quat: np.ndarray) -> None:
        self._array = quat
        self._one = None

    def __init__(self, quat, normalize: bool = True, copy: bool = True, scalar_first: bool = False):
        self._quat = _stored_quat(quat, normalize, copy, scalar_first)
        self._single = self._quat.ndim == 1

    @classmethod
    def _from_raw_quat(cls, quat: np.ndarray) -> "Rotation":
        """A Rotation of quaternions known to be unit (no check, no copy)."""
        r = object.__new__(cls)
        r._quat = quat
        r._single = quat.ndim == 1
        return r

    # ----- quaternions
    @staticmethod
    def from_quat(quat, *, scalar_first: bool = False) -> "Rotation":
        """From quaternions (..., 4), x, y, z, w (w, x, y, z with scalar_first); normalised."""
        if type(quat) is np.ndarray and quat.shape == (4,) and not scalar_first:
            # One rotation: inline, as the call is mostly overhead (see _normalized_one).
            r = _new_object(Rotation)
            r._array = None
            r._one = _normalized_one(quat)
            r._single = True
            return r
        return Rotation._from_raw_quat(_stored_quat(quat, True, False, scalar_first))

    def as_quat(self, canonical: bool = False, *, scalar_first: bool = False) -> np.ndarray:
        """Unit quaternions (..., 4): as stored, or with w >= 0 when canonical."""
        q = _canonical(self._quat) if canonical else self._quat.copy()
        return np.roll(q, 1, axis=-1) if scalar_first else q

    # ----- matrices
    @staticmethod
    def from_matrix(matrix, *, assume_valid: bool = False) -> "Rotation":
        """From matrices (..., 3, 3). A matrix that is not orthogonal (to 1e-12)
        is replaced by the nearest rotation (U Vᵀ of its SVD); a determinant
        <= 0 is a ValueError. assume_valid skips both checks."""
        m = _float_array(matrix)
        if m.ndim < 2 or m.shape[-2:] != (3, 3):
            raise ValueError(f"Expected `matrix` to have shape (..., 3, 3), got {m.shape}")
        flat = np.ascontiguousarray(m.reshape(-1, 3, 3))
        quat = np.empty((flat.shape[0], 4))
        code = np.empty(flat.shape[0], dtype=np.int8)
        _core._matrix_to_quat(flat, assume_valid, quat, code)
        if not assume_valid and flat.shape[0]:
            bad = np.flatnonzero(code == 2)
            if bad.size:
                i = int(bad[0])
                raise ValueError(
                    "Non-positive determinant (left-handed or null coordinate frame) in rotation matrix "
                    f"{i}: {flat[i]}."
                )
            skewed = code == 1
            if skewed.any():
                u, _, vt = np.linalg.svd(flat[skewed])
                nearest = np.ascontiguousarray(u @ vt)
                fixed = np.empty((nearest.shape[0], 4))
                _core._matrix_to_quat(nearest, True, fixed, np.empty(nearest.shape[0], dtype=np.int8))
                quat[skewed] = fixed
        return Rotation._from_raw_quat(quat.reshape(m.shape[:-2] + (4,)))

    def as_matrix(self) -> np.ndarray:
        """Rotation matrices (..., 3, 3)."""
        if self._single:
            # Inline (the call is mostly overhead for one rotation).
            x, y, z, w = self._one if self._one is not None else self._quat.tolist()
            xx, yy, zz, ww = x * x, y * y, z * z, w * w
            xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
            m = np.array((
                xx - yy - zz + ww, 2 * (xy - zw), 2 * (xz + yw),
                2 * (xy + zw), -xx + yy - zz + ww, 2 * (yz - xw),
                2 * (xz - yw), 2 * (yz + xw), -xx - yy + zz + ww,
            ))
            m.shape = (3, 3)
            return m
        return _kernel(_core._quat_to_matrix, self._quat.shape[:-1], (3, 3), _rows(self._quat, 4))

    # ----- rotation vectors and modified Rodrigues parameters
    @staticmethod
    def from_rotvec(rotvec, degrees: bool = False) -> "Rotation":
        """From rotation vectors (..., 3): axis times angle (rad, or degrees)."""
        v = _float_array(rotvec)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected `rot_vec` to have shape (3,) or (N, 3), got {v.shape}")
        unit = np.pi / 180 if degrees else 1.0
        return Rotation._from_raw_quat(_kernel(_core._rotvec_to_quat, v.shape[:-1], (4,), _rows(v, 3), unit))

    def as_rotvec(self, degrees: bool = False) -> np.ndarray:
        """Rotation vectors (..., 3), angle in [0, pi] (or degrees)."""
        unit = 180 / np.pi if degrees else 1.0
        return _kernel(_core._quat_to_rotvec, self._quat.shape[:-1], (3,), _rows(self._quat, 4), unit)

    @staticmethod
    def from_mrp(mrp) -> "Rotation":
        """From modified Rodrigues parameters (..., 3): axis times tan(angle/4)."""
        p = _float_array(mrp)
        if p.ndim == 0 or p.shape[-1] != 3:
            raise ValueError(f"Expected `mrp` to have shape (3,) or (N, 3), got {p.shape}")
        s = np.sum(p * p, axis=-1, keepdims=True)
        quat = np.concatenate([2 * p, 1 - s], axis=-1) / (1 + s)
        return Rotation._from_raw_quat(quat)

    def as_mrp(self) -> np.ndarray:
        """Modified Rodrigues parameters (..., 3), angle in [0, pi]: norm <= 1."""
        q = self._quat
        sign = np.where(q[..., 3:] < 0, -1.0, 1.0)
        return sign * q[..., :3] / (1 + sign * q[..., 3:])

    # ----- Euler and Davenport angles
    @staticmethod
    def from_euler(seq: str, angles, degrees: bool = False) -> "Rotation":
        """From Euler angles: seq is 1 to 3 axes, upper case intrinsic, lower
        case extrinsic; angles (..., len(seq)), or a scalar for one axis."""
        _parse_sequence(seq, exactly_three=False)
        a = _float_array(angles)
        n = len(seq)
        if a.ndim == 0:
            if n != 1:
                raise ValueError(f"Expected `angles` to be at least 1D for a sequence of {n} axes, got a scalar.")
            a = a.reshape(1)
            single = True
        else:
            single = a.ndim == 1
        if a.shape[-1] != n:
            raise ValueError(
                "Expected last dimension of `angles` to match number of sequence axes specified, "
                f"got {a.shape[-1]}."
            )
        lead = a.shape[:-1]
        if n < 3:
            a = np.concatenate([a, np.zeros(lead + (3 - n,))], axis=-1)
        unit = np.pi / 180 if degrees else 1.0
        quat = _kernel(_core._euler_to_quat, lead, (4,), _three_axis_sequence(seq), _rows(a, 3), unit)
        return Rotation._from_raw_quat(quat[0] if single and quat.ndim > 1 else quat)

    def as_euler(self, seq: str, degrees: bool = False, *, suppress_warnings: bool = False) -> np.ndarray:
        """Euler angles (..., 3): first and third in [-pi, pi], the middle in
        [-pi/2, pi/2] (Tait–Bryan) or [0, pi] (proper). At gimbal lock the
        third angle is 0, with a warning."""
        intrinsic, axes = _parse_sequence(seq, exactly_three=True)
        q = _rows(self._quat, 4)
        angles = _kernel(_core._quat_to_euler, (q.shape[0],), (3,), seq, q)
        # rotkit's own lock threshold is 8 eps; scipy's is 1e-7: redo the
        # rows between the two with scipy's convention.
        proper = axes[0] == axes[2]
        middle = angles[:, 1] if proper else angles[:, 1] + np.pi / 2
        locked = (np.abs(middle) <= _GIMBAL_LOCK) | (np.abs(middle - np.pi) <= _GIMBAL_LOCK)
        if locked.any():
            if not suppress_warnings:
                warnings.warn(
                    "Gimbal lock detected. Setting third angle to zero since it is not possible to "
                    "uniquely determine all angles.",
                    stacklevel=2,
                )
            angles[locked] = self._euler_by_b_v(q[locked], axes, intrinsic)
        if degrees:
            angles = np.rad2deg(angles)
        return angles.reshape(self._quat.shape[:-1] + (3,))

    @staticmethod
    def _euler_by_b_v(q: np.ndarray, axes, intrinsic: bool) -> np.ndarray:
        i, j, k = axes[::-1] if intrinsic else axes
        symmetric = i == k
        if symmetric:
            k = 3 - i - j
        sign = (i - j) * (j - k) * (k - i) // 2
        w = q[:, 3]
        if symmetric:
            a, b, c, d = w, q[:, i], q[:, j], q[:, k] * sign
        else:
            a, b, c, d = w - q[:, j], q[:, i] + q[:, k] * sign, q[:, j] + w, q[:, k] * sign - q[:, i]
        return _angles_of_b_v(a, b, c, d, not intrinsic, symmetric, sign, np.pi / 2, warn=False)

    @staticmethod
    def from_davenport(axes, order: str, angles, degrees: bool = False) -> "Rotation":
        """From angles about 1 to 3 axes (..., n, 3), consecutive ones
        orthogonal; order 'e'/'extrinsic' or 'i'/'intrinsic'."""
        extrinsic = _davenport_order(order)
        ax = _float_array(axes)
        if ax.ndim == 0 or ax.shape[-1] != 3:
            raise ValueError("Axes must be vectors of length 3.")
        ax = np.atleast_2d(ax)
        a = np.atleast_1d(_float_array(angles))
        n = ax.shape[-2]
        if not 1 <= n <= 3:
            raise ValueError(f"Expected up to 3 axes, got {n}")
        ax = ax / np.linalg.norm(ax, axis=-1, keepdims=True)
        for m in range(n - 1):
            if np.any(np.abs(np.sum(ax[..., m, :] * ax[..., m + 1, :], axis=-1)) > _ORTHOGONAL_AXES):
                raise ValueError("Consecutive axes must be orthogonal.")
        if degrees:
            a = np.deg2rad(a)
        try:
            np.broadcast_shapes(ax.shape[:-1], a.shape)
            fits = ax.shape[-2] == a.shape[-1]
        except ValueError:
            fits = False
        if not fits:
            raise ValueError(f"Expected `angles` to match number of axes, got {a.shape} angles and {ax.shape} axes.")
        q = np.broadcast_to(_IDENTITY, a.shape[:-1] + (4,))
        for m in range(n):
            qm = Rotation.from_rotvec(a[..., m, None] * ax[..., m, :])._quat
            q = _compose(qm, q) if extrinsic else _compose(q, qm)
        return Rotation._from_raw_quat(np.ascontiguousarray(q))

    def as_davenport(self, axes, order: str, degrees: bool = False, *, suppress_warnings: bool = False) -> np.ndarray:
        """Angles (..., 3) about three axes (3, 3), consecutive ones orthogonal
        (Bernardes & Viollet's general method)."""
        extrinsic = _davenport_order(order)
        ax = _float_array(axes)
        if ax.ndim < 2 or ax.shape[-2] != 3:
            raise ValueError(f"Expected 3 axes, got {ax.shape}.")
        if ax.shape[-1] != 3:
            raise ValueError("Axes must be vectors of length 3.")
        try:
            np.broadcast_shapes(ax.shape[:-2], self._quat.shape[:-1])
        except ValueError:
            raise ValueError(
                f"Expected `axes` to match number of rotations, got {ax.shape} axes and "
                f"{self._quat.shape} rotations."
            ) from None
        ax = ax / np.linalg.norm(ax, axis=-1, keepdims=True)
        if np.any(np.sum(ax[..., 0, :] * ax[..., 1, :], axis=-1) >= _ORTHOGONAL_AXES) or np.any(
            np.sum(ax[..., 1, :] * ax[..., 2, :], axis=-1) >= _ORTHOGONAL_AXES
        ):
            raise ValueError("Consecutive axes must be orthogonal.")
        n1, n2, n3 = ax[..., 0, :], ax[..., 1, :], ax[..., 2, :]
        if not extrinsic:
            n1, n3 = n3, n1
        n_cross = np.cross(n1, n2)
        lamb = np.arctan2(np.sum(n3 * n_cross, axis=-1), np.sum(n3 * n1, axis=-1))
        # The angle set compatible with as_euler: a negative lambda flips n2.
        flipped = lamb < 0
        n2 = np.where(flipped[..., None], -n2, n2)
        n_cross = np.where(flipped[..., None], -n_cross, n_cross)
        lamb = np.abs(lamb)
        q_lamb = np.concatenate([np.sin(lamb / 2)[..., None] * n2, np.cos(lamb / 2)[..., None]], axis=-1)
        q = _compose(q_lamb, self._quat)
        a, b = q[..., 3], np.sum(q[..., :3] * n1, axis=-1)
        c, d = np.sum(q[..., :3] * n2, axis=-1), np.sum(q[..., :3] * n_cross, axis=-1)
        angles = _angles_of_b_v(a, b, c, d, extrinsic, False, 1, lamb, warn=not suppress_warnings)
        angles[..., 1] = np.where(flipped, -angles[..., 1], angles[..., 1])
        return np.rad2deg(angles) if degrees else angles

    # ----- rotkit's own representations (names scipy does not use)
    @staticmethod
    def from_axis_angle(axis, angle, degrees: bool = False) -> "Rotation":
        """From axes (..., 3) (normalised) and angles (...); they broadcast."""
        ax = _float_array(axis)
        t = _float_array(angle)
        if ax.ndim == 0 or ax.shape[-1] != 3:
            raise ValueError(f"Expected `axis` to have shape (..., 3), got {ax.shape}")
        norm = np.linalg.norm(ax, axis=-1, keepdims=True)
        if np.any(norm == 0) or not np.all(np.isfinite(norm)):
            raise ValueError("Expected non-zero, finite axes")
        if degrees:
            t = np.deg2rad(t)
        return Rotation.from_rotvec(ax / norm * t[..., None])

    def as_axis_angle(self, degrees: bool = False):
        """(axes (..., 3), angles (...)): unit axes and angles in [0, pi]; the
        axis of the identity is (1, 0, 0)."""
        v = self.as_rotvec()
        angle = np.linalg.norm(v, axis=-1)
        axis = np.where(angle[..., None] > 0, v / np.where(angle > 0, angle, 1)[..., None], [1.0, 0.0, 0.0])
        if self._single:
            angle = float(angle)
        return axis, (np.rad2deg(angle) if degrees else angle)

    @staticmethod
    def from_rodrigues(m) -> "Rotation":
        """From Rodrigues vectors m = 2 r tan(angle/2) (paper eq. 3), (..., 3)."""
        v = _float_array(m)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected `m` to have shape (..., 3), got {v.shape}")
        return Rotation.from_quat(np.concatenate([v / 2, np.ones(v.shape[:-1] + (1,))], axis=-1))

    def as_rodrigues(self) -> np.ndarray:
        """Rodrigues vectors m = 2 r tan(angle/2); a half turn is a ValueError."""
        return 2 * self.as_cayley()

    @staticmethod
    def from_cayley(u) -> "Rotation":
        """From Cayley vectors u = r tan(angle/2) (paper eq. 5), (..., 3)."""
        v = _float_array(u)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected `u` to have shape (..., 3), got {v.shape}")
        return Rotation.from_quat(np.concatenate([v, np.ones(v.shape[:-1] + (1,))], axis=-1))

    def as_cayley(self) -> np.ndarray:
        """Cayley vectors u = r tan(angle/2); a half turn is a ValueError."""
        q = _canonical(self._quat)
        if np.any(q[..., 3] == 0):
            raise ValueError("a half turn has no Cayley (or Rodrigues) vector: it is at infinity")
        return q[..., :3] / q[..., 3:]

    # ----- composition and application
    def __mul__(self, other):
        if not isinstance(other, Rotation):
            return NotImplemented
        a, b = self._quat, other._quat
        shape = _broadcast(
            a.shape[:-1],
            b.shape[:-1],
            f"Cannot broadcast {a.shape[:-1]} rotations in first to {b.shape[:-1]} rotations in second object.",
        )
        p, q = _pair_rows(a, b, 4, 4, shape)
        return Rotation._from_raw_quat(_kernel(_core._quat_compose, shape, (4,), p, q))

    def apply(self, vectors, inverse: bool = False) -> np.ndarray:
        """R v (or Rᵀ v with inverse) for vectors (..., 3); they broadcast with
        the rotations."""
        v = _float_array(vectors)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected input of shape (..., 3), got {v.shape}.")
        q = self._quat
        shape = _broadcast(
            q.shape[:-1], v.shape[:-1], f"Cannot broadcast {q.shape[:-1]} rotations to {v.shape[:-1]} vectors."
        )
        qr, vr = _pair_rows(q, v, 4, 3, shape)
        return _kernel(_core._quat_apply, shape, (3,), qr, vr, inverse)

    def __pow__(self, n, modulus=None) -> "Rotation":
        """The rotation scaled in angle by n (a scalar): n = 2 applies it
        twice, 0.5 is half of it, -1 the inverse."""
        if modulus is not None:
            raise NotImplementedError("modulus not supported")
        if isinstance(n, np.ndarray):
            if n.shape == (1,):
                n = n[0]
            elif n.ndim != 0:
                raise ValueError("Array exponent must be a scalar")
        n = float(n)
        if n == 0:
            return Rotation.identity(shape=self._quat.shape[:-1])
        if n == -1:
            return self.inv()
        if n == 1:
            return Rotation._from_raw_quat(self._quat.copy())
        return Rotation.from_rotvec(n * self.as_rotvec())

    def inv(self) -> "Rotation":
        """The inverse rotations (the stored sign of w kept)."""
        q = self._quat.copy()
        q[..., :3] *= -1
        return Rotation._from_raw_quat(q)

    def magnitude(self):
        """Rotation angles in [0, pi] (rad): a float for a single rotation."""
        q = self._quat
        angle = 2 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))
        return angle

    def approx_equal(self, other: "Rotation", atol: Optional[float] = None, degrees: bool = False):
        """Whether each angle between the rotations is below atol (rad; 1e-8 unless given)."""
        if atol is None:
            if degrees:
                warnings.warn("atol must be set to use the degrees flag, defaulting to 1e-8 radians.", stacklevel=2)
            atol = _DEFAULT_ATOL
        elif degrees:
            atol = np.deg2rad(atol)
        a, b = self._quat, other._quat
        _broadcast(
            a.shape[:-1],
            b.shape[:-1],
            f"Expected broadcastable shapes in both rotations, got {a.shape[:-1]} rotations in first and "
            f"{b.shape[:-1]} rotations in second object.",
        )
        return (other * self.inv()).magnitude() < atol

    # ----- means, reduction, groups
    def mean(self, weights=None, axis=None) -> "Rotation":
        """scipy's mean: the rotation whose quaternion is the dominant
        eigenvector of Σ w q qᵀ (the chordal L2 mean), over all axes or those
        given. For the other kinds and a dispersion: rotkit.mean."""
        q = self._quat
        if q.ndim == 1:
            q = q[None]
        if q.shape[0] == 0:
            raise ValueError("Mean of an empty rotation set is undefined.")
        lead = q.ndim - 1
        if axis is None:
            axis = tuple(range(lead))
        elif isinstance(axis, (int, np.integer)) and not isinstance(axis, bool):
            axis = (int(axis),)
        if not isinstance(axis, tuple):
            raise ValueError("`axis` must be None, int, or tuple of ints.")
        if axis and (min(axis) < -lead or max(axis) > lead - 1):
            raise ValueError(f"axis {axis} is out of bounds for rotation with shape {q.shape[:-1]}.")
        axis = tuple(sorted({a % lead for a in axis}))
        outer = q[..., :, None] * q[..., None, :]
        if weights is not None:
            w = _float_array(weights)
            if np.any(w < 0):
                raise ValueError("`weights` must be non-negative.")
            try:
                np.broadcast_shapes(q.shape[:-1], w.shape)
            except ValueError:
                raise ValueError(
                    "Expected `weights` to be broadcastable to rotation shape, got shape "
                    f"{w.shape} for {q.shape[:-1]} rotations."
                ) from None
            outer = w[..., None, None] * outer
        keep = tuple(i for i in range(lead) if i not in axis)
        k = np.moveaxis(outer, keep + axis, tuple(range(lead)))
        k = k.reshape(k.shape[: len(keep)] + (-1, 4, 4)).mean(axis=-3)
        return Rotation._from_raw_quat(np.ascontiguousarray(np.linalg.eigh(k)[1][..., -1]))

    def reduce(self, left: Optional["Rotation"] = None, right: Optional["Rotation"] = None, return_indices=False):
        """The member l p r of each rotation's class closest to the identity
        (largest |w|), l from left and r from right (both or either)."""
        if left is None and right is None:
            reduced = Rotation._from_raw_quat(self._quat.copy())
            return (reduced, None, None) if return_indices else reduced
        p = self._quat.reshape(-1, 4)
        lq = left._quat.reshape(-1, 4) if left is not None else _IDENTITY[None]
        rq = right._quat.reshape(-1, 4) if right is not None else _IDENTITY[None]
        # |w| of l_i p r_k for every (i, k): w = (l p r)_w, all pairs at once.
        lp = _compose(lq[:, None, None, :], p[None, :, None, :])  # (L, P, 1, 4)
        w = np.abs(_compose(lp, rq[None, None, :, :])[..., 3])  # (L, P, R)
        flat = np.moveaxis(w, 1, 0).reshape(p.shape[0], -1)
        best = np.argmax(flat, axis=1)
        li, ri = best // rq.shape[0], best % rq.shape[0]
        out = _compose(lq[li], _compose(p, rq[ri]))
        reduced = Rotation._from_raw_quat(out[0] if self._single else out.reshape(self._quat.shape))
        if not return_indices:
            return reduced
        if self._single:
            li, ri = li[0], ri[0]
        return reduced, (li if left is not None else None), (ri if right is not None else None)

    @classmethod
    def create_group(cls, group: str, axis: str = "Z") -> "Rotation":
        """The rotations of a point group: 'I', 'O', 'T', 'Dn' or 'Cn' (n an
        integer), the D and C groups about `axis` ('X', 'Y' or 'Z')."""
        kind, elements = group_elements(group, axis)
        return Rotation.from_rotvec(elements) if kind == "rotvec" else elements

    # ----- indexing and shapes
    def __getitem__(self, indexer) -> "Rotation":
        if self._single:
            raise TypeError("Single rotation is not subscriptable.")
        if isinstance(indexer, np.ndarray) and indexer.dtype.kind in "iu" and self._quat.shape[0] == 0:
            raise IndexError("cannot do a non-empty take from an empty axes.")
        if isinstance(indexer, tuple):
            q = self._quat[indexer + (Ellipsis,)] if Ellipsis not in indexer else self._quat[indexer]
        elif isinstance(indexer, np.ndarray) and indexer.dtype == bool:
            q = self._quat[indexer]
        else:
            q = self._quat[indexer, ...]
        if q.shape[-1] != 4:
            raise IndexError("the index reaches into the quaternions' components")
        return Rotation._from_raw_quat(np.array(q, copy=True))

    def __setitem__(self, indexer, value: "Rotation"):
        if self._single:
            raise TypeError("Single rotation is not subscriptable.")
        if not isinstance(value, Rotation):
            raise TypeError("value must be a Rotation object")
        self._quat[indexer, ...] = value._quat

    def __len__(self) -> int:
        if self._single:
            raise TypeError("Single rotation has no len().")
        return self._quat.shape[0]

    def __bool__(self) -> bool:
        return True

    def __iter__(self) -> Iterator["Rotation"]:
        if self._single:
            raise TypeError("Single rotation is not iterable.")
        for i in range(self._quat.shape[0]):
            yield Rotation._from_raw_quat(self._quat[i].copy())

    @property
    def single(self) -> bool:
        """Whether this is a single rotation (not a stack, even of one)."""
        return self._single

    @property
    def shape(self) -> tuple:
        """The stack's leading shape; () for a single rotation."""
        return self._quat.shape[:-1]

    # ----- construction
    @staticmethod
    def concatenate(rotations) -> "Rotation":
        """The rotations of several Rotation objects, stacked along the first axis."""
        if isinstance(rotations, Rotation):
            return Rotation(rotations._quat, normalize=False, copy=True)
        rotations = list(rotations)
        if not all(isinstance(r, Rotation) for r in rotations):
            raise TypeError("input must contain Rotation objects only")
        return Rotation._from_raw_quat(np.concatenate([np.atleast_2d(r._quat) for r in rotations]))

    @staticmethod
    def identity(num: Optional[int] = None, *, shape=None) -> "Rotation":
        """The identity: one, num of them, or a stack of the given shape."""
        lead = _leading_shape(num, shape)
        q = _IDENTITY.copy() if lead is None else np.tile(_IDENTITY, lead + (1,))
        return Rotation._from_raw_quat(q)

    @staticmethod
    def random(num: Optional[int] = None, rng=None, *, shape=None, random_state=None) -> "Rotation":
        """Rotations uniform on SO(3): one, num of them, or a stack of the given
        shape. rng is a seed or a numpy Generator (random_state: scipy's
        former name, a seed or a RandomState)."""
        if random_state is not None:
            if rng is not None:
                raise TypeError("random() got both `rng` and `random_state`")
            generator = (
                random_state
                if isinstance(random_state, (np.random.RandomState, np.random.Generator))
                else np.random.RandomState(random_state)
            )
        else:
            generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        lead = _leading_shape(num, shape)
        # A standard normal 4-vector's direction is uniform on the 3-sphere,
        # so its quaternion is uniform on SO(3) (Haar measure).
        sample = generator.normal(size=(1 if lead is None else int(np.prod(lead)), 4))
        q = _kernel(_core._quat_normalize, (sample.shape[0],), (4,), sample)
        return Rotation._from_raw_quat(q[0] if lead is None else q.reshape(lead + (4,)))

    @staticmethod
    def align_vectors(a, b, weights=None, return_sensitivity: bool = False):
        """scipy's align_vectors: the rotation R minimising Σ w |a_i − R b_i|²
        (vectors weighted by their lengths), the root of that sum, and with
        return_sensitivity the sensitivity matrix. One infinite weight (or a
        single pair) aligns that pair exactly. For rotkit's covariance and its
        three methods: rotkit.align_vectors."""
        quat, *rest = align_vectors_scipy(a, b, weights, return_sensitivity)
        return (Rotation._from_raw_quat(quat), *rest)

    # ----- Python protocols
    def __getstate__(self):
        return (self._quat, self._single)

    def __setstate__(self, state):
        quat, single = state
        self._quat = np.array(quat, dtype=np.float64, copy=True)
        self._single = bool(single) and self._quat.ndim == 1

    def __repr__(self) -> str:
        lines = repr(self.as_matrix()).splitlines()
        lines[1:] = [" " * 21 + line for line in lines[1:]]
        return "Rotation.from_matrix(" + "\n".join(lines) + ")"


def _davenport_order(order: str) -> bool:
    """True for an extrinsic Davenport order, False for an intrinsic one."""
    if order in ("e", "extrinsic"):
        return True
    if order in ("i", "intrinsic"):
        return False
    raise ValueError(
        "order should be 'e'/'extrinsic' for extrinsic sequences or 'i'/'intrinsic' for intrinsic "
        f"sequences, got {order}"
    )


class Slerp:
    """Spherical linear interpolation of rotations (scipy's Slerp): between
    consecutive key rotations, a rotation about a fixed axis at constant
    angular velocity."""

    def __init__(self, times, rotations: Rotation):
        if not isinstance(rotations, Rotation):
            raise TypeError("`rotations` must be a `Rotation` instance.")
        if rotations.single or len(rotations) <= 1:
            raise ValueError("`rotations` must be a sequence of at least 2 rotations.")
        if rotations._quat.ndim > 2:
            raise ValueError("Rotations with more than 1 leading dimension are not supported.")
        t = _float_array(times)
        if t.ndim != 1:
            raise ValueError(f"Expected times to be specified in a 1 dimensional array, got {t.ndim} dimensions.")
        if t.shape[0] != len(rotations):
            raise ValueError(
                "Expected number of rotations to be equal to number of timestamps given, got "
                f"{len(rotations)} rotations and {t.shape[0]} timestamps."
            )
        self.times = t
        self.timedelta = np.diff(t)
        if np.any(self.timedelta <= 0):
            raise ValueError("Times must be in strictly increasing order.")
        self.rotations = rotations[:-1]
        self.rotvecs = (self.rotations.inv() * rotations[1:]).as_rotvec()

    def __call__(self, times) -> Rotation:
        """The interpolated rotations at times (a scalar gives a single one)."""
        t = _float_array(times)
        if t.ndim > 1:
            raise ValueError("`times` must be at most 1-dimensional.")
        single = t.ndim == 0
        t = np.atleast_1d(t)
        index = np.searchsorted(self.times, t, side="left")
        index[t == self.times[0]] = 1
        if np.any(index < 1) or np.any(index >= len(self.times)) and np.any(t > self.times[-1]):
            raise ValueError("Interpolation times must be within the range [{}, {}], both inclusive.".format(
                self.times[0], self.times[-1]))
        index -= 1
        alpha = (t - self.times[index]) / self.timedelta[index]
        result = self.rotations[index] * Rotation.from_rotvec(self.rotvecs[index] * alpha[:, None])
        return result[0] if single else result
