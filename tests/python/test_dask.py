"""examples/python/dask_folder.py on a local Dask cluster of two worker
processes, against the serial run."""

import json
import os
import sys

import numpy as np
import pytest

from rotkit import legoland

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python")
sys.path.insert(0, os.path.abspath(EXAMPLES))
import dask_folder  # noqa: E402


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("images")
    for seed in range(5):
        rgb = legoland.demo_scene(480, 360, seed=seed)["image"]
        h, w, _ = rgb.shape
        (path / f"scene{seed}.ppm").write_bytes(b"P6 %d %d 255\n" % (w, h) + rgb.tobytes())
    (path / "broken.png").write_bytes(b"not an image")
    (path / "notes.txt").write_text("not an image either, and not picked up")
    return path


def test_the_folder_on_two_worker_processes_matches_the_serial_run(folder, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    paths = dask_folder.image_paths(str(folder))
    assert [os.path.basename(p) for p in paths] == ["broken.png"] + [f"scene{s}.ppm" for s in range(5)]
    serial = [dask_folder.estimate_image(p) for p in paths]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        parallel = dask_folder.estimate_folder(paths, client)
    def timeless(records):  # the timings are the only values that may differ between runs
        return [{k: v for k, v in r.items() if k != "timings_ms"} for r in records]

    assert json.dumps(timeless(parallel)) == json.dumps(timeless(serial))
    assert parallel[0]["status"] == "unreadable" and "not an image" in parallel[0]["message"]
    assert all(list(r) == list(legoland.estimate_image(p).as_dict()) for r, p in zip(parallel[1:], paths[1:]))
    assert sum(r["status"] == "ok" for r in parallel) >= 4
    out = tmp_path / "out.jsonl"
    with open(out, "w") as f:
        dask_folder.write_json_lines(parallel, f)
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["input"] for r in lines] == paths
    ok = [r for r in lines if r["status"] == "ok"]
    assert all(np.isfinite(np.array(r["rotation"], dtype=float)).all() for r in ok)
