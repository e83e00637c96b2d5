"""training/pyproject.toml: every console script points at an importable, callable main() whose
parser builds (--help exits 0), and every command-line module of the package has a script."""
import importlib
import re
import tomllib
from pathlib import Path

import pytest

TRAINING = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((TRAINING / "pyproject.toml").read_text())
SCRIPTS = PYPROJECT["project"]["scripts"]
NOT_SCRIPTS = {"fixtures"}  # test-fixture writer for the C++ parity tests, run by CMake


def test_project_metadata():
    assert PYPROJECT["build-system"]["build-backend"] == "setuptools.build_meta"
    assert PYPROJECT["tool"]["setuptools"]["packages"] == ["hdc_training"]
    for pattern in PYPROJECT["tool"]["setuptools"]["package-data"]["hdc_training"]:
        assert list((TRAINING / "hdc_training").glob(pattern)), pattern
    assert {"hdc-train", "hdc-export", "hdc-import-motions"} <= set(SCRIPTS)


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_console_script_target(name, capsys):
    module, _, attr = SCRIPTS[name].partition(":")
    fn = getattr(importlib.import_module(module), attr)
    assert callable(fn)
    with pytest.raises(SystemExit) as e:
        fn(["--help"])
    assert e.value.code == 0
    assert capsys.readouterr().out.startswith("usage:")


def test_every_command_line_module_has_a_script():
    targets = {t.split(":")[0].rsplit(".", 1)[1] for t in SCRIPTS.values()}
    for py in sorted((TRAINING / "hdc_training").glob("*.py")):
        src = py.read_text()
        if re.search(r"^def main\(", src, re.M) and "__main__" in src and py.stem not in NOT_SCRIPTS:
            assert py.stem in targets, f"{py.name} has a main() but no console script in pyproject.toml"
