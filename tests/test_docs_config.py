"""docs/config.md documents every configuration key, section by section, and nothing that is not one."""

from __future__ import annotations

import dataclasses
import re
import typing
from pathlib import Path

import pytest

from dextwist.pipeline.config import RetargeterConfig

DOC = Path(__file__).resolve().parents[1] / "docs" / "config.md"


def _section_class(path: str) -> type:
    cls = RetargeterConfig
    for name in path.split(".") if path else []:
        cls = typing.get_type_hints(cls)[name]
    return cls


def _keys(cls: type) -> set[str]:
    """The section's own keys (its fields that are not sections themselves)."""
    hints = typing.get_type_hints(cls)
    return {f.name for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(hints[f.name])}


def _documented() -> dict[str, set[str]]:
    """Section path ('' for the top level) → the keys named in the first cell of its table rows."""
    out: dict[str, set[str]] = {}
    section = None
    for line in DOC.read_text().splitlines():
        if line.startswith("#"):
            m = re.search(r"`\[([a-z_.]+)\]`", line)
            section = m.group(1) if m else ("" if line.strip() == "## Top level" else None)
            if section is not None:
                out.setdefault(section, set())
        elif section is not None and line.startswith("| `"):
            for name in re.findall(r"`([A-Za-z_0-9.]+)`", line.split("|")[1]):
                sub, _, key = name.rpartition(".")  # `solver.name` in [vector]: [vector.solver] name
                path = ".".join(p for p in (section, sub) if p)
                out.setdefault(path, set()).add(key)
    return out


DOCUMENTED = _documented()


@pytest.mark.parametrize("section", sorted(DOCUMENTED))
def test_every_key_of_a_section_is_documented_and_every_documented_key_exists(section):
    keys = _keys(_section_class(section))
    doc = DOCUMENTED[section]
    assert not keys - doc, f"[{section}] keys missing from docs/config.md: {sorted(keys - doc)}"
    assert not doc - keys, f"[{section}] docs/config.md names keys that do not exist: {sorted(doc - keys)}"


def test_every_section_has_its_table():
    def sections(cls: type, prefix: str) -> list[str]:
        hints = typing.get_type_hints(cls)
        out = [prefix]
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(hints[f.name]):
                out += sections(hints[f.name], f"{prefix}.{f.name}" if prefix else f.name)
        return out

    assert set(sections(RetargeterConfig, "")) <= set(DOCUMENTED)
