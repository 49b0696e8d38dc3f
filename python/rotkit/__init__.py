"""rotkit: 3D rotations after Förstner (1999), exact at 0 and 180 degrees, and
legoland, a camera's rotation from the straight lines of one image.

The C++ library's Python face. ``Rotation`` and ``Slerp`` are drop-ins for
scipy.spatial.transform's (scipy's arguments, shapes and quaternion order
x, y, z, w), over rotkit's conversions; rotkit adds ``mean`` (four kinds,
with a dispersion), ``align_vectors`` (with a covariance), the finite groups,
Rodrigues and Cayley vectors, and ``rotkit.legoland``. Batch loops run in C++
over numpy arrays.
"""

from ._rotation import Rotation, Slerp
from ._core import (
    FiniteGroup,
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
    "Slerp",
    "align_vectors",
    "icosahedral",
    "legoland",
    "mean",
    "octahedral",
    "tetrahedral",
]
