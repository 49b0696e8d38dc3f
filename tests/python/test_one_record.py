"""Python and the command line compute and report the same thing: for the
same image, rotkit.legoland.estimate_image(...).as_dict() is the object
`rotkit-legoland --json` prints, key for key and value for value (the
timings aside), with and without EXIF; estimate() on the same segments
agrees; numpy's (height, width) is the order of image shapes."""

import json
import os
import pathlib
import struct
import subprocess

import numpy as np
import pytest

from rotkit import legoland

ROOT = pathlib.Path(__file__).resolve().parents[2]


def command_line():
    """The rotkit-legoland the test command built (tools/dev.sh test sets
    ROTKIT_LEGOLAND; else the release tree's)."""
    path = os.environ.get("ROTKIT_LEGOLAND") or str(ROOT / "build" / "release" / "examples" / "rotkit-legoland")
    if not os.access(path, os.X_OK):
        pytest.skip(f"rotkit-legoland not built at {path}")
    return path


def exif_block(focal_35mm, make, model):
    """An APP1 EXIF segment (little-endian TIFF) with Make, Model and
    FocalLengthIn35mmFilm, written by hand."""
    def ascii(text):
        return text.encode() + b"\0"

    make_b, model_b = ascii(make), ascii(model)
    ifd0_entries = 3
    ifd0_size = 2 + 12 * ifd0_entries + 4
    exif_ifd_offset = 8 + ifd0_size
    exif_ifd_size = 2 + 12 + 4
    data_offset = exif_ifd_offset + exif_ifd_size
    make_offset, model_offset = data_offset, data_offset + len(make_b)
    tiff = b"II" + struct.pack("<HI", 42, 8)
    tiff += struct.pack("<H", ifd0_entries)
    tiff += struct.pack("<HHII", 0x010F, 2, len(make_b), make_offset)
    tiff += struct.pack("<HHII", 0x0110, 2, len(model_b), model_offset)
    tiff += struct.pack("<HHII", 0x8769, 4, 1, exif_ifd_offset)
    tiff += struct.pack("<I", 0)
    tiff += struct.pack("<H", 1) + struct.pack("<HHIHH", 0xA405, 3, 1, focal_35mm, 0) + struct.pack("<I", 0)
    tiff += make_b + model_b
    payload = b"Exif\0\0" + tiff
    return b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload


