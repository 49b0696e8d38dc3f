"""Rotation.create_group: the rotation point groups as scipy names them,
'T' (12), 'O' (24), 'I' (60), the cyclic 'Cn' and the dihedral 'Dn' about a
coordinate axis. T, O and I are in scipy's orientation (the cube's axes along
x, y, z), element for element the same set as scipy's."""

from itertools import permutations, product

import numpy as np

_GOLDEN = (1 + np.sqrt(5)) / 2


def _even_permutations(values):
    """The 12 even permutations of four values."""
    out = []
    for p in permutations(range(4)):
        inversions = sum(p[i] > p[j] for i in range(4) for j in range(i + 1, 4))
        if inversions % 2 == 0:
            out.append([values[k] for k in p])
    return out


def _signed(rows):
    """Every sign choice of each row's non-zero entries, one of ±q kept
    (the first non-zero positive)."""
    out = set()
    for row in rows:
        nonzero = [i for i, v in enumerate(row) if v != 0]
        for signs in product((1, -1), repeat=len(nonzero)):
            q = list(row)
            for i, s in zip(nonzero, signs):
                q[i] = s * q[i]
            if q[nonzero[0]] > 0:
                out.add(tuple(q))
    return sorted(out, reverse=True)


def _tetrahedral():
    """The identity, the three half turns about the axes and the eight thirds
    of a turn about the cube's diagonals: quaternions (±½, ±½, ±½, ±½)."""
    return np.vstack([np.eye(4), np.array(_signed([[0.5, 0.5, 0.5, 0.5]]))])


def _octahedral():
    """T and the twelve quarter and half turns of (±1, ±1, 0, 0)/√2."""
    c = np.sqrt(0.5)
    rows = {tuple(r) for r in permutations([c, c, 0.0, 0.0])}
    return np.vstack([_tetrahedral(), np.array(_signed(sorted(rows)))])


def _icosahedral():
    """T and the 48 even permutations of (±φ, ±1, ±1/φ, 0)/2."""
    half = [0.5, 0.5 / _GOLDEN, _GOLDEN / 2, 0.0]
    return np.vstack([_tetrahedral(), np.array(_signed(_even_permutations(half)))])


def _cyclic(n, axis):
    v = np.zeros((n, 3))
    v[:, axis] = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return v


def _dihedral(n, axis):
    """Cn and n half turns about axes perpendicular to `axis`, π/n apart."""
    t = np.linspace(0, np.pi, n, endpoint=False)
    flips = np.pi * np.column_stack([np.zeros(n), np.cos(t), np.sin(t)])
    return np.vstack([_cyclic(n, axis), np.roll(flips, axis, axis=1)])


def create_group(group, axis="Z"):
    from ._rotation import Rotation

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
    if symbol == "T":
        return Rotation.from_quat(_tetrahedral())
    if symbol == "O":
        return Rotation.from_quat(_octahedral())
    if symbol == "I":
        return Rotation.from_quat(_icosahedral())
    return Rotation.from_rotvec(_cyclic(order, k) if symbol == "C" else _dihedral(order, k))
