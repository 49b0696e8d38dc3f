"""scipy's own Rotation tests, run against rotkit.Rotation and rotkit.Slerp.

The test file installed with scipy (scipy/spatial/transform/tests/
test_rotation.py) is read at run time, its import of Rotation and Slerp is
rebound to rotkit's, and pytest runs the result in a temporary directory;
nothing of scipy is copied into the repository. scipy's capability
decorators keep looking up scipy's own methods (they only select the array
backends a test runs on).

    python tests/python/scipy_rotation_suite.py    # the summary; exit 1 below the bar

OUT_OF_SCOPE lists the tests that need scipy's private internals, each with
its reason; they are deselected. Every other test counts, and at least
REQUIRED_PASS_FRACTION of all of them must pass.
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys
import tempfile

REQUIRED_PASS_FRACTION = 0.95

OUT_OF_SCOPE = {
    "test_cython_backend_selection": "asserts which of scipy's private backend modules a Rotation holds (r._backend)",
}

_ORIGINAL_IMPORT = "from scipy.spatial.transform import Rotation, Slerp"

_REBINDING = '''from scipy.spatial.transform import Rotation as _ScipyRotation, Slerp as _ScipySlerp
from rotkit import Rotation, Slerp
import scipy._lib._array_api as _scipy_array_api


def _scipy_twin(f):
    """scipy's method of the same name as rotkit's f (the capability table is keyed by scipy's)."""
    if f is Rotation:
        return _ScipyRotation
    if f is Slerp:
        return _ScipySlerp
    owner_name, _, name = getattr(f, "__qualname__", "").rpartition(".")
    owner = {"Rotation": _ScipyRotation, "Slerp": _ScipySlerp}.get(owner_name)
    return getattr(owner, name) if owner is not None and hasattr(owner, name) else f


def make_xp_test_case(*funcs, **kwargs):
    return _scipy_array_api.make_xp_test_case(*[_scipy_twin(f) for f in funcs], **kwargs)


def make_xp_pytest_marks(*funcs, **kwargs):
    return _scipy_array_api.make_xp_pytest_marks(*[_scipy_twin(f) for f in funcs], **kwargs)
'''


def scipy_test_file() -> pathlib.Path:
    import scipy.spatial.transform.tests as tests

    return pathlib.Path(tests.__file__).parent / "test_rotation.py"


def rewritten_source(source: str) -> str:
    if _ORIGINAL_IMPORT not in source:
        raise RuntimeError(f"scipy's test file no longer imports with {_ORIGINAL_IMPORT!r}")
    source = source.replace(_ORIGINAL_IMPORT, "")
    # The decorators imported by name from scipy's array-API helpers are
    # redefined after the imports (the rebinding must come last to win).
    source = re.sub(r"^\s*make_xp_test_case,\s*$\n", "", source, flags=re.M)
    source = re.sub(r"^\s*make_xp_pytest_marks,\s*$\n", "", source, flags=re.M)
    marker = "\n\nlazy_xp_modules"
    if marker not in source:
        raise RuntimeError("scipy's test file changed its layout: 'lazy_xp_modules' not found")
    return source.replace(marker, "\n\n" + _REBINDING + marker, 1)


def run(extra_args=()) -> tuple[int, int, list[str]]:
    """(passed, counted, failures) of the suite against rotkit."""
    with tempfile.TemporaryDirectory(prefix="rotkit-scipy-suite-") as tmp:
        folder = pathlib.Path(tmp)
        (folder / "conftest.py").write_text("from scipy.conftest import *  # noqa: F401,F403 (scipy's fixtures)\n")
        (folder / "test_scipy_rotation.py").write_text(rewritten_source(scipy_test_file().read_text()))
        deselect = []
        for name in OUT_OF_SCOPE:
            deselect += ["--deselect", f"test_scipy_rotation.py::{name}"]
        result = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider", "--tb=line",
             "test_scipy_rotation.py", *deselect, *extra_args],
            cwd=folder, capture_output=True, text=True,
        )
    out = result.stdout
    passed = int(m.group(1)) if (m := re.search(r"(\d+) passed", out)) else 0
    failed = int(m.group(1)) if (m := re.search(r"(\d+) failed", out)) else 0
    errors = int(m.group(1)) if (m := re.search(r"(\d+) error", out)) else 0
    deselected = int(m.group(1)) if (m := re.search(r"(\d+) deselected", out)) else 0
    failures = [line for line in out.splitlines() if line.startswith(("FAILED", "ERROR"))]
    if passed + failed + errors == 0:
        raise RuntimeError("scipy's Rotation suite ran no test:\n" + out[-3000:] + result.stderr[-3000:])
    return passed, passed + failed + errors + deselected, failures


def main() -> int:
    passed, counted, failures = run(sys.argv[1:])
    for line in failures:
        print(line)
    for name, reason in OUT_OF_SCOPE.items():
        print(f"OUT OF SCOPE {name}: {reason}")
    print(f"scipy's Rotation tests against rotkit: {passed} of {counted} pass ({passed / counted:.1%})")
    return 0 if passed >= REQUIRED_PASS_FRACTION * counted else 1


if __name__ == "__main__":
    sys.exit(main())
