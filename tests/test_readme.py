"""The README's Python example runs as written, and does what its comments say."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import numpy as np
import trimesh

REPO = Path(__file__).resolve().parents[1]


def _python_example() -> str:
    readme = (REPO / "README.md").read_text()
    section = readme.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the Python section holds one example"
    return blocks[0]


def test_the_readme_s_python_example_runs_and_lengthens_the_skirt(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "examples").symlink_to(REPO / "examples")
    script = tmp_path / "example.py"
    script.write_text(_python_example())
    names = runpy.run_path(str(script))
    printed = capsys.readouterr().out
    assert "boundary_loops" in printed and "before" in printed
    skirt = trimesh.load(tmp_path / "skirt.glb", force="mesh", process=False)
    longer = trimesh.load(tmp_path / "skirt-longer.obj", force="mesh", process=False)
    assert len(skirt.faces) == names["skirt"].stats()["faces"]
    report = names["longer"].edit.to_json()["chamfer_2d_px"]
    assert report["after"] < report["before"]  # the contour follows the redrawn lines closer
    height = np.ptp(skirt.vertices[:, 1])
    assert np.ptp(longer.vertices[:, 1]) > 1.03 * height  # and the skirt came out longer
