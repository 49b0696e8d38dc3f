"""The figures of docs/: drawn from fresh runs of the project's own programs.

    python tools/docs_figures.py --build build/release --yud YUD_DIR --ecd ECD_DIR
                                 [--out docs/figures] [--subset N] [--quick]

- yud_cumulative.png: the cumulative rotation error of the grouping
  estimate on the York Urban images (rotkit-yud-eval --per-image, c given),
  LSD and EDLines, both refitted, at 20 px.
- ecd_horizon.png: the cumulative horizon error on the Eurasian Cities
  images (tools/ecd_eval.py, as rotkit-legoland computes it), with its AUC
  and Lezama et al. 2014's published one on the same images.
- benchmarks.png: time ratios measured in one run of the benchmarks: the
  core against Eigen, the weighing of competing frames against the
  estimate without it, EDLines and the refit against LSD.
- gallery.png: overlays of rotkit-legoland --overlay: the best York Urban
  estimate, an ambiguous one (or, when none of the images is, a
  segments file of two frames of equal support), and a random texture,
  refused.

--subset N takes the first N images of each dataset, --quick runs each
benchmark briefly (both for the test of this script). Each figure's numbers
are written beside it as JSON (figures.json).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ecd_eval  # noqa: E402

# Lezama et al. 2014's horizon AUC on the Eurasian Cities training images
# 1–25, as published.
LEZAMA_AUC = 0.8895
# The York Urban runs: (label, rotkit-yud-eval arguments).
YUD_RUNS = [
    ("LSD ≥ 20 px, refitted", ["--only", "lsd", "--lsd-min-length", "20"]),
    ("EDLines ≥ 20 px, refitted", ["--only", "lsd", "--lsd-min-length", "20", "--detector", "edlines"]),
]
YUD_LINE = re.compile(r"^(\S+) lsd grouping: (\w+) ([0-9.]+) deg")


def subset_dataset(root: str, subset: Optional[int], work: str) -> str:
    """A dataset of root's first `subset` images (index.csv cut, the rest
    linked), or root itself."""
    if not subset:
        return root
    out = os.path.join(work, os.path.basename(os.path.normpath(root)))
    os.makedirs(out, exist_ok=True)
    for entry in os.listdir(root):
        if entry != "index.csv":
            os.symlink(os.path.join(os.path.abspath(root), entry), os.path.join(out, entry))
    with open(os.path.join(root, "index.csv")) as f:
        lines = f.readlines()
    with open(os.path.join(out, "index.csv"), "w") as f:
        f.writelines(lines[: 1 + subset])
    return out


def yud_errors(build: str, root: str) -> dict:
    """Per run: each image's name, status and error (degrees)."""
    out = {}
    for label, args in YUD_RUNS:
        run = subprocess.run([os.path.join(build, "examples", "rotkit-yud-eval"), root, "--per-image", *args],
                             capture_output=True, text=True, check=True)
        rows = [m.groups() for m in map(YUD_LINE.match, run.stderr.splitlines()) if m]
        if not rows:
            raise RuntimeError("rotkit-yud-eval printed no per-image line:\n" + run.stderr[-2000:])
        out[label] = [{"name": n, "status": s, "error_deg": float(e)} for n, s, e in rows]
    return out


def cumulative(ax, values, limit, label):
    v = np.sort(np.minimum(np.asarray(values, dtype=float), limit))
    fraction = np.arange(1, len(v) + 1) / len(v)
    ax.step(np.concatenate([[0], v, [limit]]), np.concatenate([[0], fraction, [fraction[-1]]]), where="post",
            label=label)


