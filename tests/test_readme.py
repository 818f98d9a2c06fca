"""The README's Python snippets run as written, each in a fresh interpreter, and do what their
comments say."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

README = REPO / "README.md"

# Runs one snippet (argv[1]) as written, then prints, as the last line, what the test judges:
# the snippet's own variables, read after it ran.
DRIVER = """
import json, sys
namespace = {}
exec(compile(sys.argv[1], "README.md", "exec"), namespace)
facts = {}
if "record" in namespace:
    import coopik
    record, controller = namespace["record"], namespace["controller"]
    facts["error"] = record.error[-1].tolist()
    check = coopik.cross_check(controller.step(record.q[-1], 2.5).problem)
    facts["statuses"] = sorted({s.status.value for s in check.solutions.values()})
    facts["max_difference"] = check.max_difference
    if "step" in namespace:  # the stream's last step against the recorded run's state
        step = namespace["step"]
        facts["stream_t"] = float(step.t)
        facts["stream_q_gap"] = float(abs(step.q - record.q[-2]).max())
        facts["q_scale"] = float(abs(record.q[-2]).max())
if "pair" in namespace:
    facts["nq"] = namespace["pair"].nq
    facts["watched"] = {k: namespace["watched"][k] for k in ("shapes", "pairs")}
print(json.dumps(facts))
"""


def python_blocks() -> list[str]:
    """The README's fenced ``python`` code blocks, in order."""
    return re.findall(r"^```python\n(.*?)^```$", README.read_text(), flags=re.S | re.M)


def run_snippet(block: str) -> tuple[str, dict]:
    """Run `block` in a new interpreter from the repository root, with this checkout's
    coopik first on the path; return what it printed and the facts the driver read."""
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([str(REPO / "src"), os.environ.get("PYTHONPATH", "")]),
    )
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, block],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, f"a README snippet failed:\n{block}\n{done.stderr}"
    *printed, facts = done.stdout.rstrip("\n").split("\n")
    return "\n".join(printed), json.loads(facts)


def test_readme_has_the_two_snippets_and_a_short_quick_start():
    blocks = python_blocks()
    assert len(blocks) == 2, "the README has a quick start and a bring-your-own-robot snippet"
    assert len(blocks[0].strip().splitlines()) <= 15, "the quick start is at most 15 lines"


def test_readme_quick_start_runs():
    printed, facts = run_snippet(python_blocks()[0])
    # "the final relative pose error": printed, and small (the goal is reached; the relative
    # move is 5 cm, so a millimetre and a milliradian are far below it)
    error = np.array(facts["error"])
    assert np.array2string(error).split()[0] in printed
    assert np.linalg.norm(error[:3]) < 1e-3 and np.linalg.norm(error[3:]) < 1e-3
    # "every solver agrees" (the text below the snippet): all solved, to well below the rates'
    # size (about 0.1 rad/s)
    assert facts["statuses"] == ["solved"]
    assert facts["max_difference"] < 1e-5
    # "run records the same loop": the stream's last step (t = 2.49 s, before its integration)
    # is the recorded run's last state but one, to round-off of the joint angles' size
    assert facts["stream_t"] == pytest.approx(2.49)
    assert facts["stream_q_gap"] <= 1e-12 * (1.0 + facts["q_scale"])


def test_readme_bring_your_own_robot_runs():
    printed, facts = run_snippet(python_blocks()[1])
    # two UR5s: 6 joints each, every collision element a shape, arm-arm pairs watched
    assert facts["nq"] == 12
    shapes, pairs = facts["watched"]["shapes"], facts["watched"]["pairs"]
    assert shapes > 0 and pairs > 0
    assert printed.strip().splitlines()[-1] == f"12 joints, {shapes} shapes, {pairs} pairs"
