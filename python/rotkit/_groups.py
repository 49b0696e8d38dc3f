"""Rotation.create_group: the rotation point groups as scipy names them,
'T' (12), 'O' (24), 'I' (60), the cyclic 'Cn' and the dihedral 'Dn' about a
coordinate axis. T, O and I are the native module's finite groups
(groups.hpp), in scipy's orientation (the cube's axes along x, y, z): the
same sets as scipy's (a test compares them). This module does not import
Rotation: Rotation.create_group wraps the rotation vectors of Cn and Dn."""

import numpy as np

from . import _core


def _cyclic(n, axis):
    v = np.zeros((n, 3))
    v[:, axis] = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return v


def _dihedral(n, axis):
    """Cn and n half turns about axes perpendicular to `axis`, π/n apart."""
    t = np.linspace(0, np.pi, n, endpoint=False)
    flips = np.pi * np.column_stack([np.zeros(n), np.cos(t), np.sin(t)])
    return np.vstack([_cyclic(n, axis), np.roll(flips, axis, axis=1)])


def group_elements(group, axis="Z"):
    """("rotation", the Rotation of T, O or I) or ("rotvec", the rotation
    vectors of Cn or Dn), with scipy's errors for bad arguments."""
    if not isinstance(group, str):
        raise ValueError("`group` argument must be a string")
    permitted = ["x", "y", "z", "X", "Y", "Z"]
    if axis not in permitted:
        raise ValueError("`axis` must be one of " + ", ".join(permitted))
    if group in ("I", "O", "T"):
        symbol, order = group, 1
    elif group[:1] in ("C", "D") and group[1:].isdigit():
        symbol, order = group[:1], int(group[1:])
    else:
        raise ValueError("`group` must be one of 'I', 'O', 'T', 'Dn', 'Cn'")
    if order < 1:
        raise ValueError("Group order must be positive")
    k = "xyz".index(axis.lower())
    finite = {"T": _core.tetrahedral, "O": _core.octahedral, "I": _core.icosahedral}
    if symbol in finite:
        return "rotation", finite[symbol]().elements()
    return "rotvec", _cyclic(order, k) if symbol == "C" else _dihedral(order, k)
