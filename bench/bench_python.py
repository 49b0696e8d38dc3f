"""rotkit's Python package against scipy.spatial.transform.Rotation, in the
same run: the time per element of the batch operations at N = 10^3, 10^5 and
10^6, and of one small call (from_quat + as_matrix of a single rotation).

    python bench/bench_python.py            # the full table
    python bench/bench_python.py --quick    # N = 10^3 only, a smoke run (CI)

Each figure is the median of repeated timings; the ratio is scipy's time
over rotkit's (above 1: rotkit is faster).
"""

import argparse
import statistics
import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation as SciPy

import rotkit


def median_seconds(f, repeat, min_time):
    times = []
    for _ in range(repeat):
        loops, start = 0, time.perf_counter()
        while True:
            f()
            loops += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        times.append(elapsed / loops)
    return statistics.median(times)


def cases(n, rng):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    ours, theirs = rotkit.Rotation.from_quat(q), SciPy.from_quat(q)
    ours2, theirs2 = rotkit.Rotation.from_quat(q[::-1].copy()), SciPy.from_quat(q[::-1].copy())
    m = theirs.as_matrix()
    e = theirs.as_euler("zyx")
    v = rng.normal(size=(n, 3))
    return [
        ("from_matrix", lambda: rotkit.Rotation.from_matrix(m), lambda: SciPy.from_matrix(m)),
        ("as_matrix", ours.as_matrix, theirs.as_matrix),
        ("from_quat", lambda: rotkit.Rotation.from_quat(q), lambda: SciPy.from_quat(q)),
        ("as_rotvec", ours.as_rotvec, theirs.as_rotvec),
        ("compose", lambda: ours * ours2, lambda: theirs * theirs2),
        ("from_euler", lambda: rotkit.Rotation.from_euler("zyx", e), lambda: SciPy.from_euler("zyx", e)),
        ("as_euler", lambda: ours.as_euler("zyx"), lambda: theirs.as_euler("zyx")),
        ("apply", lambda: ours.apply(v), lambda: theirs.apply(v)),
    ]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="N = 10^3 only, short timings")
    args = parser.parse_args()
    sizes = [1_000] if args.quick else [1_000, 100_000, 1_000_000]
    repeat, min_time = (3, 0.01) if args.quick else (7, 0.2)
    rng = np.random.default_rng(1)
    print(f"rotkit {rotkit.__version__} against scipy, per element (ns), median of {repeat}")
    print(f"{'operation':<12} {'N':>9} {'rotkit':>10} {'scipy':>10} {'scipy/rotkit':>13}")
    for n in sizes:
        for name, ours, theirs in cases(n, rng):
            a = median_seconds(ours, repeat, min_time) / n * 1e9
            b = median_seconds(theirs, repeat, min_time) / n * 1e9
            print(f"{name:<12} {n:>9} {a:>10.2f} {b:>10.2f} {b / a:>12.1f}×")
    q = np.array([0.5, 0.5, 0.5, 0.5])
    a = median_seconds(lambda: rotkit.Rotation.from_quat(q).as_matrix(), repeat, min_time) * 1e6
    b = median_seconds(lambda: SciPy.from_quat(q).as_matrix(), repeat, min_time) * 1e6
    print(f"one call: from_quat + as_matrix of one rotation: rotkit {a:.2f} µs, scipy {b:.2f} µs ({b / a:.1f}×)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
