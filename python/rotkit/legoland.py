"""A camera's rotation from the straight lines of one image of a Manhattan
("legoland") scene: segments in, the rotation whose columns are the three
scene directions in the camera frame out, with its covariance, the evidence
that the image holds one, and the interior orientation used.

    e = rotkit.legoland.estimate_image("photo.jpg")        # as rotkit-legoland photo.jpg
    if e.ok:
        print(e.rotation.as_matrix(), e.principal_distance)
    e.as_dict()   # the command line's --json object, key for key

or in steps, on a numpy image:

    image = rotkit.legoland.read_image("photo.jpg")
    segments, covariances = rotkit.legoland.detect_segments(image, return_covariance=True)
    e = rotkit.legoland.estimate(segments, image.shape, segment_covariances=covariances)
"""

from __future__ import annotations

import copy
import json
import os
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import _core
from ._core import demo_scene, detect_segments
from ._rotation import Rotation

__all__ = ["Estimate", "TrackedEstimate", "Tracker", "demo_scene", "detect_segments", "estimate", "estimate_image",
           "read_image", "upright"]


class Estimate:
    """One estimate: the record ``rotkit-legoland --json`` prints for the same
    input (``as_dict()``, key for key, made by the same C++ function), and
    its main values as attributes.

    ``status`` is one of ok, ambiguous, too_few_segments,
    no_pronounced_peak, one_direction_only, no_structure; without an
    estimate ``rotation`` is None and the arrays are NaN. ``ambiguous``: the
    image holds another frame the evidence test cannot reject; ``rotation``
    is the best frame and ``alternatives`` lists the others, best first
    (``has_rotation`` is true for ok and ambiguous). ``labels[i]`` is 0 for background and k =
    1..3 for the rotation's column k. ``principal_distance_source`` is
    given, exif (the prior alone), vanishing_points, exif+vanishing_points
    or assumed. ``model`` is the scene model the evidence prefers, manhattan
    or atlanta (one vertical and any number of horizontal directions:
    ``vertical`` a unit direction, ``horizontal`` an (n, 3) array, best
    supported first). ``horizon`` is the image line [a, b, c]
    (a x + b y + c = 0), the Atlanta estimate's, and ``horizon_sigma`` its
    1-sigma height at the left and right image edges (NaN without an
    estimate or an image size). Picklable.
    """

    __slots__ = ("_record",)

    def __init__(self, record: dict[str, Any]):
        self._record = record

    def __getstate__(self):
        return self._record

    def __setstate__(self, record):
        self._record = record

    def __repr__(self) -> str:
        return f"Estimate(status={self.status!r}, message={self.message!r}, input={self._record.get('input')!r})"

    def as_dict(self) -> dict[str, Any]:
        """The command line's JSON object for this input (plain values; a copy)."""
        return copy.deepcopy(self._record)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def has_rotation(self) -> bool:
        """ok or ambiguous: ``rotation`` is the (best) frame's."""
        return self._record["rotation"] is not None

    @property
    def status(self) -> str:
        return self._record["status"]

    @property
    def message(self) -> str:
        return self._record["message"]

    @property
    def method(self) -> str:
        return self._record["method"]

    @property
    def rotation(self) -> Optional[Rotation]:
        m = self._record["rotation"]
        return None if m is None else Rotation.from_matrix(np.array(m), assume_valid=True)

    @property
    def covariance(self) -> np.ndarray:
        """The rotation's covariance (3, 3), rad², of its left error vector."""
        return _array(self._record["rotation_covariance"], (3, 3))

    @property
    def vanishing_points(self) -> np.ndarray:
        """Homogeneous (x, y, w) of the rotation's three columns, as rows (3, 3)."""
        return _array(self._record["vanishing_points"], (3, 3))

    @property
    def labels(self) -> np.ndarray:
        return np.array(self._record["labels"], dtype=np.int32)

    @property
    def segments(self) -> np.ndarray:
        """The segments estimated from (N, 4), as the record lists them."""
        return np.array(self._record["segments"], dtype=float).reshape(-1, 4)

    @property
    def directions_found(self) -> int:
        return self._record["directions_found"]

    @property
    def support(self) -> Tuple[int, int, int]:
        return tuple(self._record["support"])

    @property
    def sigma0(self) -> float:
        return _number(self._record["sigma0"])

    @property
    def log10_nfa(self) -> float:
        return _number(self._record["log10_nfa"])

    @property
    def direction_log10_nfa(self) -> np.ndarray:
        return _array(self._record["direction_log10_nfa"], (3,))

    @property
    def other_directions(self) -> list:
        return copy.deepcopy(self._record["other_directions"])

    @property
    def alternatives(self) -> list:
        """The competing frames of an ambiguous estimate, best first (empty
        otherwise): dicts with ``rotation`` (a Rotation), ``covariance``
        (3, 3), ``log10_nfa``, ``log10_ratio`` (log10 of the Bayes factor
        against the best frame, ≤ 0) and ``support``."""
        return [
            {
                "rotation": Rotation.from_matrix(np.array(a["rotation"]), assume_valid=True),
                "covariance": _array(a["rotation_covariance"], (3, 3)),
                "log10_nfa": _number(a["log10_nfa"]),
                "log10_ratio": _number(a["log10_ratio"]),
                "support": tuple(a["support"]),
            }
            for a in self._record["alternatives"]
        ]

    @property
    def principal_point(self) -> np.ndarray:
        return np.array(self._record["principal_point"], dtype=float)

    @property
    def principal_point_source(self) -> str:
        return self._record["principal_point_source"]

    @property
    def principal_distance(self) -> float:
        return float(self._record["principal_distance"])

    @property
    def principal_distance_source(self) -> str:
        return self._record["principal_distance_source"]

    @property
    def principal_distance_sigma(self) -> float:
        return float(self._record["principal_distance_sigma"])

    @property
    def principal_distance_note(self) -> str:
        return self._record["principal_distance_note"]

    @property
    def model(self) -> str:
        return self._record["model"]

    @property
    def vertical(self) -> np.ndarray:
        v = self._record["vertical"]
        return _array(None if v is None else v["direction"], (3,))

    @property
    def horizontal(self) -> np.ndarray:
        h = self._record["horizontal"] or []
        return np.array([[_number(x) for x in d["direction"]] for d in h]).reshape(len(h), 3)

    @property
    def horizon(self) -> np.ndarray:
        return _array(self._record["horizon"], (3,))

    @property
    def horizon_sigma(self) -> np.ndarray:
        return _array(self._record["horizon_sigma"], (2,))


