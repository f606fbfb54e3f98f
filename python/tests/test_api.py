# The stub file names every public name of the module with its parameters, and every public
# name has a docstring (help(ftstune.simulate) is useful).
import ast
from pathlib import Path

import ftstune

STUB = Path(ftstune.__file__).with_name("ftstune.pyi")


def stub_defs():
    tree = ast.parse(STUB.read_text())
    funcs = {n.name: [a.arg for a in n.args.args] for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name for n in tree.body if isinstance(n, ast.ClassDef)}
    return funcs, classes


def public():
    return {n: getattr(ftstune, n) for n in dir(ftstune) if not n.startswith("_")}


def test_stub_matches_module():
    funcs, classes = stub_defs()
    names = public()
    routines = {n for n, v in names.items() if callable(v) and not isinstance(v, type)}
    types = {n for n, v in names.items() if isinstance(v, type)}
    assert routines == set(funcs), routines ^ set(funcs)
    assert types == classes, types ^ classes
    for n in routines:  # pybind11's signature line (the first of the docstring) has the stub's parameters
        first = names[n].__doc__.splitlines()[0]
        sig = first[first.index("(") + 1: first.rindex(")", 0, first.index("->"))]
        params = [p.split("=")[0].split(":")[0].strip() for p in sig.split(",") if p.strip()]
        assert params == funcs[n], (n, params, funcs[n])


def test_docstrings():
    for n, v in public().items():
        if n.startswith("__"):
            continue
        assert v.__doc__ and len(v.__doc__) > 30, n
    for cls in (ftstune.Problem, ftstune.Trajectory, ftstune.Batch):
        for n, v in vars(cls).items():
            if not n.startswith("_"):
                assert v.__doc__ and len(v.__doc__) > 5, (cls.__name__, n)
