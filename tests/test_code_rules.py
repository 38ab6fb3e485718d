"""A house rule a reader can check mechanically: no function over 80 lines in the three packages."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("theory", "lammps_inputs", "granpost")
MAX_LINES = 80
# long functions other work on this branch's siblings is splitting (remove once merged)
PENDING: set[str] = set()  # functions allowed over the limit while a split is under way (none now)


def long_functions(root: Path = ROOT) -> dict[str, int]:
    """{'path:qualified.name': lines} of the functions longer than MAX_LINES in the packages."""
    out = {}
    for pkg in PACKAGES:
        for f in sorted((root / pkg).glob("*.py")):
            def walk(node, prefix=""):
                for ch in ast.iter_child_nodes(node):
                    if isinstance(ch, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        n = ch.end_lineno - ch.lineno + 1
                        if n > MAX_LINES:
                            out[f"{f.relative_to(root)}:{prefix}{ch.name}"] = n
                        walk(ch, prefix + ch.name + ".")
                    elif isinstance(ch, ast.ClassDef):
                        walk(ch, prefix + ch.name + ".")
            walk(ast.parse(f.read_text()))
    return out


def test_no_function_over_80_lines():
    too_long = {k: n for k, n in long_functions().items() if k not in PENDING}
    assert not too_long, f"functions over {MAX_LINES} lines: {too_long}"

