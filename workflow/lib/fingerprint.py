"""Fingerprints of package code that change only when what the code does can change.

The engine runs behind ``python -m mps``, invisible to snakemake's code trigger, so each rule
carries the fingerprint of the package modules it uses as a param (workflow/rules/common.smk).
A fingerprint hashes, per file in path order, the file's path and

- for ``*.py``: ``ast.dump`` of the parsed module with every docstring removed (comments and
  layout never reach the AST, line numbers are left out of the dump);
- for ``*.yaml``: the parsed document as canonical JSON (sorted keys), so comments drop out;
- for anything else: the bytes.

So a comment, docstring or blank-line edit leaves the fingerprint as it was, and a change of
code (a statement, a constant, an import, a new or removed module) changes it.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
from collections.abc import Iterable
from pathlib import Path

import yaml

_WITH_DOCSTRING = (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)


def _is_docstring(node: ast.stmt) -> bool:
    return isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)


def strip_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` with the docstring of the module and of every class and function removed (in place)."""
    for node in ast.walk(tree):
        if isinstance(node, _WITH_DOCSTRING) and node.body and _is_docstring(node.body[0]):
            node.body = node.body[1:] or [ast.Pass()]
    return tree


def code_text(path: Path) -> str:
    """What of one file counts for its fingerprint (module docstring above)."""
    path = Path(path)
    stat = path.stat()
    return _code_text(path.resolve(), stat.st_mtime_ns, stat.st_size)


@functools.cache
def _code_text(path: Path, _mtime_ns: int, _size: int) -> str:
    """``code_text`` once per file version (the workflow fingerprints overlapping sets of modules)."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".py":
        return ast.dump(strip_docstrings(ast.parse(text, filename=str(path))))
    if path.suffix in (".yaml", ".yml"):
        return json.dumps(yaml.safe_load(text), sort_keys=True, separators=(",", ":"), default=str)
    return text


def package_files(package: Path, patterns: Iterable[str], exclude: Iterable[str] = ()) -> list[Path]:
    """Files of ``package`` matching any glob of ``patterns`` (relative to it), sorted; a file is left
    out if its path relative to the package starts with an entry of ``exclude`` (``"analysis"``
    leaves out ``analysis.py`` and ``analysis/**``). ``__pycache__`` is never included."""
    package = Path(package)
    stems = tuple(exclude)
    found = set()
    for pattern in patterns:
        for p in package.glob(pattern):
            rel = p.relative_to(package)
            if not p.is_file() or "__pycache__" in rel.parts:
                continue
            first = rel.parts[0]
            if first.split(".")[0] in stems:
                continue
            found.add(p)
    return sorted(found)


def fingerprint(package: Path, patterns: Iterable[str], exclude: Iterable[str] = ()) -> str:
    """SHA-256 (hex) over the files of :func:`package_files` as :func:`code_text` reads them."""
    package, patterns = Path(package), tuple(patterns)
    files = package_files(package, patterns, exclude)
    if not files:
        raise FileNotFoundError(f"no file of {package} matches {list(patterns)}")
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(package).as_posix().encode())
        h.update(b"\0")
        h.update(code_text(p).encode())
        h.update(b"\0")
    return h.hexdigest()
