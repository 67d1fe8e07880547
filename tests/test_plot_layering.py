"""Plots depend on results, never the reverse: no result or study module imports the plot package at module level,
and the plot package imports result classes only for type checking (or, for constants, one way)."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "drivedyn"
CONSUMERS = {"report.py", "cli.py"}  # commands that draw: they may import plots


def _top_level_imports(path: Path) -> list[str]:
    """Modules imported by the module body itself (not inside functions, not under TYPE_CHECKING), absolute."""
    rel = path.relative_to(SRC.parent).with_suffix("")
    package = list(rel.parts[:-1])
    out = []
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            out.append(".".join(base + ([node.module] if node.module else [])))
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names]
    return out


def test_no_result_module_imports_the_plot_package_at_import_time():
    offenders = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC)
        if rel.parts[0] in ("plot", "reproduce") or rel.name in CONSUMERS:
            continue
        offenders += [f"{rel}: {m}" for m in _top_level_imports(path) if m.startswith("drivedyn.plot")]
    assert offenders == []


def test_plot_modules_import_no_result_classes_at_import_time():
    allowed = {"drivedyn.study.sweep"}  # TABLE_2_4, a constant of the sweep results (plot -> results, one way)
    offenders = []
    for path in (SRC / "plot").glob("*.py"):
        for m in _top_level_imports(path):
            if m.startswith("drivedyn.") and not m.startswith(("drivedyn.plot", "drivedyn.errors")) and m not in allowed:
                offenders.append(f"plot/{path.name}: {m}")
    assert offenders == []
