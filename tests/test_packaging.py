"""Packaging and architecture guards."""

import io
import sys
import tokenize
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
HAND_WORDS = ("allegro", "leap", "shadow", "inspire", "ability")


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_package_folder_is_listed():
    listed = set(_pyproject()["tool"]["setuptools"]["packages"])
    found = set()
    for init in (ROOT / "dextwist").rglob("__init__.py"):
        found.add(".".join(init.parent.relative_to(ROOT).parts))
    found |= {"dextwist.solvers", "dextwist.robots"}
    assert found <= listed, f"add to pyproject packages: {sorted(found - listed)}"


def test_builtin_backends_are_entry_points():
    eps = _pyproject()["project"]["entry-points"]["dextwist.solvers"]
    assert {"fd", "gn_qp", "casadi"} <= set(eps)


def _code_tokens(path: Path):
    """Names and string literals of a module, without comments and docstrings."""
    toks = list(tokenize.generate_tokens(io.StringIO(path.read_text()).readline))
    prev_significant = None
    for tok in toks:
        if tok.type == tokenize.STRING:
            # a string right after a newline/indent (or at the top) is a docstring
            if prev_significant in (None, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT):
                prev_significant = tok.type
                continue
            yield tok
        elif tok.type in (tokenize.NAME, tokenize.NUMBER):
            yield tok
        if tok.type not in (tokenize.COMMENT, tokenize.NL):
            prev_significant = tok.type


def test_library_code_names_no_particular_hand():
    """Nothing in dextwist/ or solvers/ names a hand: hands are described by their role files
    (robots/) and configs (dextwist/configs/). (That nothing assumes a joint count, order, finger
    count or axis convention is checked by running every part on the LEAP hand, whose conventions
    differ from the Allegro's: tests/test_leap.py.)"""
    offenders = []
    for folder in ("dextwist", "solvers"):
        for path in (ROOT / folder).rglob("*.py"):
            if "_proto" in path.parts:
                continue
            for tok in _code_tokens(path):
                text = tok.string.lower()
                if tok.type != tokenize.NUMBER and any(w in text for w in HAND_WORDS):
                    offenders.append(f"{path.relative_to(ROOT)}:{tok.start[0]} {tok.string[:40]}")
    assert not offenders, "\n".join(offenders)


def test_bundled_robots_ship_as_package_data():
    data = _pyproject()["tool"]["setuptools"]["package-data"]["dextwist.robots"]
    assert "*/*.urdf" in data and "*/*.toml" in data