def cumulative_figure(path: str, limit: float, xlabel: str, title: str, curves: list, notes: tuple = ()) -> None:
    """Cumulative error curves (label, errors) up to `limit`, with notes as
    legend entries of their own."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, errors in curves:
        cumulative(ax, errors, limit, label)
    for note in notes:
        ax.plot([], [], " ", label=note)
    ax.set_xlim(0, limit)
    ax.set_ylim(0, 1)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction of images")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_yud(data: dict, path: str) -> None:
    curves = []
    for label, rows in data.items():
        errors = [r["error_deg"] for r in rows]
        curves.append((f"{label} (median {np.median(errors):.2f}°)", errors))
    n = len(next(iter(data.values())))
    cumulative_figure(path, 10, "rotation error, modulo the octahedral group (degrees)",
                      f"York Urban, {n} training images, c given, grouping", curves)


def draw_ecd(rows: list, path: str) -> dict:
    errors = [r["horizon_error"] if r["horizon_error"] is not None else math.inf for r in rows]
    auc = ecd_eval.horizon_auc([r["horizon_error"] for r in rows])
    cumulative_figure(path, ecd_eval.LIMIT, "horizon error (fraction of the image height)",
                      f"Eurasian Cities, {len(rows)} training images, c unknown",
                      [(f"rotkit, AUC {auc:.3f}", errors)],
                      (f"Lezama et al. 2014: AUC {LEZAMA_AUC} on images 1–25",))
    return {"images": len(rows), "auc": auc, "errors": errors}


def run_benchmark(binary: str, pattern: str, quick: bool) -> dict:
    """Median real time (ms) of each benchmark matching `pattern`."""
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        args = [binary, f"--benchmark_filter={pattern}", f"--benchmark_out={out.name}", "--benchmark_out_format=json"]
        args += ["--benchmark_min_time=0.01"] if quick else ["--benchmark_repetitions=5",
                                                            "--benchmark_report_aggregates_only=true"]
        subprocess.run(args, capture_output=True, text=True, check=True)
        with open(out.name) as f:
            report = json.load(f)
    times = {}
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
    for b in report["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        times[b["run_name"]] = b["real_time"] * scale[b["time_unit"]]
    return times


def benchmark_ratios(build: str, quick: bool) -> dict:
    bench = os.path.join(build, "bench")
    core = run_benchmark(os.path.join(bench, "bench_representations"), "BM_(rotkit|eigen)_", quick)
    legoland = run_benchmark(os.path.join(bench, "bench_legoland"),
                             "BM_grouping|BM_sphere_estimate(_unweighed)?/64/(100|1000)$", quick)
    detection = run_benchmark(os.path.join(bench, "bench_detection"), "", quick)
    ratios = {}
    for name, t in core.items():
        if name.startswith("BM_rotkit_") and name.replace("rotkit", "eigen") in core:
            ratios["core: " + name[len("BM_rotkit_"):].replace("_", " ")] = t / core[name.replace("rotkit", "eigen")]
    for name, t in legoland.items():
        base = name.replace("BM_grouping/", "BM_grouping_unweighed/").replace("BM_sphere_estimate/",
                                                                              "BM_sphere_estimate_unweighed/")
        if base != name and base in legoland:
            ratios["weighing: " + name[3:]] = t / legoland[base]
    for size in (640, 1280):
        lsd = detection.get(f"BM_detect_lsd/{size}")
        if lsd:
            ratios[f"EDLines / LSD, {size}"] = detection[f"BM_detect_edlines/{size}"] / lsd
            ratios[f"refit / LSD, {size}"] = detection[f"BM_refine_segments/{size}"] / lsd
    return ratios


def draw_benchmarks(ratios: dict, path: str) -> None:
    names = list(ratios)
    fig, ax = plt.subplots(figsize=(7, 0.28 * len(names) + 1.2))
    ax.barh(range(len(names)), [ratios[n] for n in names], color="#4a7ab5")
    ax.axvline(1, color="black", linewidth=0.8)
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("time ratio, measured in the same run (core: rotkit / Eigen)")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def overlay(build: str, inputs: list, out: str) -> dict:
    """rotkit-legoland's record of `inputs` (an image and options, or a
    segments file), its overlay written to `out`."""
    run = subprocess.run([os.path.join(build, "examples", "rotkit-legoland"), *inputs, "--json", "--overlay", out],
                         capture_output=True, text=True)
    if run.returncode not in (0, 1):
        raise RuntimeError(f"rotkit-legoland {' '.join(inputs)}: {run.stderr}")
    return json.loads(run.stdout)


def camera_arguments(yud: str) -> list:
    values = {}
    with open(os.path.join(yud, "camera.txt")) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 2 and not line.startswith("#"):
                values[parts[0]] = parts[1:]
    return ["--principal-distance", values["f_px"][0], "--principal-point", values["ppx"][0] + "," + values["ppy"][0]]


def two_buildings_segments(work: str) -> str:
    """The tests' two-buildings scene is not reachable from Python; a
    stand-in of two frames of equal support, turned 30° about the vertical,
    written as a segments file (640 × 480, c = 600)."""
    rng = np.random.default_rng(31)
    c, centre = 600.0, np.array([319.5, 239.5])
    lines = []
    for turn in (0.0, 30.0):
        a = math.radians(turn + 20)
        base = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
        tilt = math.radians(8)
        base = np.array([[1, 0, 0], [0, math.cos(tilt), -math.sin(tilt)], [0, math.sin(tilt), math.cos(tilt)]]) @ base
        for k in range(3):
            d = base[:, k]
            made = 0
            while made < 12:
                p = np.array([rng.uniform(0, 639), rng.uniform(0, 479)])
                x = np.append((p - centre) / c, 1.0) * rng.uniform(5, 20)
                half = rng.uniform(0.5, 2.0)
                ends = [x - half * d, x + half * d]
                if min(e[2] for e in ends) < 1:
                    continue
                q = [centre + c * e[:2] / e[2] for e in ends]
                if all(0 <= v[0] < 640 and 0 <= v[1] < 480 for v in q) and 40 < np.linalg.norm(q[1] - q[0]) < 300:
                    q = [v + rng.normal(0, 0.5, 2) for v in q]
                    lines.append(f"{q[0][0]:.2f},{q[0][1]:.2f},{q[1][0]:.2f},{q[1][1]:.2f}")
                    made += 1
    path = os.path.join(work, "two_buildings.csv")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def random_texture(work: str) -> str:
    """A 640 × 480 picture of smoothed white noise (σ 10 px), saturated:
    edges everywhere, at random orientations."""
    field = np.random.default_rng(5).normal(0, 1, (480, 640))
    fy, fx = np.fft.fftfreq(480)[:, None], np.fft.fftfreq(640)[None, :]
    smooth = np.real(np.fft.ifft2(np.fft.fft2(field) * np.exp(-2 * (np.pi * 10) ** 2 * (fx ** 2 + fy ** 2))))
    path = os.path.join(work, "texture.png")
    plt.imsave(path, np.tanh(3 * smooth / smooth.std()), cmap="gray")
    return path


def draw_gallery(build: str, yud: str, yud_rows: list, work: str, path: str) -> dict:
    images = os.path.join(yud, "images")
    done = [r for r in yud_rows if r["status"] == "ok"]
    panels = []
    if done:
        best = min(done, key=lambda r: r["error_deg"])
        panels.append((f"{best['name']}: ok, {best['error_deg']:.2f}° from the truth",
                       [os.path.join(images, best["name"] + ".jpg"), *camera_arguments(yud)]))
    ambiguous = [r for r in yud_rows if r["status"] == "ambiguous"]
    if ambiguous:
        panels.append((f"{ambiguous[0]['name']}: ambiguous",
                       [os.path.join(images, ambiguous[0]["name"] + ".jpg"), *camera_arguments(yud)]))
    else:
        panels.append(("two frames of equal support: ambiguous",
                       ["--segments", two_buildings_segments(work), "--size", "640x480", "--principal-distance", "600"]))
    panels.append(("a smooth random texture: refused", [random_texture(work)]))
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.2))
    shown = {}
    for ax, (title, inputs) in zip(np.atleast_1d(axes), panels):
        out = os.path.join(work, f"overlay{len(shown)}.png")
        record = overlay(build, inputs, out)
        ax.imshow(plt.imread(out))
        ax.set_title(f"{title}\n(status {record['status']})", fontsize=9)
        ax.axis("off")
        shown[title] = record["status"]
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return shown


def main(argv: Optional[list] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build", required=True, help="the release build tree (examples/, bench/)")
    parser.add_argument("--yud", required=True, help="York Urban in the layout of rotkit-yud-eval")
    parser.add_argument("--ecd", required=True, help="Eurasian Cities in the layout of tools/ecd_eval.py")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures"))
    parser.add_argument("--subset", type=int, default=0, help="the first N images of each dataset only")
    parser.add_argument("--quick", action="store_true", help="each benchmark briefly, once")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        yud = subset_dataset(args.yud, args.subset, work)
        ecd = subset_dataset(args.ecd, args.subset, work)
        numbers = {}
        numbers["yud"] = yud_errors(args.build, yud)
        draw_yud(numbers["yud"], os.path.join(args.out, "yud_cumulative.png"))
        numbers["ecd"] = draw_ecd(ecd_eval.evaluate(ecd), os.path.join(args.out, "ecd_horizon.png"))
        numbers["benchmarks"] = benchmark_ratios(args.build, args.quick)
        draw_benchmarks(numbers["benchmarks"], os.path.join(args.out, "benchmarks.png"))
        numbers["gallery"] = draw_gallery(args.build, yud, numbers["yud"][YUD_RUNS[0][0]], work,
                                          os.path.join(args.out, "gallery.png"))
    with open(os.path.join(args.out, "figures.json"), "w") as f:
        json.dump(numbers, f, indent=1, default=lambda x: None if isinstance(x, float) and not math.isfinite(x) else x)
    for name in ("yud_cumulative", "ecd_horizon", "benchmarks", "gallery"):
        print(os.path.join(args.out, name + ".png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
