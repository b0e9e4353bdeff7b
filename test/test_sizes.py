"""Sizes a reader can hold: no class in the package over 200 lines and no function over 60,
read from the source as written (docstrings and comments count: they are read too)."""
from __future__ import annotations

import ast

import pytest

from repo_paths import REPO

PACKAGE = REPO / "fibration_ros"
MAX_CLASS_LINES = 200
MAX_FUNCTION_LINES = 60


def _definitions():
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path.relative_to(REPO), node


def _oversize(kinds, limit):
    return [f"{path}:{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines"
            for path, node in _definitions() if isinstance(node, kinds)
            and node.end_lineno - node.lineno + 1 > limit]


def test_the_package_has_classes_and_functions():
    kinds = {type(node) for _, node in _definitions()}
    assert ast.ClassDef in kinds and ast.FunctionDef in kinds


@pytest.mark.parametrize("kinds, limit", [((ast.ClassDef,), MAX_CLASS_LINES),
                                          ((ast.FunctionDef, ast.AsyncFunctionDef), MAX_FUNCTION_LINES)],
                         ids=["classes", "functions"])
def test_no_definition_is_over_its_size(kinds, limit):
    assert _oversize(kinds, limit) == []
