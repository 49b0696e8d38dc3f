"""The camera rotation of every image in a folder, on a Dask cluster.

Each image is independent, so a folder maps over a ``dask.bag`` of paths:
every task reads its image, finds its segments with LSD and estimates its
rotation (and principal distance) in C++, and returns plain values, which
pickle. The results are written as JSON Lines in the order of the sorted
paths, one object per image, exactly as ``rotkit-legoland --json`` writes them.

    python dask_folder.py photos/ --output rotations.jsonl             # a local cluster
    python dask_folder.py photos/ --scheduler tcp://host:8786 -o r.jsonl  # a running one

On one machine ``rotkit-legoland --jobs N`` does the same without Dask.
Dask is needed by this example only, never by rotkit.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Iterable, List, Optional

import rotkit
from rotkit import legoland

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".ppm", ".pgm", ".webp")


def estimate_image(path: str, min_length: float = 20.0, method: str = "grouping",
                   principal_distance: Optional[float] = None) -> dict[str, Any]:
    """One image's record, as ``rotkit-legoland --json`` prints it (the same
    C++ function makes both); an unreadable image is a record too, as the
    command line writes it in a batch."""
    try:
        e = legoland.estimate_image(path, principal_distance=principal_distance, method=method,
                                    min_length=min_length)
    except (OSError, ValueError) as error:
        return {"input": path, "status": "unreadable", "message": str(error)}
    return e.as_dict()


def image_paths(folder: str) -> List[str]:
    names = sorted(n for n in os.listdir(folder) if n.lower().endswith(IMAGE_SUFFIXES))
    return [os.path.join(folder, n) for n in names]


def estimate_folder(paths: Iterable[str], client: Any, min_length: float = 20.0, method: str = "grouping",
                    principal_distance: Optional[float] = None) -> List[dict[str, Any]]:
    """The estimates of paths, in their order, computed on the client's cluster."""
    import dask.bag as db

    paths = list(paths)
    if not paths:
        return []
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    bag = db.from_sequence(paths, npartitions=min(len(paths), 4 * workers))
    return bag.map(estimate_image, min_length=min_length, method=method,
                   principal_distance=principal_distance).compute()


def write_json_lines(results: Iterable[dict[str, Any]], out) -> None:
    for r in results:
        out.write(json.dumps(r) + "\n")


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", help="a folder of images")
    parser.add_argument("-o", "--output", default="-", help="JSON Lines file (default: stdout)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local cluster's worker processes")
    parser.add_argument("--min-length", type=float, default=20.0, help="LSD's minimum segment length, pixels")
    parser.add_argument("--method", choices=("grouping", "sphere"), default="grouping")
    parser.add_argument("--principal-distance", type=float, help="pixels (default: estimated per image)")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.folder):
        parser.error(f"'{args.folder}' is not a folder")

    from dask.distributed import Client, LocalCluster

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        results = estimate_folder(image_paths(args.folder), client, args.min_length, args.method,
                                  args.principal_distance)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if args.output == "-":
        write_json_lines(results, sys.stdout)
    else:
        with open(args.output, "w") as out:
            write_json_lines(results, out)
    found = sum(r["status"] == "ok" for r in results)
    print(f"rotkit {rotkit.__version__}: {found} of {len(results)} images have an estimate", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