def _number(value) -> float:
    return float("nan") if value is None else float(value)


def _array(value, shape) -> np.ndarray:
    """A record's list as a float array of `shape`, NaN for null (or all NaN)."""
    if value is None:
        return np.full(shape, np.nan)
    return np.array([[_number(v) for v in row] for row in value] if len(shape) == 2 else [_number(v) for v in value])


def read_image(path: str | os.PathLike) -> np.ndarray:
    """The image at path as an RGB (H, W, 3) uint8 array, decoded as the
    command line decodes it (OpenCV, with its EXIF orientation applied)."""
    return _core.read_image(os.fspath(path))


def estimate(
    segments: Any,
    image_shape: Optional[Sequence[int]],
    principal_distance: Optional[float] = None,
    principal_point: Optional[Sequence[float]] = None,
    method: str = "grouping",
    principal_distance_prior: Optional[Sequence[float]] = None,
    segment_covariances: Any = None,
    distortion: Optional[float] = None,
    estimate_distortion: bool = True,
) -> Estimate:
    """The Manhattan estimate of segments (N, 4) of an image of numpy shape
    ``image_shape`` = (height, width) (``image.shape`` itself will do), or
    None for segments without an image.

    The principal point defaults to the image centre; without a principal
    distance it is estimated from the vanishing points, fused with
    ``principal_distance_prior`` = (c, sigma) in pixels when given (e.g.
    from the photograph's EXIF focal length: ``estimate_image`` reads it);
    ``principal_distance_source`` says where c came from, and the covariance
    includes its uncertainty. ``method`` is "grouping" (paper 4.2) or
    "sphere" (paper 4.3). ``segment_covariances`` (N, 2, 2), as
    ``detect_segments(..., return_covariance=True)`` gives them, are the
    segments' own covariances (NaN: none; the noise model's endpoint sigma
    stands in). The lens's radial distortion (kappa of the division model
    over the half-diagonal, as ``rotkit-legoland --distortion``) is
    ``distortion`` when given, else estimated from the lines
    (``estimate_distortion=False`` is ``--no-distortion``: a pinhole); the
    record's ``distortion``, ``distortion_sigma`` and ``distortion_source``
    say which. Bad input is a ValueError; an image that holds no estimate is
    not an error: see ``status``.
    """
    size = _image_size(image_shape)
    point = None if principal_point is None else _pair(principal_point, "principal_point")
    prior = None if principal_distance_prior is None else _pair(principal_distance_prior, "principal_distance_prior")
    text = _core._legoland_estimate(segments, size, principal_distance, point, prior, method, segment_covariances, "",
                                    distortion, bool(estimate_distortion))
    return Estimate(json.loads(text))


