"""The stub `_nnftsmc.pyi` describes the compiled module: the same public names, and for every function and
method the same parameters (names, kinds, defaults) as the module's `__text_signature__`."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

from nnftsmc import _nnftsmc

STUB = Path(_nnftsmc.__file__).with_name("_nnftsmc.pyi")
TREE = ast.parse(STUB.read_text(encoding="utf-8"))


def stub_params(fn: ast.FunctionDef, method: bool):
    """`(name, kind, default)` of each parameter in the stub, `self` dropped for methods."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for arg, default in zip(positional, defaults):
        kind = "POSITIONAL_ONLY" if arg in a.posonlyargs else "POSITIONAL_OR_KEYWORD"
        out.append((arg.arg, kind, _literal(default)))
    if a.vararg:
        out.append((a.vararg.arg, "VAR_POSITIONAL", inspect.Parameter.empty))
    for arg, default in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "KEYWORD_ONLY", _literal(default)))
    if a.kwarg:
        out.append((a.kwarg.arg, "VAR_KEYWORD", inspect.Parameter.empty))
    if method and out and out[0][0] in ("self", "cls"):
        out = out[1:]
    return out


def _literal(node):
    return inspect.Parameter.empty if node is None else ast.literal_eval(node)


def runtime_params(obj, method: bool = False):
    params = [(p.name, p.kind.name, p.default) for p in inspect.signature(obj).parameters.values()]
    if method and params and params[0][0] == "self":
        params = params[1:]
    return params


def stub_items():
    for node in TREE.body:
        if isinstance(node, ast.FunctionDef):
            yield node.name, None, node
        elif isinstance(node, ast.ClassDef):
            yield node.name, node, None


def test_the_stub_and_the_module_have_the_same_names() -> None:
    stub_names = set()
    for node in TREE.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            stub_names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and not node.target.id.startswith("_"):
            stub_names.add(node.target.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.target.id == "__version__":
            stub_names.add("__version__")
    module_names = {n for n in dir(_nnftsmc) if not n.startswith("_")} | {"__version__"}
    assert stub_names == module_names


FUNCTIONS = [node for node in TREE.body if isinstance(node, ast.FunctionDef)]


@pytest.mark.parametrize("fn", FUNCTIONS, ids=[f.name for f in FUNCTIONS])
def test_function_signatures(fn: ast.FunctionDef) -> None:
    assert runtime_params(getattr(_nnftsmc, fn.name)) == stub_params(fn, method=False)


CLASSES = [node for node in TREE.body if isinstance(node, ast.ClassDef)]
MEMBERS = [(c, m) for c in CLASSES for m in c.body if isinstance(m, (ast.FunctionDef, ast.AnnAssign))]


def _is_property(m: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "property" for d in m.decorator_list)


@pytest.mark.parametrize(
    "cls, member", MEMBERS, ids=[f"{c.name}.{getattr(m, 'name', getattr(getattr(m, 'target', None), 'id', '?'))}" for c, m in MEMBERS]
)
def test_class_members(cls: ast.ClassDef, member) -> None:
    runtime = getattr(_nnftsmc, cls.name)
    if isinstance(member, ast.AnnAssign):  # an instance attribute (ParameterError.parameter): set at raise time
        assert issubclass(runtime, BaseException)
        return
    name = member.name
    if name == "__init__":
        assert runtime_params(runtime) == stub_params(member, method=True)
        return
    attr = inspect.getattr_static(runtime, name)
    if _is_property(member):
        assert inspect.isdatadescriptor(attr) and not callable(attr), name
        return
    if name in ("__eq__", "__iter__", "__getnewargs_ex__"):
        assert callable(getattr(runtime, name))
        return
    is_static = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in member.decorator_list)
    assert isinstance(attr, staticmethod) == is_static or (is_static and inspect.isbuiltin(getattr(runtime, name))), name
    assert runtime_params(getattr(runtime, name), method=not is_static) == stub_params(member, method=not is_static), name


@pytest.mark.parametrize("cls", CLASSES, ids=[c.name for c in CLASSES])
def test_every_public_member_is_in_the_stub(cls: ast.ClassDef) -> None:
    runtime = getattr(_nnftsmc, cls.name)
    if issubclass(runtime, BaseException):
        return
    stubbed = {m.name for m in cls.body if isinstance(m, ast.FunctionDef)}
    public = {n for n, _ in inspect.getmembers(runtime) if not n.startswith("_")}
    assert public == stubbed - {"__init__", "__eq__", "__iter__", "__getnewargs_ex__"}
