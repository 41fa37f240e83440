"""The code follows the project's lint and format rules (ruff, configured in pyproject.toml)."""

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff() -> list[str]:
    found = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if found is None:
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    return [found]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]])
def test_ruff_is_clean(command):
    result = subprocess.run([*_ruff(), *command, "mjsusp", "tests", "scripts"], cwd=ROOT, capture_output=True,
                            text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr


#: Lines a module of the package may hold at most: past that it holds more than one thing.
MAX_MODULE_LINES = 700


def test_no_module_of_the_package_is_over_700_lines():
    long = {str(path.relative_to(ROOT)): n for path in sorted((ROOT / "mjsusp").rglob("*.py"))
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}  # fmt: skip
    assert long == {}


def test_the_layers_import_downward_only_and_no_module_cycle():
    """import-linter's contracts in pyproject.toml: the layers (docs/design.md, section 2), lazy imports included,
    and no import cycle among the modules of any package."""
    found = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    if found is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    result = subprocess.run([found, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 kept, 0 broken" in result.stdout


def test_every_module_of_the_package_lies_in_a_declared_layer():
    """The layers contract covers every module: each lies in a layer's package or is one of its public names."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (layers,) = [c["layers"] for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    declared = {name.strip() for layer in layers for name in layer.split("|")}
    assert len(layers) >= 5
    outside = []
    for path in sorted((ROOT / "mjsusp").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if module != "mjsusp" and not any(module == d or module.startswith(d + ".") for d in declared):
            outside.append(module)
    assert outside == []