def estimate_image(
    path: str | os.PathLike,
    principal_distance: Optional[float] = None,
    principal_point: Optional[Sequence[float]] = None,
    method: str = "grouping",
    exif: bool = True,
    detector: str = "lsd",
    min_length: float = 20.0,
    refine: bool = True,
    calibration: Optional[str | os.PathLike] = None,
    fisheye: bool = False,
    distortion: Optional[float] = None,
    estimate_distortion: bool = True,
) -> Estimate:
    """The estimate of an image file exactly as ``rotkit-legoland --json
    PATH`` computes it: the same decoding, the EXIF focal length as a prior
    of c (``exif=False`` is ``--no-exif``), the same detector and refit
    (``detector``, ``min_length``, ``refine=False`` is ``--no-refine``), the
    same estimate. ``calibration`` is ``--calibration FILE`` (OpenCV's
    calibration file; ``fisheye=True`` is ``--fisheye``): the segments
    undistorted, c and the principal point from it. ``distortion`` is
    ``--distortion K``, ``estimate_distortion=False`` ``--no-distortion``
    (without either, kappa is estimated from the lines). ``as_dict()`` is
    the command line's JSON object."""
    point = None if principal_point is None else _pair(principal_point, "principal_point")
    calibration_path = None if calibration is None else os.fspath(calibration)
    text = _core._legoland_estimate_image(os.fspath(path), principal_distance, point, method, bool(exif), detector,
                                          float(min_length), bool(refine), calibration_path, bool(fisheye), distortion,
                                          bool(estimate_distortion))
    return Estimate(json.loads(text))


def upright(image: np.ndarray, estimate: Estimate, mode: str = "vertical", crop: str = "whole") -> np.ndarray:
    """The upright picture of ``image`` (RGB uint8, as ``read_image`` returns
    it) for its ``estimate``, as ``rotkit-legoland --upright`` writes it:
    ``mode="vertical"`` turns the virtual camera so that the scene's vertical
    is the picture's vertical and the horizon level (c kept), ``"level"``
    only levels the horizon; ``crop="whole"`` keeps all of the picture,
    ``"valid"`` the largest centred rectangle of picture pixels. Raises
    ValueError for an estimate that is not ok, and for an estimate of
    undistorted segments (``calibration=``), whose picture this does not
    undistort."""
    record = estimate.as_dict()
    if record["status"] != "ok":
        raise ValueError(f"the estimate is {record['status']}, so no frame says which way is up")
    if record.get("distortion_source") == "calibration":
        raise ValueError("the estimate is of undistorted segments: use rotkit-legoland --upright with --calibration")
    rotation = [float(v) for row in record["rotation"] for v in row]
    point = _pair(record["principal_point"], "principal_point")
    # the lens's kappa, as the estimate found or was given it (the picture is undistorted by it first)
    kappa = float(record.get("distortion") or 0.0)
    return _core._legoland_upright(np.ascontiguousarray(image), rotation, point, float(record["principal_distance"]),
                                   kappa, mode, crop)


def _image_size(image_shape: Optional[Sequence[int]]) -> Optional[Tuple[float, float]]:
    """(width, height) of numpy's (height, width[, channels]), or None."""
    if image_shape is None:
        return None
    shape = tuple(image_shape)
    if len(shape) not in (2, 3):
        raise ValueError(f"image_shape must be numpy's (height, width) or (height, width, channels), got {shape!r}")
    height, width = _pair(shape[:2], "image_shape")
    return (width, height)


def _pair(value: Any, name: str) -> Tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers, got {value!r}") from None
    return a, b


