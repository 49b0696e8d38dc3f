"""tools/docs_figures.py (what `tools/dev.sh docs` runs) draws every figure
from the project's programs, here on small datasets of rendered demo scenes
in the layouts of York Urban and Eurasian Cities, with brief benchmarks."""

import json
import os
import pathlib
import sys

import numpy as np
import pytest

from rotkit import legoland

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("ROTKIT_BUILD") or ROOT / "build" / "release")
sys.path.insert(0, str(ROOT / "tools"))

import docs_figures  # noqa: E402  (matplotlib is pinned in requirements.txt)
import matplotlib.pyplot as plt  # noqa: E402

SEEDS = (7, 8, 9)


def write_datasets(tmp: pathlib.Path):
    yud, ecd = tmp / "yud", tmp / "ecd"
    for d in (yud / "images", yud / "gt", ecd / "images"):
        d.mkdir(parents=True)
    index = ["idx,name,eccv_split"]
    ecd_index = ["name,source_file,width,height,hor_a,hor_b,hor_c,zenith_x,zenith_y,f_implied"]
    for seed in SEEDS:
        scene = legoland.demo_scene(seed=seed)
        name = f"D{seed:03d}"
        c, (x0, y0) = scene["principal_distance"], scene["principal_point"]
        plt.imsave(yud / "images" / f"{name}.jpg", scene["image"])
        plt.imsave(ecd / "images" / f"{name}.jpg", scene["image"])
        r = scene["rotation"].as_matrix()
        (yud / "gt" / f"{name}_R.txt").write_text("\n".join(" ".join(f"{v:.12f}" for v in row) for row in r) + "\n")
        (yud / "gt" / f"{name}_segments.csv").write_text("x1,y1,x2,y2,label\n")
        index.append(f"{seed},{name},train")
        # the horizon: the vanishing line of the direction closest to the
        # image's up, in 1-based pixels as the dataset gives it
        up = r[:, int(np.argmax(np.abs(r[1])))]
        k = np.array([[c, 0, x0 + 1], [0, c, y0 + 1], [0, 0, 1]])
        line = np.linalg.inv(k).T @ up
        line = line / np.hypot(line[0], line[1]) * (1 if line[1] < 0 else -1)
        zenith = k @ up
        ecd_index.append(f"{name},{name}.jpg,640,480,{line[0]},{line[1]},{line[2]},"
                         f"{zenith[0] / zenith[2]},{zenith[1] / zenith[2]},{c}")
    (yud / "index.csv").write_text("\n".join(index) + "\n")
    (yud / "camera.txt").write_text(f"width 640\nheight 480\nf_px {c}\nppx {x0}\nppy {y0}\n")
    (ecd / "index.csv").write_text("\n".join(ecd_index) + "\n")
    return yud, ecd


def test_the_docs_figures_are_drawn_from_the_programs(tmp_path):
    yud, ecd = write_datasets(tmp_path)
    out = tmp_path / "figures"
    assert docs_figures.main(["--build", str(BUILD), "--yud", str(yud), "--ecd", str(ecd), "--out", str(out),
                              "--subset", "2", "--quick"]) == 0
    for name in ("yud_cumulative", "ecd_horizon", "benchmarks", "gallery"):
        image = plt.imread(out / f"{name}.png")
        assert image.shape[0] > 200 and image.shape[1] > 400
        assert image[..., :3].std() > 0.05  # something is drawn
    numbers = json.loads((out / "figures.json").read_text())
    # the subset: two images, estimated well (the demo scenes are easy)
    for rows in numbers["yud"].values():
        assert [r["name"] for r in rows] == ["D007", "D008"]
        assert all(r["status"] == "ok" and r["error_deg"] < 1 for r in rows)
    assert numbers["ecd"]["images"] == 2 and numbers["ecd"]["auc"] > 0.8
    ratios = numbers["benchmarks"]
    assert any(k.startswith("core: ") for k in ratios) and any(k.startswith("weighing: ") for k in ratios)
    assert all(v > 0 and np.isfinite(v) for v in ratios.values())
    # the gallery: an ok estimate, an ambiguous one, a refused one
    assert sorted(numbers["gallery"].values())[0] == "ambiguous"
    assert list(numbers["gallery"].values())[0] == "ok"
    assert list(numbers["gallery"].values())[2] not in ("ok", "ambiguous")


def test_a_subset_is_the_first_images_of_the_index(tmp_path):
    yud, _ = write_datasets(tmp_path)
    cut = pathlib.Path(docs_figures.subset_dataset(str(yud), 1, str(tmp_path / "work")))
    assert (cut / "index.csv").read_text().splitlines() == ["idx,name,eccv_split", "7,D007,train"]
    assert (cut / "images" / "D009.jpg").exists()
    assert docs_figures.subset_dataset(str(yud), 0, str(tmp_path)) == str(yud)