@pytest.fixture(scope="module")
def photographs(tmp_path_factory):
    """The demo's overlay as a JPEG (written by the command line), and the
    same JPEG with an EXIF focal length of 33 mm (35 mm equivalent)."""
    folder = tmp_path_factory.mktemp("photos")
    plain = folder / "plain.jpg"
    run = subprocess.run([command_line(), "--demo", "--overlay", str(plain)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    jpeg = plain.read_bytes()
    assert jpeg[:2] == b"\xff\xd8"
    with_exif = folder / "exif.jpg"
    with_exif.write_bytes(jpeg[:2] + exif_block(33, "rotkit", "demo") + jpeg[2:])
    return plain, with_exif


def cli_record(path, *args):
    run = subprocess.run([command_line(), str(path), "--json", *args], capture_output=True, text=True)
    assert run.returncode in (0, 1), run.stderr
    return json.loads(run.stdout)


def without_timings(record):
    out = dict(record)
    assert set(out.pop("timings_ms")) == {"decode", "detection", "estimation", "total"}
    return out


@pytest.mark.parametrize("exif", [True, False])
def test_python_and_the_command_line_give_the_same_record_for_an_image(photographs, exif):
    for path in photographs:
        ours = legoland.estimate_image(path, exif=exif).as_dict()
        theirs = cli_record(path, *([] if exif else ["--no-exif"]))
        assert list(ours) == list(theirs)  # the same keys in the same order
        assert without_timings(ours) == without_timings(theirs)
    with_exif = legoland.estimate_image(photographs[1], exif=exif)
    assert (with_exif.as_dict()["exif"] is not None) == exif
    assert with_exif.principal_distance_source == ("exif+vanishing_points" if exif else "vanishing_points")


def test_estimate_on_the_same_segments_agrees_and_sizes_are_numpys(photographs):
    path = photographs[0]
    record = legoland.estimate_image(path, exif=False)
    image = legoland.read_image(path)
    segments, covariances = legoland.detect_segments(image, return_covariance=True)
    assert np.array_equal(segments, record.segments)
    e = legoland.estimate(segments, image.shape, segment_covariances=covariances)
    assert e.as_dict()["image_size"] == record.as_dict()["image_size"] == [image.shape[1], image.shape[0]]
    assert np.array_equal(e.rotation.as_quat(), record.rotation.as_quat())
    assert e.principal_distance == record.principal_distance
    assert np.array_equal(legoland.estimate(segments, image.shape[:2], segment_covariances=covariances).horizon,
                          e.horizon)
    # (width, height), the old order, is now a different image: 640 high and 480 wide.
    swapped = legoland.estimate(segments, image.shape[1::-1], segment_covariances=covariances)
    assert tuple(e.principal_point) == ((image.shape[1] - 1) / 2, (image.shape[0] - 1) / 2)
    assert tuple(swapped.principal_point) == ((image.shape[0] - 1) / 2, (image.shape[1] - 1) / 2)


def test_estimate_image_takes_path_like_objects_and_reports_missing_files(photographs, tmp_path):
    assert legoland.estimate_image(pathlib.Path(photographs[0])).ok
    with pytest.raises(FileNotFoundError):
        legoland.estimate_image(tmp_path / "missing.jpg")
    (tmp_path / "bad.jpg").write_bytes(b"not a jpeg")
    with pytest.raises(ValueError, match="not an image OpenCV can read"):
        legoland.estimate_image(tmp_path / "bad.jpg")


def opencv_calibration(path, camera_matrix, coefficients):
    """An OpenCV FileStorage JSON file as its calibration sample writes it."""
    def matrix(m):
        m = np.asarray(m, dtype=float)
        rows, cols = (m.shape[0], m.shape[1]) if m.ndim == 2 else (m.size, 1)
        return {"type_id": "opencv-matrix", "rows": rows, "cols": cols, "dt": "d", "data": m.ravel().tolist()}
    path.write_text(json.dumps({"camera_matrix": matrix(camera_matrix), "distortion_coefficients": matrix(coefficients)}))
    return path


def test_a_calibration_file_is_the_command_lines_and_excludes_c_given(photographs, tmp_path):
    # a lens without distortion: the estimate of c and the principal point
    # given, undistorted by nothing, and the record says where they came from
    k = [[600.0, 0, 319.5], [0, 600.0, 239.5], [0, 0, 1]]
    calibration = opencv_calibration(tmp_path / "camera.json", k, [0.0] * 5)
    ours = legoland.estimate_image(photographs[0], calibration=calibration, exif=False).as_dict()
    theirs = cli_record(photographs[0], "--calibration", str(calibration), "--no-exif")
    assert without_timings(ours) == without_timings(theirs)
    assert ours["distortion_source"] == "calibration" and ours["distortion"] is None
    assert ours["principal_distance"] == 600.0 and ours["principal_distance_source"] == "given"
    given = legoland.estimate_image(photographs[0], principal_distance=600.0, principal_point=(319.5, 239.5), exif=False,
                                    estimate_distortion=False)
    assert given.as_dict()["distortion_source"] == "none" and given.as_dict()["distortion"] == 0
    assert np.allclose(given.as_dict()["rotation"], ours["rotation"], atol=1e-9)
    # without either, kappa is estimated from the lines, as the command line does
    found = legoland.estimate_image(photographs[0], principal_distance=600.0, principal_point=(319.5, 239.5), exif=False)
    assert without_timings(found.as_dict()) == without_timings(
        cli_record(photographs[0], "--principal-distance", "600", "--principal-point", "319.5,239.5", "--no-exif"))
    assert found.as_dict()["distortion_source"] == "estimated" and found.as_dict()["distortion_sigma"] > 0
    kappa = legoland.estimate_image(photographs[0], principal_distance=600.0, principal_point=(319.5, 239.5), exif=False,
                                    distortion=-0.05).as_dict()
    assert kappa["distortion_source"] == "given" and kappa["distortion"] == -0.05
    with pytest.raises(ValueError, match="give one of them"):
        legoland.estimate_image(photographs[0], distortion=-0.05, estimate_distortion=False)
    with pytest.raises(ValueError, match="gives the lens's distortion"):
        legoland.estimate_image(photographs[0], calibration=calibration, distortion=-0.05)
    with pytest.raises(ValueError, match="gives the principal distance"):
        legoland.estimate_image(photographs[0], calibration=calibration, principal_distance=600.0)
    with pytest.raises(ValueError, match="fisheye"):
        legoland.estimate_image(photographs[0], fisheye=True)
    with pytest.raises(ValueError, match="fisheye model takes 4"):
        legoland.estimate_image(photographs[0], calibration=calibration, fisheye=True)
    with pytest.raises(FileNotFoundError, match="calibration"):
        legoland.estimate_image(photographs[0], calibration=tmp_path / "missing.json")
