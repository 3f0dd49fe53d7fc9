"""The tree's layering and sizes: every import points down, every module and class stays small.

``w2m_core`` is layered by stage, lowest first; a unit (a top-level module or subpackage of
``w2m_core``) imports only units of lower layers, never one of its own layer or above. Above the
whole core lies ``storage`` and above it ``flows``. A new unit must be placed in ``LAYERS`` here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("w2m_core", "storage", "flows")

LAYERS: tuple[tuple[str, ...], ...] = (
    ("w2m_core.errors",),
    ("w2m_core.params",),
    ("w2m_core.types",),
    ("w2m_core.grid",),
    ("w2m_core.geo", "w2m_core.geojson"),
    (
        "w2m_core.recordings",
        "w2m_core.metrics",
        "w2m_core.nn",
        "w2m_core.postprocess",
        "w2m_core.render",
        "w2m_core.planfile",
        "w2m_core.vectorise",
        "w2m_core.registration",
    ),
    (
        "w2m_core.odometry",
        "w2m_core.fusion",
        "w2m_core.frames",
        "w2m_core.orientation",
        "w2m_core.cascade_params",
    ),
    ("w2m_core.baseline",),
    ("w2m_core.cascade", "w2m_core.pipeline"),
    ("w2m_core.synth",),
    ("w2m_core.training",),
    ("w2m_core.testing",),
    ("storage",),
    ("flows",),
)
LEVEL = {unit: k for k, layer in enumerate(LAYERS) for unit in layer}
MAX_MODULE_LINES = 500
MAX_CLASS_LINES = 300


def _unit(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] == "w2m_core":
        return ".".join(parts[:2]) if len(parts) > 1 else None
    return parts[0] if parts[0] in PACKAGES else None


def _module_name(path: Path) -> str:
    name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    return name.removesuffix(".__init__")


def _sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def _imports(path: Path) -> list[tuple[int, str]]:
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
    return out


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_point_down(path: Path) -> None:
    unit = _unit(_module_name(path))
    if unit is None:  # w2m_core/__init__.py
        return
    assert unit in LEVEL, f"{unit} is in no layer; place it in LAYERS of {Path(__file__).name}"
    for line, module in _imports(path):
        target = _unit(module)
        if target is None or target == unit:
            continue
        assert target in LEVEL, f"{path.name}:{line} imports {module}, which is in no layer"
        assert LEVEL[target] < LEVEL[unit], (
            f"{path.relative_to(ROOT)}:{line} imports {module}: {unit} (layer {LEVEL[unit]}) may only "
            f"import lower layers, {target} is layer {LEVEL[target]}"
        )


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_modules_and_classes_stay_small(path: Path) -> None:
    text = path.read_text()
    n_lines = text.count("\n")
    assert n_lines <= MAX_MODULE_LINES, f"{path.relative_to(ROOT)} has {n_lines} lines; split it by job"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ClassDef):
            size = (node.end_lineno or node.lineno) - node.lineno + 1
            assert size <= MAX_CLASS_LINES, f"{path.name}: class {node.name} has {size} lines"


def test_an_upward_import_is_caught(tmp_path: Path) -> None:
    """The check itself: a grid module importing the pipeline is reported."""
    bad = tmp_path / "bad.py"
    bad.write_text("from w2m_core.pipeline import plan_walks\n")
    assert _imports(bad) == [(1, "w2m_core.pipeline")]
    assert LEVEL["w2m_core.pipeline"] > LEVEL["w2m_core.grid"]
    assert _unit("w2m_core.grid._walk") == "w2m_core.grid" and _unit("numpy") is None


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_package_imports_the_benchmarks(path: Path) -> None:
    """The independent test generator (benchmarks/independent) must stay unseen by training."""
    for line, module in _imports(path):
        assert module.split(".")[0] != "benchmarks", f"{path.relative_to(ROOT)}:{line} imports {module}"


def test_the_independent_generator_imports_nothing_of_ours() -> None:
    for path in sorted((ROOT / "benchmarks" / "independent").rglob("*.py")):
        for line, module in _imports(path):
            assert module.split(".")[0] not in (*PACKAGES, "tests"), f"{path.name}:{line} imports {module}"
