"""The README's set-up and test commands are the ones CI runs (``.ci/run``), and the set-up says what it assumes:
root (or sudo) for ``apt-get``, a virtual environment, the Python version of ``setup.py``."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## )", README, flags=re.S | re.M)
    assert match, f"README has no '## {title}' section"
    return match.group(1)


def _bash_block(title: str) -> str:
    (block, *_) = re.findall(r"```bash\n(.*?)```", _section(title), flags=re.S)
    return block.strip()


def _ci_line(marker: str) -> str:
    lines = (ROOT / ".ci" / "run").read_text().splitlines()
    i = lines.index(f"# --- README: {marker} ---")
    return lines[i + 1].strip()


def test_ci_runs_the_readme_set_up_and_test_commands():
    assert _ci_line("Set up") == _bash_block("Set up")
    assert _ci_line("Test") == _bash_block("Test")


def test_the_set_up_states_root_the_virtual_environment_and_the_python_version():
    setup = " ".join(_section("Set up").split())
    required = re.search(r'python_requires=">=(\d+\.\d+)"', (ROOT / "setup.py").read_text()).group(1)
    assert f"Python >= {required}" in setup
    assert "virtual environment" in setup and "venv" in setup
    assert "`apt-get` needs root" in setup and "`sudo`" in setup


def test_the_set_up_says_how_to_install_the_cpu_build_of_torch():
    setup = " ".join(_section("Set up").split())
    assert "pip install torch --index-url https://download.pytorch.org/whl/cpu" in setup
    assert setup.index("whl/cpu") < setup.index("then the block above")  # before the project install


def test_the_test_section_states_the_suites_time_and_where_it_was_measured():
    section = " ".join(_section("Test").split())
    assert "1031 tests" in section and "8 min 17 s of pytest on the 2-core dev machine" in section


def test_every_script_is_in_the_readme():
    """A new user finds every tool of legged_gait/scripts in the README (export_scalars.py was missing)."""
    scripts = sorted(p.stem for p in (ROOT / "legged_gait" / "scripts").glob("*.py") if p.stem != "__init__")
    missing = [s for s in scripts if f"{s}.py" not in README and f"legged_gait.scripts.{s}" not in README]
    assert not missing, f"README names no {missing}"
