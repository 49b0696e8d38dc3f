"""rotkit.legoland.Tracker over the C++ tracker: frames of the rendered demo
scene, a gyroscope and gravity, bad input."""

import numpy as np
import pytest

import rotkit
from rotkit import legoland

DEGREE = np.pi / 180


@pytest.fixture(scope="module")
def frames():
    scene = legoland.demo_scene()
    segments, covariances = legoland.detect_segments(scene["image"], detector="edlines", return_covariance=True)
    return scene, segments, covariances


def test_a_still_camera_is_tracked_with_the_first_frames_columns(frames):
    scene, segments, covariances = frames
    tracker = legoland.Tracker()
    c = scene["principal_distance"]
    first = tracker.track(segments, scene["image"].shape, c, segment_covariances=covariances)
    assert first.status == "reacquired" and first.frame_index == 0 and first.has_rotation
    assert rotkit.octahedral().distance(first.rotation, scene["rotation"]) < 0.5 * DEGREE
    for n in range(1, 5):
        t = tracker.track(segments, scene["image"].shape, c, segment_covariances=covariances, gyro=[0, 0, 0])
        assert t.status == "tracked" and t.frame_index == n
        # the same columns as the first frame: no relabelling, no modulo
        assert (t.rotation * first.rotation.inv()).magnitude() < 0.2 * DEGREE
        assert t.labels.shape == (len(segments),) and set(np.unique(t.labels)) <= {0, 1, 2, 3}
        assert np.isfinite(t.covariance).all() and np.linalg.eigvalsh(t.covariance).min() > 0
        assert t.frame_status == "ok" and t.frame_rotation is not None and t.rate_deg.shape == (3,)
    # a frame without lines: predicted; gravity alone still fused
    up = scene["rotation"].as_matrix()[:, 2]
    empty = tracker.track(np.zeros((0, 4)), scene["image"].shape, c, gravity=-up, gravity_sigma_deg=1.0)
    assert empty.status == "predicted" and empty.has_rotation and np.isnan(empty.chi2)
    assert empty.gravity["applied"] and empty.as_dict()["status"] == "predicted"
    tracker.reset()
    assert tracker.track(np.zeros((0, 4)), scene["image"].shape, c).status == "lost"


def test_bad_input_is_a_value_error(frames):
    scene, segments, _ = frames
    tracker = legoland.Tracker()
    with pytest.raises(ValueError, match="gyro must have 3 components"):
        tracker.track(segments, scene["image"].shape, 700, gyro=[0, 0])
    with pytest.raises(ValueError, match="gravity direction"):
        tracker.track(segments, scene["image"].shape, 700, gravity=[0, 0, 0])
    with pytest.raises(ValueError, match="image shape or the principal point"):
        tracker.track(segments, None, 700)
    with pytest.raises(ValueError):
        tracker.track(segments, scene["image"].shape, -5)
    with pytest.raises(ValueError, match="rate_noise_deg"):
        legoland.Tracker(rate_noise_deg=-1)
    with pytest.raises(ValueError, match="method"):
        legoland.Tracker(method="hough")
