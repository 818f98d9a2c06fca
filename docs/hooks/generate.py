"""MkDocs hook: the parts of the docs that are generated from the code at build time.

A page asks for a generated block with a marker line, which is replaced by Markdown:

* ``<!-- coopik:scenarios -->``: the shipped scenarios (``configs/scenarios/*.yaml``), each
  loaded and validated, with its cases;
* ``<!-- coopik:merge-example -->``: one case of ``paper.yaml`` before and after the merge;
* ``<!-- coopik:solvers -->``: ``coopik.available_solvers()`` and the class behind each name;
* ``<!-- coopik:tolerances -->``: the solvers' tolerance constants, values and docstrings;
* ``<!-- coopik:exports -->``: ``coopik.__all__``, each name linked to its reference entry.

Every ``yaml`` code block titled ``*.yaml`` on a page is a whole scenario file: it is
validated (and built) with `coopik.scenario.scenario_from_document`, so a documented example
that stops being valid fails the build. So does an unknown marker.

The functions below need coopik, pydantic and PyYAML only (not MkDocs), so the tests and
``docs/generate_reference.py`` (the reference pages committed under ``docs/reference/``, among
them `render_schema`'s) can call them too.
"""

from __future__ import annotations

import ast
import functools
import inspect
import itertools
import re
import sys
import textwrap
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))  # document this checkout's coopik

import annotated_types  # noqa: E402  (pydantic's constraint objects)
import yaml  # noqa: E402
from pydantic import BaseModel  # noqa: E402
from pydantic.fields import FieldInfo  # noqa: E402
from pydantic_core import PydanticUndefined  # noqa: E402

import coopik  # noqa: E402
from coopik import schema  # noqa: E402
from coopik.scenario import _deep_merge, load_scenario, scenario_from_document  # noqa: E402

SCENARIOS = ROOT / "configs" / "scenarios"
MARKER = re.compile(r"^<!-- coopik:([a-z-]+) -->$", re.M)
YAML_FILE_BLOCK = re.compile(r'^```yaml[^\n]*title="([^"]+\.yaml)"[^\n]*\n(.*?)^```$', re.M | re.S)


# --------------------------------------------------------------------------------- the schema


CODE_SPAN = re.compile(r"(``.+?``|`[^`]+`)")


def _cell(text: str) -> str:
    """`text` on one line, safe in a Markdown table cell: ``|`` escaped outside code spans
    (Python-Markdown does not split a row inside a code span, and shows an escape there)."""
    parts = CODE_SPAN.split(" ".join(text.split()))
    return "".join(part if i % 2 else part.replace("|", "\\|") for i, part in enumerate(parts))


def _anchor(model: type[BaseModel]) -> str:
    return model.__name__.lower()


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _constraints(metadata: list[Any]) -> list[str]:
    """Human-readable constraints from pydantic's metadata (``> 0``, ``length 3``, ...)."""
    out: list[str] = []
    lengths: dict[str, int] = {}
    for item in metadata:
        if isinstance(item, FieldInfo):
            out += _constraints(item.metadata)
        elif isinstance(item, annotated_types.Gt):
            out.append(f"> {item.gt}")
        elif isinstance(item, annotated_types.Ge):
            out.append(f">= {item.ge}")
        elif isinstance(item, annotated_types.Lt):
            out.append(f"< {item.lt}")
        elif isinstance(item, annotated_types.Le):
            out.append(f"<= {item.le}")
        elif isinstance(item, annotated_types.MinLen):
            lengths["min"] = item.min_length
        elif isinstance(item, annotated_types.MaxLen):
            lengths["max"] = item.max_length
    if lengths:
        lo, hi = lengths.get("min"), lengths.get("max")
        if lo == hi:
            out.append(f"length {lo}")
        else:
            out.append(
                " ".join(
                    part
                    for part in (f"length >= {lo}" if lo else "", f"<= {hi}" if hi else "")
                    if part
                )
            )
    return out


def _type(tp: Any, metadata: list[Any] | None = None) -> str:
    """A field's type as Markdown (models link to their table; no ``|``, tables split on it)."""
    extra = _constraints(metadata or [])
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        base, *more = typing.get_args(tp)
        return _type(base, [*(metadata or []), *more])
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        text = " or ".join(_type(a) for a in args)
        if len(args) < len(typing.get_args(tp)):
            text += " or `null`"
        return text
    if origin is Literal:
        text = " or ".join(f"`{_flow(v)}`" for v in typing.get_args(tp))
    elif origin is list:
        (item,) = typing.get_args(tp)
        text = f"list of {_type(item)}"
    elif origin is dict:
        key, value = typing.get_args(tp)
        text = f"mapping of {_type(key)} to {_type(value)}"
    elif _is_model(tp):
        text = f"[{tp.__name__}](#{_anchor(tp)})"
    elif isinstance(tp, type):
        text = f"`{tp.__name__}`"
    else:
        text = f"`{tp}`"
    return text + (f" ({', '.join(extra)})" if extra else "")


