"""rotkit: 3D rotations after Förstner (1999), exact at 0 and 180 degrees, and
legoland, a camera's rotation from the straight lines of one image.

The C++ library's Python face: ``Rotation`` (one or N rotations, scipy's
names, rotkit's conventions: quaternions w, x, y, z with w >= 0), ``mean``,
``align_vectors`` (with a covariance), the finite groups, and
``rotkit.legoland``. Batch loops run in C++ over numpy arrays.
"""

from ._core import (
    FiniteGroup,
    Rotation,
    align_vectors,
    icosahedral,
    mean,
    octahedral,
    tetrahedral,
)
from . import legoland

__version__ = "0.1.0"

__all__ = [
    "FiniteGroup",
    "Rotation",
    "align_vectors",
    "icosahedral",
    "legoland",
    "mean",
    "octahedral",
    "tetrahedral",
]
