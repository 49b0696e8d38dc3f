"""tools/ecd_eval.py: the Eurasian Cities horizon protocol (the dataset's
README states it): the AUC by the trapezoid rule up to 0.25 without a point
at the origin, 1-based ground truth against rotkit's 0-based lines."""

import math
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tools"))
import ecd_eval  # noqa: E402


def test_the_auc_by_the_protocol():
    assert ecd_eval.horizon_auc([0.0, 0.0]) == pytest.approx(1.0, abs=1e-12)
    # one perfect image, one without an estimate: (0, 1/2), (0.25, 1), (0.25, 1)
    assert ecd_eval.horizon_auc([0.0, None]) == pytest.approx((0.5 + 1.0) / 2, abs=1e-12)
    # errors 0.05 and 0.10: (0.05, 0.5), (0.10, 1), (0.25, 1), no point at the origin
    expected = ((0.10 - 0.05) * (0.5 + 1.0) / 2 + (0.25 - 0.10) * 1.0) / 0.25
    assert ecd_eval.horizon_auc([0.10, 0.05]) == pytest.approx(expected, abs=1e-12)
    assert ecd_eval.horizon_auc([1.0, math.inf]) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError):
        ecd_eval.horizon_auc([])


def test_the_horizon_error_takes_the_one_based_truth_and_the_worse_edge():
    # truth: y_1based = 101 everywhere, i.e. y = 100 in 0-based pixels
    truth = (0.0, -1.0, 101.0)
    flat = (0.0, -1.0, 100.0)
    assert ecd_eval.horizon_error(flat, truth, 640, 480) == pytest.approx(0.0, abs=1e-12)
    # tilted: 0-based y = 100 + 0.01 x, off by 0.01 * 639 px at the right edge
    tilted = (0.01, -1.0, 100.0)
    assert ecd_eval.horizon_error(tilted, truth, 640, 480) == pytest.approx(6.39 / 480, abs=1e-12)


def test_the_horizon_z_is_the_error_in_its_own_sigma_at_the_worse_edge():
    truth = (0.0, -1.0, 101.0)  # y = 100 in 0-based pixels
    tilted = (0.01, -1.0, 100.0)  # off by 0 px at the left edge, 6.39 px at the right
    assert ecd_eval.horizon_z(tilted, [1.0, 2.0], truth, 640) == pytest.approx(6.39 / 2.0, abs=1e-12)
    assert ecd_eval.horizon_z(tilted, [0.5, 100.0], truth, 640) == pytest.approx(6.39 / 100.0, abs=1e-12)
    assert ecd_eval.horizon_z(tilted, None, truth, 640) is None
    assert ecd_eval.horizon_z(tilted, [None, 1.0], truth, 640) is None


def test_the_summary_lists_the_tail_and_counts_ambiguous_as_estimates():
    rows = [
        {"name": "a", "status": "ok", "horizon_error": 0.01, "horizon_z": 0.5, "zenith_error_deg": 0.2,
         "principal_distance": 500.0, "f_implied": 500.0, "principal_distance_source": "assumed"},
        {"name": "b", "status": "ambiguous", "horizon_error": 0.2, "horizon_z": 4.0, "zenith_error_deg": 3.0,
         "principal_distance": 500.0, "f_implied": 500.0, "principal_distance_source": "assumed"},
        {"name": "c", "status": "no_structure", "horizon_error": None, "horizon_z": None, "zenith_error_deg": None,
         "principal_distance": 500.0, "f_implied": 500.0, "principal_distance_source": "assumed"},
    ]
    s = ecd_eval.summary(rows)
    assert s["ambiguous"] == 1 and s["no_estimate"] == 1
    assert [t["name"] for t in s["tail"]] == ["b"]
