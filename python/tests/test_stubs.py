"""The type stubs name exactly what the native extension defines, with matching signatures."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import tprf
from tprf import _tprf

STUB = Path(tprf.__file__).with_name("_tprf.pyi")


def _stub_tree():
    return ast.parse(STUB.read_text())


def _stub_names():
    names = {}
    for node in _stub_tree().body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
    return names


def test_stub_names_match_the_extension():
    defined = {n for n in dir(_tprf) if not n.startswith("_")} | {"__version__"}
    stubbed = {n for n in _stub_names() if not n.startswith("_") or n == "__version__"}
    assert stubbed == defined


def test_stub_function_parameters_match():
    for name, node in _stub_names().items():
        if not isinstance(node, ast.FunctionDef):
            continue
        sig = inspect.signature(getattr(_tprf, name))
        stub_params = [a.arg for a in node.args.args + node.args.kwonlyargs]
        assert stub_params == list(sig.parameters), name


def test_stub_class_members_exist():
    for name, node in _stub_names().items():
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(_tprf, name)
        for item in node.body:
            if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                assert hasattr(cls, item.name), f"{name}.{item.name}"


def test_public_functions_have_docstrings():
    for mod in (tprf, tprf.solve, tprf.mitsuba):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if callable(obj):
                assert inspect.getdoc(obj), f"{mod.__name__}.{name} has no docstring"
