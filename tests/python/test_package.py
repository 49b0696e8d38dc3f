"""The package's shape: no import cycle among its modules, and its types
(the annotations of its Python modules, PEP 561's py.typed, and the native
module's generated _core.pyi) pass a type checker, with a user's code."""

import ast
import pathlib
import subprocess
import sys

import rotkit

PACKAGE = pathlib.Path(rotkit.__file__).parent


def imports_of(path: pathlib.Path) -> set:
    """The package's modules that `path` imports, function-local imports included."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("rotkit."):
            found.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[1] for a in node.names if a.name.startswith("rotkit."))
    return found


def test_the_modules_import_each_other_without_a_cycle():
    modules = {p.stem: p for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    graph = {name: imports_of(path) & set(modules) for name, path in modules.items()}
    assert graph["_rotation"] >= {"_align", "_groups"}  # what the check walks through
    state = {}

    def visit(name, trail):
        assert state.get(name) != "open", "import cycle: " + " -> ".join(trail + [name])
        if state.get(name) == "done":
            return
        state[name] = "open"
        for other in sorted(graph[name]):
            visit(other, trail + [name])
        state[name] = "done"

    for name in sorted(graph):
        visit(name, [])


def test_a_cycle_is_found(tmp_path):
    # the check above can fail: two modules that import each other in functions
    (tmp_path / "a.py").write_text("def f():\n    from .b import g\n")
    (tmp_path / "b.py").write_text("def g():\n    from .a import f\n")
    assert imports_of(tmp_path / "a.py") == {"b"} and imports_of(tmp_path / "b.py") == {"a"}


USER_CODE = '''
import numpy as np
import rotkit
from rotkit import legoland

r: rotkit.Rotation = rotkit.Rotation.from_euler("zyx", np.zeros((10, 3)))
q: np.ndarray = r.as_quat()
mean, dispersion = rotkit.mean(r, kind="l1")
R, covariance, rms = rotkit.align_vectors(np.eye(3), np.eye(3))
group = rotkit.octahedral()
scene = legoland.demo_scene()
e: legoland.Estimate = legoland.estimate(np.zeros((0, 4)), (480, 640))
ok: bool = e.has_rotation
record: dict = e.as_dict()
'''


def test_the_package_and_a_users_code_pass_the_type_checker(tmp_path):
    user = tmp_path / "user.py"
    user.write_text(USER_CODE)
    for target in (["-p", "rotkit"], [str(user)]):
        run = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", str(tmp_path / "cache"),
                              *target], capture_output=True, text=True, cwd=tmp_path)
        assert run.returncode == 0, run.stdout + run.stderr
        assert "Success" in run.stdout
    # and it does check: a wrong type in the user's code is an error
    user.write_text(USER_CODE + 'wrong: int = rotkit.Rotation.identity()\n')
    run = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", str(tmp_path / "cache"),
                          str(user)], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 1 and "user.py:15" in run.stdout, run.stdout
