"""The type stubs describe the module: every public name in __init__.pyi exists in coni and
every public name of coni is in the stubs, with the same members for its classes."""

import ast
import inspect
import pathlib

import coni


def stub_tree():
    return ast.parse(pathlib.Path(coni.__file__).with_name("__init__.pyi").read_text())


def stub_names(tree) -> set:
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.ImportFrom) and node.module == "_coni":
            names.update(alias.asname for alias in node.names if alias.asname == alias.name)
    return {name for name in names if not name.startswith("_")}


def test_stub_names_are_the_module_names():
    assert stub_names(stub_tree()) == set(coni.__all__)
    assert all(hasattr(coni, name) for name in coni.__all__)
    public = {name for name, value in vars(coni).items() if not name.startswith("_") and not inspect.ismodule(value)}
    assert public == set(coni.__all__)


def test_stub_classes_have_the_members():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef):
            continue
        members = {item.name for item in node.body if isinstance(item, ast.FunctionDef) and not item.name.startswith("__")}
        members |= {item.target.id for item in node.body if isinstance(item, ast.AnnAssign)}
        cls = getattr(coni, node.name)
        for member in members:
            assert hasattr(cls, member) or member in inspect.signature(cls.__init__).parameters or member in getattr(
                cls, "__annotations__", {}) or _set_in_init(cls, member), f"{node.name}.{member}"


def _set_in_init(cls, member) -> bool:
    try:
        return f"self.{member}" in inspect.getsource(cls.__init__)
    except (OSError, TypeError):
        return False


def test_the_c_stubs_match_the_extension():
    tree = ast.parse(pathlib.Path(coni.__file__).with_name("_coni.pyi").read_text())
    names = {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    names |= {node.target.id for node in tree.body if isinstance(node, ast.AnnAssign)}
    extension = {name for name in dir(coni._coni) if not name.startswith("__")}
    assert names == extension
