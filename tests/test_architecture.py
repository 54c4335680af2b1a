"""The size limits of the pipeline's modules and functions, and that nothing outside the pipeline reads
its private state (issue 17: the retargeter must not grow back into the one room every behaviour lives
in)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = ROOT / "dextwist" / "pipeline"
MAX_MODULE_LINES = 300
MAX_FUNCTION_LINES = 60


def oversized(root: Path, max_module: int, max_function: int) -> list[str]:
    """Modules under ``root`` (recursively; paths relative to it) longer than ``max_module`` lines, and
    functions (methods, nested functions; docstring and decorators included) longer than
    ``max_function`` lines."""
    out = []
    for path in sorted(root.rglob("*.py")):
        src = path.read_text()
        rel = path.relative_to(root).as_posix()
        n = len(src.splitlines())
        if n > max_module:
            out.append(f"{rel}: {n} lines")
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([node.lineno] + [d.lineno for d in node.decorator_list])
                length = node.end_lineno - first + 1
                if length > max_function:
                    out.append(f"{rel}:{node.lineno} {node.name}: {length} lines")
    return out


def test_pipeline_modules_and_functions_stay_small():
    assert PIPELINE.is_dir()
    assert oversized(PIPELINE, MAX_MODULE_LINES, MAX_FUNCTION_LINES) == []


def test_the_size_check_finds_what_is_too_long(tmp_path):
    (tmp_path / "sub").mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(70))
    (tmp_path / "sub" / "long.py").write_text(f"@staticmethod\ndef f():\n{body}\n")
    (tmp_path / "short.py").write_text("def g():\n    return 1\n")
    assert oversized(tmp_path, 50, 60) == ["sub/long.py: 72 lines", "sub/long.py:2 f: 72 lines"]


def test_nothing_outside_the_pipeline_reads_its_private_state():
    pattern = re.compile(r"rt\._|\._latched|twist_objective\.ref")
    hits = []
    for top in ("dextwist", "tests"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if PIPELINE in path.parents or path == Path(__file__).resolve():
                continue
            for i, line in enumerate(path.read_text().splitlines(), 1):
                if pattern.search(line):
                    hits.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert hits == []
