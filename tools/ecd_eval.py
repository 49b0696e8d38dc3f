"""The Eurasian Cities Dataset's horizon benchmark (Lezama et al. 2014's
protocol, as the dataset's README states it), on rotkit's estimates.

    python tools/ecd_eval.py DATASET_DIR [--per-image] [--no-exif]
                             [--principal-distance-from-truth] [--json OUT]

Each image goes through rotkit.legoland.estimate_image, which computes what
`rotkit-legoland --json IMAGE` computes (no principal distance, the image
centre as principal point, unless told). Per image: the horizon error (the
largest vertical distance between the estimated and the true horizon at
x = 1 and x = W, 1-based, over the height H), the zenith error (the angle
between the estimated vertical direction and the true zenith's ray, both
through the estimate's camera), where c came from, and the status. Over the
set: the horizon AUC (the area under the cumulative error curve up to 0.25,
over 0.25, the trapezoid rule over the sorted errors and (0.25, 1), no
point at the origin; an image without an estimate counts as above 0.25),
the median errors and the c sources; and the tail: each image whose horizon
is off by more than TAIL of the height, with its status and the error in
its own reported σ (|z|, the worse edge), which an honest σ keeps ≤ 3.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import sys
from collections import Counter
from typing import Optional, Sequence

import numpy as np

# The protocol's upper limit of the horizon error, in image heights.
LIMIT = 0.25
# Horizon errors beyond this (image heights) are listed as the tail.
TAIL = 0.1


def horizon_auc(errors: Sequence[Optional[float]], limit: float = LIMIT) -> float:
    """The area under the cumulative distribution of the errors from 0 to
    `limit`, over `limit`: the sorted errors clipped at the limit, the
    points (e_i, i/n) and (limit, 1), the trapezoid rule, no point at the
    origin. None (no estimate) counts as an error above the limit."""
    n = len(errors)
    if n == 0:
        raise ValueError("no errors")
    e = sorted(min(limit, x) if x is not None and math.isfinite(x) else limit for x in errors)
    xs = e + [limit]
    ys = [(i + 1) / n for i in range(n)] + [1.0]
    area = sum((xs[i + 1] - xs[i]) * (ys[i] + ys[i + 1]) / 2 for i in range(len(xs) - 1))
    return area / limit


def line_y(line: Sequence[float], x: float) -> float:
    a, b, c = line
    return -(a * x + c) / b


def zero_based(line: Sequence[float]) -> tuple:
    """The dataset's 1-based line [a, b, c] in 0-based pixels (x_1based =
    x_0based + 1)."""
    a, b, c = line
    return (a, b, c + a + b)


def horizon_error(estimated: Sequence[float], truth: Sequence[float], width: int, height: int) -> float:
    """The protocol's error of a horizon [a, b, c] in 0-based pixels (rotkit's)
    against the dataset's 1-based one: the larger vertical distance at the
    left and right edges, over the height."""
    truth0 = zero_based(truth)
    return max(abs(line_y(estimated, x) - line_y(truth0, x)) for x in (0.0, width - 1.0)) / height


def horizon_z(estimated: Sequence[float], sigma: Sequence[Optional[float]], truth: Sequence[float],
              width: int) -> Optional[float]:
    """The horizon's error in its own reported 1-sigma heights at the left
    and right edges (rotkit's `horizon_sigma`, pixels): the larger of the
    two |z|; None without a σ."""
    if sigma is None or any(s is None or not s > 0 for s in sigma):
        return None
    truth0 = zero_based(truth)
    return max(abs(line_y(estimated, x) - line_y(truth0, x)) / s for x, s in zip((0.0, width - 1.0), sigma))


def zenith_error_deg(record: dict, zenith_1based: Sequence[float]) -> Optional[float]:
    """The angle between the estimate's vertical direction (the Atlanta
    estimate's, whose horizon is scored; else the rotation's column nearest
    the image's y axis) and the ray of the true zenith, both through the
    estimate's principal point and distance."""
    if record.get("vertical"):
        vertical = np.array(record["vertical"]["direction"])
    elif record["rotation"] is not None:
        r = np.array(record["rotation"])
        vertical = r[:, int(np.argmax(np.abs(r[1])))]
    else:
        return None
    px, py = record["principal_point"]
    c = record["principal_distance"]
    ray = np.array([zenith_1based[0] - 1 - px, zenith_1based[1] - 1 - py, c])
    cosine = abs(vertical @ ray) / np.linalg.norm(ray)
    return math.degrees(math.acos(min(1.0, cosine)))


def evaluate(root: str, exif: bool = True, c_from_truth: bool = False) -> list[dict]:
    from rotkit import legoland

    rows = []
    with open(os.path.join(root, "index.csv"), newline="") as f:
        for row in csv.DictReader(f):
            name, width, height = row["name"], int(row["width"]), int(row["height"])
            truth = tuple(float(row[k]) for k in ("hor_a", "hor_b", "hor_c"))
            zenith = (float(row["zenith_x"]), float(row["zenith_y"]))
            c = float(row["f_implied"]) if c_from_truth else None
            record = legoland.estimate_image(os.path.join(root, "images", name + ".jpg"), principal_distance=c,
                                             exif=exif).as_dict()
            error = z = None
            if record["horizon"] is not None:
                error = horizon_error(record["horizon"], truth, width, height)
                z = horizon_z(record["horizon"], record["horizon_sigma"], truth, width)
            rows.append({
                "name": name,
                "status": record["status"],
                "horizon_error": error,
                "horizon_z": z,
                "zenith_error_deg": zenith_error_deg(record, zenith),
                "principal_distance": record["principal_distance"],
                "principal_distance_source": record["principal_distance_source"],
                "principal_distance_sigma": record["principal_distance_sigma"],
                "f_implied": float(row["f_implied"]),
                "segments": record["segment_counts"]["used"],
            })
    return rows


def summary(rows: list[dict]) -> dict:
    errors = [r["horizon_error"] for r in rows]
    zenith = [r["zenith_error_deg"] for r in rows if r["zenith_error_deg"] is not None]
    c_errors = [abs(r["principal_distance"] / r["f_implied"] - 1) for r in rows]
    return {
        "images": len(rows),
        "horizon_auc": horizon_auc(errors),
        "horizon_error_median": statistics.median(e if e is not None else math.inf for e in errors),
        "zenith_error_median_deg": statistics.median(zenith) if zenith else None,
        "c_error_median": statistics.median(c_errors),
        "c_sources": dict(Counter(r["principal_distance_source"] for r in rows)),
        "no_estimate": sum(r["status"] not in ("ok", "ambiguous") for r in rows),
        "ambiguous": sum(r["status"] == "ambiguous" for r in rows),
        "tail": [{"name": r["name"], "status": r["status"], "horizon_error": r["horizon_error"], "horizon_z": r["horizon_z"]}
                 for r in rows if r["horizon_error"] is not None and r["horizon_error"] > TAIL],
    }


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", help="the dataset's folder (index.csv, images/)")
    parser.add_argument("--per-image", action="store_true", help="print each image's errors")
    parser.add_argument("--no-exif", action="store_true", help="ignore EXIF (as rotkit-legoland --no-exif)")
    parser.add_argument("--principal-distance-from-truth", action="store_true",
                        help="give each image the c its ground truth implies (f_implied), for comparison")
    parser.add_argument("--json", help="write the per-image rows and the summary to this file")
    args = parser.parse_args(argv)
    rows = evaluate(args.dataset, exif=not args.no_exif, c_from_truth=args.principal_distance_from_truth)
    s = summary(rows)
    if args.per_image:
        for r in rows:
            e = "none" if r["horizon_error"] is None else f"{r['horizon_error']:.4f}"
            z = "none" if r["zenith_error_deg"] is None else f"{r['zenith_error_deg']:.2f}°"
            hz = "none" if r["horizon_z"] is None else f"{r['horizon_z']:.1f}"
            print(f"{r['name']}: {r['status']}, horizon error {e} H (|z| {hz}), zenith {z}, c {r['principal_distance']:.0f} px "
                  f"({r['principal_distance_source']}; implied {r['f_implied']:.0f}), {r['segments']} segments")
    print(f"ECD, {s['images']} images: horizon AUC {s['horizon_auc']:.4f}, median horizon error "
          f"{s['horizon_error_median']:.4f} H, median zenith error {s['zenith_error_median_deg']:.2f}°, "
          f"median |c/f_implied - 1| {100 * s['c_error_median']:.1f} %, no estimate {s['no_estimate']}, "
          f"ambiguous {s['ambiguous']}, c from {s['c_sources']}")
    uncovered = sum(1 for t in s["tail"] if t["status"] == "ok" and not (t["horizon_z"] is not None and t["horizon_z"] <= 3))
    print(f"beyond {TAIL} H: {len(s['tail'])} images, {uncovered} of them ok with |z| > 3 (their sigma does not cover it)")
    for t in s["tail"]:
        z = "none" if t["horizon_z"] is None else f"{t['horizon_z']:.1f}"
        print(f"  {t['name']}: {t['status']}, {t['horizon_error']:.3f} H, |z| {z}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"images": rows, "summary": s}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