class TrackedEstimate:
    """One frame's answer of a ``Tracker``: ``status`` (tracked, reacquired,
    predicted or lost), ``rotation`` (the camera's against the first frame's
    Manhattan frame, keeping its columns; None while lost), ``covariance``
    (3, 3) of its left error, ``rate_deg`` (the rotation vector per frame),
    ``labels`` (per segment, 0 or the rotation's column 1..3), ``chi2`` of
    the frame against the prediction, ``frame_status`` and
    ``frame_rotation`` (the frame's own single-image estimate), ``gravity``,
    ``message``. ``as_dict()`` is the record."""

    __slots__ = ("_record",)

    def __init__(self, record: dict[str, Any]):
        self._record = record

    def as_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self._record)

    @property
    def status(self) -> str:
        return self._record["status"]

    @property
    def has_rotation(self) -> bool:
        return self._record["rotation"] is not None

    @property
    def rotation(self) -> Optional[Rotation]:
        r = self._record["rotation"]
        return None if r is None else Rotation.from_matrix(np.array(r))

    @property
    def covariance(self) -> np.ndarray:
        c = self._record["rotation_covariance"]
        return np.full((3, 3), np.nan) if c is None else np.array(c)

    @property
    def rate_deg(self) -> np.ndarray:
        return np.array(self._record["rate_deg"])

    @property
    def labels(self) -> np.ndarray:
        return np.array(self._record["labels"], dtype=int)

    @property
    def chi2(self) -> float:
        c = self._record["chi2"]
        return float("nan") if c is None else c

    @property
    def frame_status(self) -> str:
        return self._record["frame_status"]

    @property
    def frame_rotation(self) -> Optional[Rotation]:
        r = self._record["frame_rotation"]
        return None if r is None else Rotation.from_matrix(np.array(r))

    @property
    def frame_index(self) -> int:
        return self._record["frame_index"]

    @property
    def gravity(self) -> Optional[dict[str, Any]]:
        return copy.deepcopy(self._record["gravity"])

    @property
    def message(self) -> str:
        return self._record["message"]

    def __repr__(self) -> str:
        return f"TrackedEstimate(frame {self.frame_index}: {self.status})"


class Tracker:
    """The camera's rotation through the frames of a video (the C++
    ``rotkit::legoland::Tracker``, tracker.hpp): a Kalman filter on the
    rotation with a constant-rate model (``constant_rate``), whose process
    noise is ``process_noise_deg`` per frame on the rotation and
    ``rate_noise_deg`` per frame on the rate; the first frame's columns are
    kept; a frame without structure is predicted, and after
    ``max_predicted`` in a row the track is lost. One per sequence; call
    ``track`` for each frame in order::

        tracker = rotkit.legoland.Tracker()
        for image in frames:
            t = tracker.track(rotkit.legoland.detect_segments(image), image.shape, principal_distance=c)
            print(t.status, t.rotation.as_matrix())
    """

    def __init__(self, method: str = "grouping", process_noise_deg: float = 0.02, rate_noise_deg: float = 0.05,
                 constant_rate: bool = True, max_predicted: int = 15, gate_chi2: float = 16.266):
        self._tracker = _core._Tracker(method, float(process_noise_deg), float(rate_noise_deg), bool(constant_rate),
                                       int(max_predicted), float(gate_chi2))

    def track(self, segments: Any, image_shape: Optional[Sequence[int]], principal_distance: float,
              principal_point: Optional[Sequence[float]] = None, distortion: float = 0.0,
              segment_covariances: Any = None, gyro: Optional[Sequence[float]] = None, gyro_sigma_deg: float = 0.05,
              gravity: Optional[Sequence[float]] = None, gravity_sigma_deg: float = 1.0) -> TrackedEstimate:
        """The next frame's segments (N, 4) of an image of numpy shape
        ``image_shape`` (or None with a ``principal_point``), at principal
        distance ``principal_distance`` (pixels) and the lens's
        ``distortion`` kappa. ``gyro``: the camera's rotation vector since the
        last frame (radians, camera frame x right, y down, z forward: as
        integrating a gyroscope's rates gives it) with ``gyro_sigma_deg`` per
        axis; ``gravity``: the gravity direction in the camera frame (either
        sign) with ``gravity_sigma_deg``. Bad input is a ValueError."""
        size = _image_size(image_shape)
        point = None if principal_point is None else _pair(principal_point, "principal_point")
        g = None if gyro is None else _triple(gyro, "gyro")
        v = None if gravity is None else _triple(gravity, "gravity")
        text = self._tracker.track(segments, size, float(principal_distance), point, float(distortion),
                                   segment_covariances, g, float(gyro_sigma_deg), v, float(gravity_sigma_deg))
        return TrackedEstimate(json.loads(text))

    def reset(self) -> None:
        """Forgets the track: the next frame starts a new one."""
        self._tracker.reset()


def _triple(values: Any, name: str) -> Tuple[float, float, float]:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (3,):
        raise ValueError(f"{name} must have 3 components, got {np.asarray(values).shape}")
    return (float(v[0]), float(v[1]), float(v[2]))
