"""rotkit.legoland on the rendered demo scene of rotkit-legoland --demo."""

import json
import os
import pickle
import subprocess

import numpy as np
import pytest

import rotkit
from rotkit import legoland

DEGREE = np.pi / 180


@pytest.fixture(scope="module")
def scene():
    return legoland.demo_scene()


def test_the_demo_scene_gives_its_rotation_with_a_true_covariance(scene):
    image = scene["image"]
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    segments = legoland.detect_segments(image)
    assert segments.ndim == 2 and segments.shape[1] == 4 and len(segments) > 50
    assert (np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]) >= 20).all()
    for method in ("grouping", "sphere"):
        e = legoland.estimate(segments, (480, 640), principal_distance=scene["principal_distance"], method=method)
        assert e.ok and e.method == method and e.principal_distance_source == "given"
        error = rotkit.octahedral().distance(e.rotation, scene["rotation"])
        assert error < 0.5 * DEGREE
        assert e.log10_nfa < -10 and e.directions_found == 3 and e.labels.shape == (len(segments),)
        assert np.isfinite(e.covariance).all() and np.linalg.eigvalsh(e.covariance).min() > 0
        assert np.array_equal(e.principal_point, [319.5, 239.5]) and e.principal_point_source == "image centre"


def test_without_a_principal_distance_it_is_estimated(scene):
    # as the command line does: the refitted segments with their covariances
    segments, covariances = legoland.detect_segments(scene["image"], return_covariance=True)
    e = legoland.estimate(segments, (480, 640), segment_covariances=covariances)
    assert e.ok and e.principal_distance_source == "vanishing_points"
    assert abs(e.principal_distance / scene["principal_distance"] - 1) < 0.03
    assert 0 < e.principal_distance_sigma < 0.1 * e.principal_distance
    assert rotkit.octahedral().distance(e.rotation, scene["rotation"]) < 1 * DEGREE


@pytest.mark.parametrize("detector", ["lsd", "edlines"])
def test_segments_refitted_with_their_covariances(scene, detector):
    segments, covariances = legoland.detect_segments(scene["image"], detector=detector, return_covariance=True)
    assert covariances.shape == (len(segments), 2, 2) and len(segments) > 50
    known = ~np.isnan(covariances).any(axis=(1, 2))
    assert known.mean() > 0.8
    assert np.allclose(covariances[known], covariances[known].transpose(0, 2, 1))
    assert (np.linalg.eigvalsh(covariances[known]) >= 0).all()
    # the refit moves the detector's segments onto their edges: by a fraction
    # of a pixel across, every refitted one near a detected one's line
    plain = legoland.detect_segments(scene["image"], detector=detector, refine=False)
    mid = (segments[:, :2] + segments[:, 2:]) / 2
    d = plain[:, 2:] - plain[:, :2]
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    across = np.abs(np.einsum("pk,sk->sp", normal, mid) - np.sum(normal * plain[:, :2], axis=1)[None])
    nearest = across.min(axis=1)
    assert np.median(nearest) < 1.0 and np.median(nearest) > 0.005
    e = legoland.estimate(segments, (480, 640), principal_distance=scene["principal_distance"],
                          segment_covariances=covariances)
    assert e.ok and rotkit.octahedral().distance(e.rotation, scene["rotation"]) < 0.5 * DEGREE
    with pytest.raises(ValueError, match="segment_covariances"):
        legoland.estimate(segments, (480, 640), segment_covariances=covariances[:-1])
    with pytest.raises(ValueError, match="unknown detector"):
        legoland.detect_segments(scene["image"], detector="hough")


def test_grey_and_float_images_and_a_given_principal_point(scene):
    grey = scene["image"].mean(axis=2)
    assert len(legoland.detect_segments(grey)) > 50
    assert len(legoland.detect_segments(grey.astype(np.uint8))) > 50
    segments = legoland.detect_segments(scene["image"], min_length=40)
    e = legoland.estimate(segments, None, principal_distance=608.0, principal_point=(319.5, 239.5))
    assert e.ok and e.principal_point_source == "given"


def test_random_segments_hold_no_estimate_and_that_is_not_an_error():
    rng = np.random.default_rng(9)
    segments = rng.uniform(0, 640, size=(200, 4))
    e = legoland.estimate(segments, (640, 640), principal_distance=600)
    assert not e.ok and e.status in ("no_structure", "no_pronounced_peak", "one_direction_only")
    assert e.rotation is None and np.isnan(e.covariance).all()
    few = legoland.estimate(segments[:2], (640, 640), principal_distance=600)
    assert few.status == "too_few_segments"


