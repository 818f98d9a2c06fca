"""Scenario files as documents: read the YAML safely and validate each case against the schema.

This is the part of loading a scenario that needs neither pinocchio nor the solvers (only PyYAML
and pydantic), so that the command line refuses a bad file at once, before it imports them;
`coopik.scenario` then builds the robots, tasks and solver of each validated case.

YAML is read with libyaml's C parser where PyYAML has it (``yaml.CSafeLoader``; else the
pure-Python ``yaml.SafeLoader``, the same rules and slower). Hostile files are refused: files
over `MAX_FILE_BYTES`, text that is not UTF-8, nesting too deep for the parser, and YAML aliases
that expand past `MAX_NODES` values, counted on the parsed node graph before any value is built.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from .results import check_name
from .schema import ScenarioSpec

BASE_CASE = "base"
"""The name of the one case of a file that has no ``cases``."""
MAX_FILE_BYTES = 1_000_000
"""The largest scenario file read (bytes): the shipped ones are a few kB."""
MAX_NODES = 100_000
"""The most values (mappings, lists, scalars) a scenario may hold once its YAML aliases are
expanded: an alias bomb expands a few lines into billions."""
MAX_INPUT_SHOWN = 60
"""Characters of an offending value quoted in an error message."""

Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""PyYAML's safe loader on libyaml's C parser when PyYAML was built with it."""
_NESTING_LIMIT = "maximum nesting depth"
"""What libyaml's parser says of a document nested past its limit (the Python one recurses)."""


class ScenarioError(ValueError):
    """A scenario file that cannot be run: the message says where and why."""


def _expanded_size(node: yaml.Node, memo: dict[int, int]) -> int:
    """The number of values under the YAML `node` with every aliased node counted each time it
    appears; `memo` (by node) makes it linear in the distinct nodes, as parsed."""
    key = id(node)
    if key not in memo:
        if isinstance(node, yaml.MappingNode):
            children = [child for pair in node.value for child in pair]
        elif isinstance(node, yaml.SequenceNode):
            children = node.value
        else:
            children = []
        memo[key] = 1 + sum(_expanded_size(child, memo) for child in children)
    return memo[key]


def _parse(text: str, path: Path) -> Any:
    """The YAML document of `text`: parsed, its expanded size checked, then built."""
    loader = Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        size = _expanded_size(node, {})
        if size > MAX_NODES:
            raise ScenarioError(
                f"{path}: expands to {size:.3g} values (YAML aliases?), more than {MAX_NODES}"
            )
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_document(path: Path, kind: str = "scenario") -> Any:
    """The parsed YAML of `path` (a `kind` file), or a one-line `ScenarioError` saying why it
    cannot be."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError as exc:
        raise ScenarioError(f"{path}: no such {kind} file") from exc
    except IsADirectoryError as exc:
        raise ScenarioError(f"{path}: is a directory, not a {kind} file") from exc
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(f"{path}: larger than {MAX_FILE_BYTES} bytes: not a {kind} file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {exc.start})") from exc
    try:
        return _parse(text, path)
    except yaml.YAMLError as exc:
        if _NESTING_LIMIT in str(getattr(exc, "problem", "")):
            raise ScenarioError(f"{path}: nested too deeply to be a {kind}") from exc
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ScenarioError(f"{path}: not valid YAML{where}: {first}") from exc
    except RecursionError as exc:
        raise ScenarioError(f"{path}: nested too deeply to be a {kind}") from exc
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(f"{path}: a value cannot be read: {str(exc)[:120]}") from exc


def _shown(value: Any) -> str:
    """`value`'s repr, cut to `MAX_INPUT_SHOWN` characters."""
    text = repr(value)
    return text if len(text) <= MAX_INPUT_SHOWN else text[: MAX_INPUT_SHOWN - 3] + "..."


def _deep_merge(base: dict, override: dict) -> dict:
    """`base` with `override` merged in: mappings merge key by key, anything else replaces."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _touches(override: Any, loc: tuple) -> bool:
    """True when a case's `override` sets the field at `loc`, or a parent or child of it."""
    if not loc:  # the document as a whole (e.g. duration < dt)
        return bool(override)
    node = override
    for part in loc:
        if not isinstance(node, dict) or part not in node:
            return not isinstance(node, dict) and node is not override
        node = node[part]
    return True


def _format_validation(
    path: Path, case: str | None, error: ValidationError, override: dict | None = None
) -> str:
    """One line: every problem (at most 5) as ``field: what``, values cut short; a problem in
    the file's base part (not in the case's override) names no case."""
    errors = error.errors()
    in_case = override is not None and any(_touches(override, e["loc"]) for e in errors)
    where = f"{path}" + (f" (case {case!r})" if case is not None and in_case else "")
    parts = []
    for e in errors[:5]:
        loc = ".".join(str(p) for p in e["loc"]) or "<top level>"
        quiet = e["type"] in ("extra_forbidden", "missing") or isinstance(e.get("input"), dict)
        got = "" if quiet or "input" not in e else f" (got {_shown(e['input'])})"
        parts.append(f"{loc}: {e['msg'][:200]}{got}")
    more = f"; and {len(errors) - 5} more" if len(errors) > 5 else ""
    return f"{where}: " + "; ".join(parts) + more


def case_specs(document: Any, path: Path) -> dict[str, tuple[ScenarioSpec, dict | None]]:
    """Each case of a parsed scenario by name: its validated spec and what its entry under
    ``cases`` sets (None: the file has no ``cases``). `path` names the file in errors."""
    if not isinstance(document, dict):
        raise ScenarioError(f"{path}: a scenario must be a mapping, got {type(document).__name__}")
    document = dict(document)
    given_cases = document.pop("cases", None)
    overrides = given_cases or {BASE_CASE: {}}
    if not isinstance(overrides, dict):
        raise ScenarioError(f"{path}: cases: must map case names to overrides")
    specs: dict[str, tuple[ScenarioSpec, dict | None]] = {}
    for name, override in overrides.items():
        try:
            check_name(name)
        except ValueError as exc:
            raise ScenarioError(f"{path}: cases: {exc}") from exc
        if not isinstance(override, dict):
            raise ScenarioError(f"{path}: cases.{name}: must be a mapping of overrides")
        merged = _deep_merge(document, override)
        given = override if given_cases else None
        try:
            spec = ScenarioSpec.model_validate(merged)
        except ValidationError as exc:
            raise ScenarioError(_format_validation(path, str(name), exc, given)) from exc
        specs[str(name)] = (spec, given)
    return specs
