"""Upright pictures on the York Urban Database: how upright they are.

    python tools/upright_eval.py DATASET_DIR ROTKIT_LEGOLAND

Each image goes through `ROTKIT_LEGOLAND IMAGE --json --upright OUT` with
the dataset's principal distance and point. The hand-labelled segments of
the vertical direction (label 2) are mapped by the JSON's
`upright.homography`; their angle from the picture's vertical is the
measure, over all of them. So is the angle from level of the true horizon
(the ground truth's vertical column v, the line K^-T v, mapped by H^-T). The
same measure with the ground truth's own rotation is the labels' floor.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import tempfile

import numpy as np


def camera(root: str) -> np.ndarray:
    fields = {}
    for line in open(f"{root}/camera.txt"):
        if line.strip() and not line.startswith("#"):
            key, *values = line.split()
            fields[key] = values
    f, x0, y0 = float(fields["f_px"][0]), float(fields["ppx"][0]), float(fields["ppy"][0])
    return np.array([[f, 0, x0], [0, f, y0], [0, 0, 1]])


def vertical_tilts(h: np.ndarray, segments_csv: str) -> list[float]:
    """Degrees from the picture's vertical of the label-2 segments mapped by h."""
    out = []
    for r in csv.DictReader(open(segments_csv)):
        if r["label"] != "2":
            continue
        a = h @ np.array([float(r["x1"]), float(r["y1"]), 1.0])
        b = h @ np.array([float(r["x2"]), float(r["y2"]), 1.0])
        d = a[:2] / a[2] - b[:2] / b[2]
        out.append(math.degrees(math.atan2(abs(d[0]), abs(d[1]))))
    return out


def upright_turn(d: np.ndarray) -> np.ndarray:
    """The smallest rotation taking d (signed downward) to the y axis."""
    d = d if d[1] > 0 else -d
    axis = np.cross(d, [0.0, 1.0, 0.0])
    s, c = np.linalg.norm(axis), d[1]
    if s < 1e-15:
        return np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx


def summary(name: str, values: list[float]) -> str:
    v = np.array(values)
    return f"{name}: {len(v)}, median {np.median(v):.2f}°, 95th percentile {np.percentile(v, 95):.2f}°, largest {v.max():.2f}°"


def main(argv: list[str]) -> int:
    root, cli = argv[0], argv[1]
    k = camera(root)
    names = [r["name"] for r in csv.DictReader(open(f"{root}/index.csv"))]
    ours, floor, horizons, without = [], [], [], []
    with tempfile.TemporaryDirectory() as work:
        for name in names:
            run = subprocess.run([cli, f"{root}/images/{name}.jpg", "--json", "--principal-distance", str(k[0, 0]),
                                  "--principal-point", f"{k[0, 2]},{k[1, 2]}", "--upright", f"{work}/up.jpg"],
                                 capture_output=True, text=True)
            record = json.loads(run.stdout)
            truth = np.loadtxt(f"{root}/gt/{name}_R.txt")
            v = truth[:, int(np.argmax(np.abs(truth[1, :])))]
            floor += vertical_tilts(k @ upright_turn(v) @ np.linalg.inv(k), f"{root}/gt/{name}_segments.csv")
            if not record.get("upright"):
                without.append(f"{name} ({record['status']})")
                continue
            h = np.array(record["upright"]["homography"])
            ours += vertical_tilts(h, f"{root}/gt/{name}_segments.csv")
            line = np.linalg.inv(h).T @ (np.linalg.inv(k).T @ v)
            horizons.append(math.degrees(math.atan2(abs(line[0]), abs(line[1]))))
    print(f"{len(names)} images; without an upright picture: {', '.join(without) or 'none'}")
    print(summary("labelled vertical segments, upright", ours))
    print(summary("the same by the ground truth's rotation", floor))
    print(summary("the true horizon from level", horizons))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
