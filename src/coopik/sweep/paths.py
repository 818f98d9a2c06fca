"""Paths into a scenario document, such as ``robots[1].base.position[0]``: parse, read, set.

A path is dot-separated keys, each optionally followed by ``[i]`` list indices. It must name
an existing leaf of the full scenario document (every default filled in), so that a typo is an
error before any run, not a thousand failed runs.
"""

from __future__ import annotations

import re
from typing import Any

_SEGMENT = re.compile(r"^(?P<key>[^.\[\]]+)(?P<indices>(\[\d+\])*)$")

Step = str | int


def parse_path(path: str) -> tuple[Step, ...]:
    """The keys (str) and list indices (int) of `path`, in order."""
    steps: list[Step] = []
    for segment in path.split("."):
        match = _SEGMENT.match(segment)
        if match is None:
            raise ValueError(
                f"path {path!r}: bad segment {segment!r} (expected key or key[i], e.g. "
                "robots[1].base.position[0])"
            )
        steps.append(match["key"])
        steps.extend(int(i) for i in re.findall(r"\[(\d+)\]", match["indices"]))
    return tuple(steps)


def _where(steps: tuple[Step, ...]) -> str:
    text = ""
    for step in steps:
        text += f"[{step}]" if isinstance(step, int) else ("." if text else "") + step
    return text or "<top level>"


def _child(node: Any, steps: tuple[Step, ...], k: int) -> Any:
    step = steps[k]
    here = _where(steps[:k])
    if isinstance(step, int):
        if not isinstance(node, list):
            raise ValueError(f"{here} is not a list, cannot take [{step}]")
        if step >= len(node):
            raise ValueError(f"{here} has {len(node)} items, no [{step}]")
        return node[step]
    if not isinstance(node, dict):
        raise ValueError(f"{here} is not a mapping, cannot take {step!r}")
    if step not in node:
        raise ValueError(f"{here} has no key {step!r}; keys: {sorted(node)}")
    return node[step]


def get_path(document: Any, path: str) -> Any:
    """The value at `path` in `document`; ValueError naming where the path breaks."""
    steps = parse_path(path)
    node = document
    for k in range(len(steps)):
        node = _child(node, steps, k)
    return node


def set_path(document: Any, path: str, value: Any) -> None:
    """Replace the existing value at `path` in `document` (in place) by `value`."""
    steps = parse_path(path)
    node = document
    for k in range(len(steps) - 1):
        node = _child(node, steps, k)
    _child(node, steps, len(steps) - 1)  # the leaf must exist
    node[steps[-1]] = value


def check_leaf(document: Any, path: str) -> None:
    """Raise ValueError unless `path` names a number, string or boolean of `document`."""
    value = get_path(document, path)
    if value is None:
        raise ValueError(f"{path} is unset (null) in the scenario: give it a value there first")
    if isinstance(value, dict | list):
        kind = "mapping" if isinstance(value, dict) else f"list of {len(value)}"
        raise ValueError(f"{path} is a {kind}, not a single value: index into it")