def test_an_estimate_pickles_and_turns_into_plain_values(scene):
    segments = legoland.detect_segments(scene["image"])
    e = legoland.estimate(segments, (480, 640), principal_distance=608.0)
    again = pickle.loads(pickle.dumps(e))
    assert again.status == e.status and np.array_equal(again.labels, e.labels)
    assert np.array_equal(again.rotation.as_quat(), e.rotation.as_quat())
    plain = e.as_dict()
    import json
    text = json.dumps(plain)
    assert '"status": "ok"' in text and len(plain["rotation"]) == 3


def test_read_image(tmp_path, scene):
    path = tmp_path / "scene.ppm"
    write_ppm(path, scene["image"])
    image = legoland.read_image(str(path))
    assert np.array_equal(image, scene["image"])
    assert np.array_equal(legoland.read_image(path), image)  # a pathlib.Path (os.PathLike) as well
    with pytest.raises(FileNotFoundError):
        legoland.read_image(str(tmp_path / "missing.png"))
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="not an image"):
        legoland.read_image(str(tmp_path / "bad.png"))


def write_ppm(path, rgb):
    h, w, _ = rgb.shape
    path.write_bytes(b"P6 %d %d 255\n" % (w, h) + np.ascontiguousarray(rgb).tobytes())


@pytest.mark.parametrize("make, message", [
    (lambda: legoland.detect_segments(np.zeros((4, 4, 2))), r"image must have shape"),
    (lambda: legoland.detect_segments(np.zeros((0, 4))), r"image must have shape"),
    (lambda: legoland.detect_segments(np.zeros((8, 8)), min_length=-1), "min_length"),
    (lambda: legoland.estimate(np.zeros((5, 3)), (480, 640)), r"segments must have shape"),
    (lambda: legoland.estimate(np.zeros((5, 4)), None), "principal point must be given"),
    (lambda: legoland.estimate(np.zeros((5, 4)), (480, 0)), "image size"),
    (lambda: legoland.estimate(np.zeros((5, 4)), (480,)), r"image_shape must be numpy's \(height, width\)"),
    (lambda: legoland.estimate(np.zeros((5, 4)), (480, 640), principal_distance=-1), "principal distance"),
    (lambda: legoland.estimate(np.zeros((5, 4)), (480, 640), method="hough"), "neither"),
    (lambda: legoland.estimate(np.full((5, 4), np.nan), (480, 640), principal_distance=500), "finite"),
    (lambda: legoland.estimate(np.zeros((5, 4)), "640x480"), "image_shape must be numpy's"),
])
def test_legoland_errors(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_a_prior_of_c_is_fused_and_the_horizon_is_reported(scene):
    segments = legoland.detect_segments(scene["image"])
    e = legoland.estimate(segments, (480, 640), principal_distance_prior=(610.0, 30.0))
    assert e.ok and e.principal_distance_source == "exif+vanishing_points"
    alone = legoland.estimate(segments, (480, 640))
    assert e.principal_distance_sigma < min(alone.principal_distance_sigma, 30.0)
    assert e.horizon.shape == (3,) and abs(np.hypot(*e.horizon[:2]) - 1) < 1e-12
    assert (e.horizon_sigma > 0).all()
    with pytest.raises(ValueError, match="prior"):
        legoland.estimate(segments, (480, 640), principal_distance_prior=(610.0, 0.0))


def test_the_scene_model_and_its_directions(scene):
    # the demo scene is one box: the Manhattan model, its vertical one of the
    # rotation's columns and its horizontal directions perpendicular to it
    e = legoland.estimate(legoland.detect_segments(scene["image"]), (480, 640))
    assert e.ok and e.model == "manhattan"
    assert e.vertical.shape == (3,) and abs(np.linalg.norm(e.vertical) - 1) < 1e-12
    r = np.asarray(e.rotation.as_matrix())
    assert np.max(np.abs(r.T @ e.vertical)) > 1 - 1e-9
    assert e.horizontal.shape == (2, 3)  # a box: its two horizontal directions
    assert np.all(np.abs(e.horizontal @ e.vertical) < 1e-9)
    assert e.as_dict()["atlanta_labels"] is not None and len(e.as_dict()["atlanta_labels"]) == len(e.labels)



def test_an_ambiguous_record_gives_its_alternatives():
    # the record as estimate_record writes it for an ambiguous estimate
    # (tests/legoland/test_image_record.cpp makes one from a scene)
    turn = rotkit.Rotation.from_euler("y", 30, degrees=True)
    record = {
        "status": "ambiguous",
        "rotation": np.eye(3).tolist(),
        "alternatives": [
            {"rotation": turn.as_matrix().tolist(), "rotation_covariance": (1e-6 * np.eye(3)).tolist(),
             "log10_nfa": -20.5, "log10_ratio": -1.5, "support": [12, 10, 9]},
        ],
    }
    e = legoland.Estimate(record)
    assert e.status == "ambiguous" and not e.ok and e.has_rotation
    (a,) = e.alternatives
    assert isinstance(a["rotation"], rotkit.Rotation)
    assert rotkit.octahedral().distance(a["rotation"], turn) < 1e-9
    assert a["covariance"].shape == (3, 3) and a["covariance"][0, 0] == 1e-6
    assert a["log10_nfa"] == -20.5 and a["log10_ratio"] == -1.5 and a["support"] == (12, 10, 9)
    none = legoland.Estimate({"status": "no_structure", "rotation": None, "alternatives": []})
    assert not none.has_rotation and none.alternatives == []


def _two_buildings(rng, per_direction=12, turn_deg=30.0, c=600.0, size=(480, 640)):
    """Segments of two buildings sharing their vertical, the second turned
    by turn_deg about it, per_direction segments along each of their five
    directions (the first building's three first), 0.5 px endpoint noise;
    and the two frames."""
    height, width = size
    first = rotkit.Rotation.from_euler("xyz", [8, -25, 3], degrees=True)
    second = first * rotkit.Rotation.from_euler("y", turn_deg, degrees=True)
    principal = np.array([(width - 1) / 2, (height - 1) / 2])
    segments = []
    directions = [first.as_matrix()[:, k] for k in range(3)] + [second.as_matrix()[:, 0], second.as_matrix()[:, 2]]
    for d in directions:
        made = 0
        while made < per_direction:
            pixel = rng.uniform([0, 0], [width - 1, height - 1])
            ray = np.array([pixel[0] - principal[0], pixel[1] - principal[1], c])
            x = (3 + 27 * rng.uniform()) * ray / np.linalg.norm(ray)
            half = rng.uniform(0.5, 3.0)
            a, b = x - half * d, x + half * d
            if a[2] < 0.5 or b[2] < 0.5:
                continue
            p, q = principal + c * a[:2] / a[2], principal + c * b[:2] / b[2]
            inside = all(0 <= v[0] <= width - 1 and 0 <= v[1] <= height - 1 for v in (p, q))
            if not inside or not 40 <= np.linalg.norm(q - p) <= 400:
                continue
            segments.append(np.concatenate([p, q]) + rng.normal(0, 0.5, 4))
            made += 1
    return np.array(segments), first, second


def test_two_buildings_are_ambiguous_with_both_frames():
    segments, first, second = _two_buildings(np.random.default_rng(31))
    e = legoland.estimate(segments, (480, 640), principal_distance=600.0)
    assert e.status == "ambiguous" and not e.ok and e.has_rotation
    alternatives = e.alternatives
    assert len(alternatives) >= 1
    frames = [e.rotation] + [a["rotation"] for a in alternatives]
    for truth in (first, second):
        assert min(rotkit.octahedral().distance(f, truth) for f in frames) < 1 * DEGREE
    assert e.as_dict()["alternatives"][0]["log10_ratio"] == alternatives[0]["log10_ratio"]
    # one building alone is ok, without alternatives
    alone = legoland.estimate(segments[: 3 * 12], (480, 640), principal_distance=600.0)
    assert alone.ok and alone.alternatives == []
    assert rotkit.octahedral().distance(alone.rotation, first) < 1 * DEGREE


def test_the_upright_picture_is_the_command_lines(tmp_path):
    # the demo's picture (its camera is tilted), upright: the same pixels as
    # rotkit-legoland --upright writes, for both modes and crops
    scene = legoland.demo_scene()
    path = tmp_path / "demo.png"
    run = subprocess.run([os.environ.get("ROTKIT_LEGOLAND", "rotkit-legoland"), "--demo", "--overlay", str(path)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    image = legoland.read_image(path)
    e = legoland.estimate_image(path, exif=False)
    assert e.ok
    for mode, crop in (("vertical", "whole"), ("level", "valid")):
        ours = legoland.upright(image, e, mode=mode, crop=crop)
        out = tmp_path / f"upright-{mode}.png"
        cli = subprocess.run([os.environ.get("ROTKIT_LEGOLAND", "rotkit-legoland"), str(path), "--no-exif", "--json",
                              "--upright", str(out), "--upright-mode", mode, "--upright-crop", crop],
                             capture_output=True, text=True)
        assert cli.returncode == 0, cli.stderr
        record = json.loads(cli.stdout)
        assert list(record["upright"]["size"]) == [ours.shape[1], ours.shape[0]]
        theirs = legoland.read_image(out)
        assert ours.shape == theirs.shape and ours.dtype == np.uint8
        assert np.abs(ours.astype(int) - theirs.astype(int)).max() <= 1
    with pytest.raises(ValueError, match="RGB"):
        legoland.upright(image[:, :, 0], e)
    with pytest.raises(ValueError, match="vertical or level"):
        legoland.upright(image, e, mode="tilted")
    none = legoland.estimate(np.zeros((0, 4)), (480, 640))
    with pytest.raises(ValueError, match="no frame says which way is up"):
        legoland.upright(image, none)
