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
    """Each class's methods and attributes in the stubs are the class's (an attribute set in
    __init__ is found in its source: it exists only on instances)."""
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(coni, node.name)
        source = inspect.getsource(cls)
        for item in node.body:
            if isinstance(item, ast.FunctionDef):
                assert hasattr(cls, item.name), f"{node.name}.{item.name}"
            elif isinstance(item, ast.AnnAssign):
                name = item.target.id
                assert hasattr(cls, name) or f"self.{name}" in source, f"{node.name}.{name}"
        public = {name for name in vars(cls) if not name.startswith("_")}
        stubbed = {item.name for item in node.body if isinstance(item, ast.FunctionDef)}
        assert public <= stubbed, f"{node.name}: not in the stubs: {public - stubbed}"


def test_the_c_stubs_match_the_extension():
    tree = ast.parse(pathlib.Path(coni.__file__).with_name("_coni.pyi").read_text())
    names = {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    names |= {node.target.id for node in tree.body if isinstance(node, ast.AnnAssign)}
    extension = {name for name in dir(coni._coni) if not name.startswith("__")}
    assert names == extension
    for node in tree.body:  # the extension's classes: their methods
        if isinstance(node, ast.ClassDef):
            cls = getattr(coni._coni, node.name)
            members = {item.name for item in node.body if isinstance(item, ast.FunctionDef) and not item.name.startswith("__")}
            members |= {item.target.id for item in node.body if isinstance(item, ast.AnnAssign)}
            public = {name for name in vars(cls) if not name.startswith("_")}  # its own, not inherited
            assert members == public, node.name
