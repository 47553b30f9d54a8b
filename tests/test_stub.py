"""The stub `_nnftsmc.pyi` describes the compiled module: the same public names, for every function and method
the same parameters (names, kinds, defaults) as the module's `__text_signature__`, and the run record
(`RECORD`, what `simulate` returns) as the module exports it."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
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


# The run record: the stub's `RECORD`, `TRAJECTORY_COLUMNS` and `_Record` (what `simulate` returns) against
# what the module exports and returns.

ARRAY_TYPES = {"float64": "npt.NDArray[np.float64]", "bool": "npt.NDArray[np.bool_]"}
RUN_KEYS = ["status", "metrics", "gains", "gain_set"]


def _stub_record():
    """`(key, annotation)` of each field of the stub's `_Record`, in its order."""
    node = next(n for n in TREE.body if isinstance(n, ast.Assign) and ast.unparse(n.targets[0]) == "_Record")
    fields = node.value.args[1]
    return [(ast.literal_eval(k), ast.unparse(v)) for k, v in zip(fields.keys, fields.values)]


def _conforms(value, annotation: ast.expr) -> bool:
    """Whether `value` is what a stub annotation of `str`, `int`, `bool` and `Tuple[...]` says."""
    if isinstance(annotation, ast.Name):
        return type(value) is {"str": str, "int": int, "bool": bool}[annotation.id]
    assert isinstance(annotation, ast.Subscript) and ast.unparse(annotation.value) == "Tuple"
    args = annotation.slice.elts if isinstance(annotation.slice, ast.Tuple) else [annotation.slice]
    if not isinstance(value, tuple):
        return False
    if len(args) == 2 and isinstance(args[1], ast.Constant) and args[1].value is Ellipsis:
        return all(_conforms(v, args[0]) for v in value)
    return len(value) == len(args) and all(_conforms(v, a) for v, a in zip(value, args))


def _stub_constant(name: str) -> ast.expr:
    return next(n.annotation for n in TREE.body if isinstance(n, ast.AnnAssign) and ast.unparse(n.target) == name)


@pytest.mark.parametrize("name", ["RECORD", "TRAJECTORY_COLUMNS", "STATE_KEYS", "SCENARIO_LAYOUT", "SEGMENT_LAYOUT"])
def test_the_record_constants_have_the_stubs_fields(name: str) -> None:
    assert _conforms(getattr(_nnftsmc, name), _stub_constant(name))


def test_the_stubs_record_is_the_modules() -> None:
    arrays = [(n, ARRAY_TYPES[dtype]) for n, _, dtype, _, _ in _nnftsmc.RECORD]
    stub = _stub_record()
    assert stub[: len(arrays)] == arrays
    assert [k for k, _ in stub[len(arrays) :]] == RUN_KEYS


def test_simulate_returns_the_record_the_stub_declares() -> None:
    raw = _nnftsmc.simulate(_nnftsmc.paper_scenario(1), duration=0.01)
    assert list(raw) == [k for k, _ in _stub_record()]
    for name, width, dtype, _, _ in _nnftsmc.RECORD:
        a = raw[name]
        assert a.dtype == np.dtype(dtype) and a.shape == ((10,) if width == 1 else (10, width)), name


def test_the_batch_holds_the_records_columns() -> None:
    columns = _nnftsmc.TRAJECTORY_COLUMNS
    assert len(set(columns)) == len(columns)
    for name, width, _, _, held in _nnftsmc.RECORD:
        assert held == () or (len(held) == width and set(held) <= set(columns)), name


def test_every_state_dict_has_the_cores_state_keys() -> None:
    keys = _nnftsmc.STATE_KEYS
    assert keys == ("position", "velocity", "attitude", "attitude_rate")
    plant = _nnftsmc.Plant(_nnftsmc.QuadrotorParams.preset("A"))
    assert tuple(plant.state) == keys
    assert tuple(_nnftsmc.Sensor("ekf-mocap").measure(plant.state, 1e-3)) == keys
    assert tuple(_nnftsmc.noise_model("ekf-mocap")) == keys
    assert tuple(p[1] for p, _, _ in _nnftsmc.SCENARIO_LAYOUT if p[0] == "initial") == keys
