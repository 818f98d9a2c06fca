"""The README's quick start runs as written and does what its comments say."""

from __future__ import annotations

import re

import numpy as np
from conftest import REPO


def test_readme_quick_start_runs(capsys, monkeypatch):
    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a Python quick start"
    monkeypatch.chdir(REPO)
    namespaces = []
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)
        namespaces.append(namespace)
    quick = namespaces[0]
    printed = capsys.readouterr().out
    # "the final relative pose error": printed, and small (the goal is reached)
    error = quick["record"].error[-1]
    assert np.array2string(error).split()[0] in printed
    assert np.linalg.norm(error[:3]) < 1e-3 and np.linalg.norm(error[3:]) < 1e-3
    # "every solver answers it, and they agree"
    check = quick["coopik"].cross_check(quick["step"].problem)
    assert {s.status.value for s in check.solutions.values()} == {"solved"}
    assert check.max_difference < 1e-5
    assert str(check).splitlines()[0] in printed
