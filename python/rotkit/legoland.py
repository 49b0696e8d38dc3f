"""A camera's rotation from the straight lines of one image of a Manhattan
("legoland") scene: LSD segments in, the rotation whose columns are the
three scene directions in the camera frame out, with its covariance, the
evidence that the image holds one, and the interior orientation used.

    image = rotkit.legoland.read_image("photo.jpg")
    segments = rotkit.legoland.detect_segments(image)
    e = rotkit.legoland.estimate(segments, image.shape[1::-1])
    if e.ok:
        print(e.rotation.as_matrix(), e.principal_distance)
"""

from __future__ import annotations

import dataclasses
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from ._core import _legoland_estimate, demo_scene, detect_segments, read_image
from ._rotation import Rotation

__all__ = ["Estimate", "demo_scene", "detect_segments", "estimate", "read_image"]


@dataclasses.dataclass(frozen=True)
class Estimate:
    """The fields of the C++ ManhattanEstimate, and the interior orientation.

    ``status`` is one of ok, too_few_segments, no_pronounced_peak,
    one_direction_only, no_structure; without an estimate ``rotation`` is
    None and the arrays are NaN. ``labels[i]`` is 0 for background and k =
    1..3 for the rotation's column k. ``principal_distance_source`` is
    given, exif (the prior alone), vanishing_points, exif+vanishing_points
    or assumed. ``horizon`` is the image line [a, b, c] (a x + b y + c = 0)
    and ``horizon_sigma`` its 1-sigma height at the left and right image
    edges (NaN without an estimate or an image size). Picklable.
    """

    status: str
    message: str
    method: str
    rotation: Optional[Rotation]
    covariance: np.ndarray
    vanishing_points: np.ndarray
    labels: np.ndarray
    directions_found: int
    support: Tuple[int, int, int]
    sigma0: float
    log10_nfa: float
    direction_log10_nfa: np.ndarray
    other_directions: list
    principal_point: np.ndarray
    principal_point_source: str
    principal_distance: float
    principal_distance_source: str
    principal_distance_sigma: float
    principal_distance_note: str
    horizon: np.ndarray
    horizon_sigma: np.ndarray

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def as_dict(self) -> dict[str, Any]:
        """Plain Python values (lists, floats, None), e.g. for JSON."""
        out: dict[str, Any] = {}
        for field in dataclasses.fields(self):
            out[field.name] = _plain(getattr(self, field.name))
        return out


def _plain(value: Any) -> Any:
    if isinstance(value, Rotation):
        return value.as_matrix().tolist()
    if isinstance(value, np.ndarray):
        return [None if isinstance(v, float) and v != v else v for v in value.ravel().tolist()] \
            if value.ndim == 1 else [_plain(row) for row in value]
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def estimate(
    segments: Any,
    image_size: Optional[Sequence[float]],
    principal_distance: Optional[float] = None,
    principal_point: Optional[Sequence[float]] = None,
    method: str = "grouping",
    principal_distance_prior: Optional[Sequence[float]] = None,
    segment_covariances: Any = None,
) -> Estimate:
    """The Manhattan estimate of segments (N, 4) of an image of image_size
    (width, height), as ``rotkit-legoland`` computes it.

    The principal point defaults to the image centre; without a principal
    distance it is estimated from the vanishing points, fused with
    ``principal_distance_prior`` = (c, sigma) in pixels when given (e.g.
    from the photograph's EXIF focal length); ``principal_distance_source``
    says where c came from, and the covariance includes its uncertainty. ``method`` is
    "grouping" (paper 4.2) or "sphere" (paper 4.3). ``segment_covariances``
    (N, 2, 2), as ``detect_segments(..., return_covariance=True)`` gives
    them, are the segments' own covariances (NaN: none; the noise model's
    endpoint sigma stands in). Bad input is a
    ValueError; an image that holds no estimate is not an error: see
    ``status``.
    """
    size = None if image_size is None else _pair(image_size, "image_size")
    point = None if principal_point is None else _pair(principal_point, "principal_point")
    prior = None if principal_distance_prior is None else _pair(principal_distance_prior, "principal_distance_prior")
    return Estimate(**_legoland_estimate(segments, size, principal_distance, point, prior, method, segment_covariances))


def _pair(value: Any, name: str) -> Tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers, got {value!r}") from None
    return a, b
