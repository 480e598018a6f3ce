"""The .pyi stub of the native module matches the built module."""

import ast
from pathlib import Path

import planetmodes
from planetmodes import _core

STUB = Path(planetmodes.__file__).with_name("_core.pyi")


def _stub_names():
    tree = ast.parse(STUB.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_stub_and_module_agree():
    public = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    assert _stub_names() == public


def test_py_typed_is_shipped():
    assert STUB.with_name("py.typed").exists()
