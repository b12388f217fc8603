"""The README as a newcomer uses it: its Python API examples run verbatim, in a fresh
interpreter without ``MUJOCO_GL`` set, and it stays a short guide."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : end if end > 0 else None]


def _python_blocks(title: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", _section(title), re.S)


def test_the_readme_is_a_short_guide():
    assert len(README.encode()) <= 8 * 1024
    assert not re.search(r"#\d+\b|\bissue\b|this round|earlier round", README, re.I)
    quick = re.findall(r"```bash\n(.*?)```", _section("Quick start"), re.S)[0].splitlines()
    assert quick == [
        "pip install -e . && legvs run scenarios/er2.yaml",
        "pip install -e '.[test]' && pytest",
    ]


@pytest.mark.parametrize("index", range(len(_python_blocks("Python API"))))
def test_python_api_example_runs_as_pasted(index, tmp_path):
    code = _python_blocks("Python API")[index]
    script = tmp_path / "example.py"
    script.write_text(code)
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")  # paths as from a checkout
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "converged" in out.stdout, out.stdout