def _yaml(value: Any) -> str:
    """A value as inline YAML in a code span."""
    if isinstance(value, BaseModel):
        # A model default: show only what differs from that model's own defaults.
        value = value.model_dump(exclude_defaults=True)
    return f"`{_flow(value)}`"


def _flow(value: Any) -> str:
    """`value` as one line of YAML flow style (no document-end marker after a scalar)."""
    text = yaml.safe_dump(value, default_flow_style=True, sort_keys=False, width=10_000)
    return text.strip().removesuffix("...").strip()


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "**required**"
    if field.default_factory is not None:
        return _yaml(field.default_factory())  # type: ignore[call-arg]
    if field.default is PydanticUndefined:
        return ""
    return _yaml(field.default)


@functools.cache  # reading a class's source parses its whole module: once per class
def _attribute_docstrings(model: type[BaseModel]) -> dict[str, str]:
    """``name: "docstring"`` pairs written under a field in the class body, if any (read
    only: the dict is shared by every caller)."""
    try:
        source = textwrap.dedent(inspect.getsource(model))
    except (OSError, TypeError):
        return {}
    body = ast.parse(source).body[0].body  # type: ignore[attr-defined]
    out: dict[str, str] = {}
    for node, after in itertools.pairwise(body):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            out[node.target.id] = inspect.cleandoc(after.value.value)
    return out


UNIT = re.compile(r"\s*\bUnit: ([^.]+)\.\s*$")
"""A description's unit: its last sentence, ``Unit: <unit>.`` (schema.py writes it so)."""


def _description(model: type[BaseModel], name: str, field: FieldInfo) -> tuple[str, str]:
    """A field's unit (empty without one) and meaning, from its description or the docstring
    written under it in the class body."""
    text = field.description
    if not text:
        for cls in model.__mro__:
            if _is_model(cls) and name in _attribute_docstrings(cls):
                text = _attribute_docstrings(cls)[name]
                break
    text = " ".join((text or "").split())
    unit = UNIT.search(text)
    if unit:
        text = text[: unit.start()]
    keys = [field.discriminator] if isinstance(field.discriminator, str) else []
    keys += _discriminators(field.annotation)
    for key in keys:
        text = (text + " " if text else "") + f"Which model applies is chosen by its `{key}` key."
    return (unit.group(1) if unit else ""), _cell(text)


def _nested_models(tp: Any) -> list[type[BaseModel]]:
    """The models a field's type refers to, in order."""
    if _is_model(tp):
        return [tp]
    return [m for arg in typing.get_args(tp) for m in _nested_models(arg)]


def _path_suffix(tp: Any) -> str:
    """How a YAML path steps into the models of a type: ``[]`` for a list, ``.<name>`` a dict."""
    origin = typing.get_origin(tp)
    inner = [arg for arg in typing.get_args(tp) if _nested_models(arg)]
    if origin is list:
        return "[]" + (_path_suffix(inner[0]) if inner else "")
    if origin is dict:
        return ".<name>" + (_path_suffix(inner[0]) if inner else "")
    return _path_suffix(inner[0]) if inner else ""


def _discriminators(tp: Any) -> list[str]:
    """The discriminator keys inside a type (e.g. the ``type`` of an obstacle)."""
    out: list[str] = []
    for arg in typing.get_args(tp):
        if isinstance(arg, FieldInfo) and isinstance(arg.discriminator, str):
            out.append(arg.discriminator)
        out += _discriminators(arg)
    return out


def schema_models(root: type[BaseModel] = schema.ScenarioSpec) -> dict[type[BaseModel], list[str]]:
    """Every model reachable from `root`, in first-use order, with every YAML path it is at."""
    paths: dict[type[BaseModel], list[str]] = {root: []}

    def walk(model: type[BaseModel], prefix: str, stack: tuple[type[BaseModel], ...]) -> None:
        for name, field in model.model_fields.items():
            path = prefix + name + _path_suffix(field.annotation)
            for nested in _nested_models(field.annotation):
                paths.setdefault(nested, [])
                if path not in paths[nested]:
                    paths[nested].append(path)
                if nested not in stack:
                    walk(nested, path + ".", (*stack, nested))

    walk(root, "", (root,))
    return paths


def _validator_notes(model: type[BaseModel]) -> list[str]:
    """The docstrings of the model's own validators (the checks across fields)."""
    notes = []
    for decorator in model.__pydantic_decorators__.model_validators.values():
        doc = inspect.getdoc(decorator.func)
        if doc:
            notes.append(" ".join(doc.split()))
    return notes


def _field_path(used_at: list[str], name: str) -> str:
    """A field's YAML path: under the model's one place, or ``….name`` when it has several."""
    if not used_at:
        return f"`{name}`"
    if len(used_at) == 1:
        return f"`{used_at[0]}.{name}`"
    return f"`….{name}`"


def render_model(model: type[BaseModel], used_at: list[str]) -> str:
    """One model: an anchor, a heading, its docstring, where it is used, then the table of its
    fields (name, YAML path, type, default, unit, meaning). Plain Markdown: it reads the same on
    GitHub and on the site."""
    where = f"`{used_at[0]}`" if len(used_at) == 1 else "the top level" if not used_at else ""
    title = f"### {model.__name__} " + (f"(at {where})" if where else f"(at {len(used_at)} places)")
    lines = [f'<a id="{_anchor(model)}"></a>', "", title, ""]
    doc = inspect.getdoc(model) or ""
    if doc and model.__doc__ is not None and "__doc__" in model.__dict__:
        lines += [" ".join(doc.split()), ""]
    if used_at:
        lines += [f"Used at: {', '.join(f'`{p}`' for p in used_at)}.", ""]
    else:
        lines += ["The top level of a scenario file.", ""]
    for note in _validator_notes(model):
        lines += [f"Checked: {note}", ""]
    header = ["Field", "YAML path", "Type", "Default", "Unit", "Meaning"]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for name, field in model.model_fields.items():
        unit, meaning = _description(model, name, field)
        cells = [
            f"`{name}`",
            _field_path(used_at, name),
            _type(field.annotation, field.metadata),
            _default(field),
            unit or "-",
            meaning,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    if model.model_config.get("extra") == "forbid":
        lines += ["", "Any other key is an error."]
    return "\n".join(lines) + "\n"


def render_schema() -> str:
    """The whole schema reference, `ScenarioSpec` first."""
    return "\n".join(render_model(m, paths) for m, paths in schema_models().items())


# ------------------------------------------------------------------------------ the scenarios


def _secondary_summary(spec: schema.ScenarioSpec) -> str:
    s = spec.secondary
    on = []
    if s.obstacles.enabled:
        on.append(f"obstacles ({s.obstacles.rows} rows)")
    if s.joint_limits.enabled:
        on.append("joint limits")
    for h in s.hand_pose:
        if h.enabled:
            parts = [
                p for p, keep in (("position", h.position), ("orientation", h.orientation)) if keep
            ]
            on.append(f"hand {h.hand} {' + '.join(parts)}")
    return ", ".join(on) or "none (minimum norm)"


def render_scenarios(directory: Path = SCENARIOS) -> str:
    """A section per shipped scenario file: its description and a table of its cases."""
    out = []
    for path in sorted(directory.glob("*.yaml")):
        scenario = load_scenario(path)
        first = scenario.case().spec
        robots = (
            " and ".join(f"`{r.urdf}`" for r in first.robots)
            if first.robots is not None
            else f"one URDF (`{first.system.urdf}`)"  # type: ignore[union-attr]
        )
        out += [
            f"### `{path.relative_to(ROOT)}`",
            "",
            " ".join(first.description.split()),
            "",
            f"Robots: {robots}. Run it with `coopik run {path.relative_to(ROOT)}`.",
            "",
            "| case | task | secondary tasks | solver (damping) | dt, duration (s) |",
            "|---|---|---|---|---|",
        ]
        for name, case in scenario.cases.items():
            spec = case.spec
            out.append(
                f"| `{name}` | {spec.task.mode} | {_secondary_summary(spec)} | "
                f"`{spec.solver.name}` ({spec.solver.damping:g}) | {spec.dt:g}, "
                f"{spec.duration:g} |"
            )
        out.append("")
    return "\n".join(out)


def render_merge_example(path: Path = SCENARIOS / "paper.yaml", case: str = "obstacle") -> str:
    """A case's override and the ``secondary`` section it produces, from the real file."""
    document = yaml.safe_load(path.read_text())
    override = document.pop("cases")[case]
    merged = _deep_merge(document, override)

    def block(data: Any) -> str:
        return "```yaml\n" + yaml.safe_dump(data, sort_keys=False).rstrip() + "\n```"

    return "\n".join(
        [
            f"The base document of `{path.relative_to(ROOT)}` has:",
            "",
            block({"secondary": document["secondary"]}),
            "",
            f"Its case `{case}` says:",
            "",
            block({"cases": {case: override}}),
            "",
            f"so case `{case}` runs with:",
            "",
            block({"secondary": merged["secondary"]}),
            "",
        ]
    )


def validate_yaml_blocks(markdown: str, where: str) -> int:
    """Validate every ```` ```yaml title="x.yaml" ```` block as a scenario; return how many."""
    count = 0
    for title, text in YAML_FILE_BLOCK.findall(markdown):
        try:
            scenario_from_document(yaml.safe_load(text), ROOT / "docs" / title)
        except Exception as error:
            raise ValueError(
                f"{where}: the example {title} is not a valid scenario: {error}"
            ) from error
        count += 1
    return count


# -------------------------------------------------------------------------------- the solvers


def render_solvers() -> str:
    """A table: every available solver name, its class and the first line of its docstring."""
    lines = ["| name | class | what it is |", "|---|---|---|"]
    for name in coopik.available_solvers():
        cls = type(coopik.make_solver(name))
        path = f"{cls.__module__}.{cls.__qualname__}"
        summary = (inspect.getdoc(cls) or "").split("\n\n")[0]
        summary = _cell(summary)
        lines.append(f"| `{name}` | [`{cls.__qualname__}`][{path}] | {summary} |")
    return "\n".join(lines) + "\n"


TOLERANCES = (
    ("coopik.solvers.closed_form", ("RANK_TOL", "RCOND", "SINGULAR_DAMPING")),
    ("coopik.solvers.verdict", ("ROW_TOL", "SPEED_FLOOR")),
    ("coopik.solvers._common", ("COST_SCALE", "DAMPING_RESOLUTION", "TIME_LIMIT")),
    ("coopik.solvers.qp", ("PENALTY", "EPS", "PROXQP_EPS_ABS", "PROXQP_RHO", "BACKEND_OPTIONS")),
    ("coopik.solvers.direct", ("_PROXQP_EPS_DUAL_INF", "PROXQP_MAX_ITER", "PROXQP_MAX_ITER_IN")),
)
"""The solvers' tolerance constants shown on the solver page, by module."""


def module_attribute_docstrings(module: types.ModuleType) -> dict[str, str]:
    """``name: "docstring"`` for the module-level assignments followed by a string."""
    body = ast.parse(inspect.getsource(module)).body
    out: dict[str, str] = {}
    for node, after in itertools.pairwise(body):
        target = node.targets[0] if isinstance(node, ast.Assign) else getattr(node, "target", None)
        if (
            isinstance(node, ast.Assign | ast.AnnAssign)
            and isinstance(target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            out[target.id] = inspect.cleandoc(after.value.value)
    return out


def render_tolerances() -> str:
    """A table of the solvers' tolerance constants: value and docstring, from the code."""
    import importlib

    lines = []
    for module_name, names in TOLERANCES:
        module = importlib.import_module(module_name)
        docs = module_attribute_docstrings(module)
        lines += ["", f"`{module_name}`:", "", "| constant | value | what it is |", "|---|---|---|"]
        for name in names:
            value = getattr(module, name)
            if isinstance(value, dict):
                shown = "<br>".join(f"`{k}`: `{_flow(v)}`" for k, v in value.items())
            else:
                shown = f"`{value!r}`"
            text = _cell(docs.get(name, ""))
            lines.append(f"| `{name}` | {shown} | {text} |")
    return "\n".join(lines).strip() + "\n"


# ---------------------------------------------------------------------------- the public names


def _canonical(obj: Any) -> str | None:
    module = getattr(obj, "__module__", None)
    name = getattr(obj, "__qualname__", None)
    if isinstance(obj, types.ModuleType):
        return obj.__name__
    if module and name and module.startswith("coopik"):
        return f"{module}.{name}"
    return None


def render_exports() -> str:
    """A table of ``coopik.__all__``: each name, where it is defined, its summary line."""
    lines = ["| `coopik.<name>` | summary *(the module that defines it)* |", "|---|---|"]
    for name in coopik.__all__:
        obj = getattr(coopik, name)
        path = _canonical(obj)
        summary = _cell((inspect.getdoc(obj) or "").split("\n\n")[0])
        link = f"[`{name}`][{path}]" if path else f"`{name}`"
        if path and not isinstance(obj, types.ModuleType):
            summary += f" *(`{path.rsplit('.', 1)[0]}`)*"
        lines.append(f"| {link} | {summary} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------ the hook

GENERATORS = {
    "scenarios": render_scenarios,
    "merge-example": render_merge_example,
    "solvers": render_solvers,
    "tolerances": render_tolerances,
    "exports": render_exports,
}


def expand(markdown: str, where: str = "<page>") -> str:
    """`markdown` with every marker replaced and every scenario example validated."""

    def replace(match: re.Match[str]) -> str:
        key = match.group(1)
        if key not in GENERATORS:
            raise ValueError(f"{where}: unknown marker coopik:{key}; known: {list(GENERATORS)}")
        return GENERATORS[key]()

    validate_yaml_blocks(markdown, where)
    return MARKER.sub(replace, markdown)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """MkDocs event: expand the page's markers before it is converted."""
    return expand(markdown, page.file.src_path)
