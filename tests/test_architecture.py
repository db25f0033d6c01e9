"""The package's structure, as docs/architecture.md describes it: layers import downward
only, no module is long without saying why, and the public API is documented."""
import ast
import inspect
from pathlib import Path

import vesselnet as vn

PKG = Path(vn.__file__).parent
# bottom to top; a module may import its own layer and the ones before it
LAYERS = ["units", "files", "names", "limits", "bundled", "backend", "model", "reference", "kernels", "solver", "network",
          "run", "app"]
MAX_LINES = 500


def _layer(parts):
    """Layer of a module path relative to the package ('model', ...), or None for the
    package's own __init__ / __main__."""
    name = parts[0].removesuffix(".py")
    return name if name in LAYERS else None


def _imports(path):
    """Layers imported (relatively) by the module at path."""
    rel = path.relative_to(PKG).parts
    pkg_depth = len(rel) - 1                       # folders between the package and the file
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            up = node.level - 1                    # levels above the module's own folder
            base = list(rel[:pkg_depth])[:max(pkg_depth - up, 0)]
            target = base + (node.module.split(".") if node.module else [])
            if target:
                out.add(_layer(target))
            else:                                  # from .. import backend, ...
                out |= {_layer([a.name]) for a in node.names}
    return out - {None}


def test_layers_import_downward_only():
    wrong = []
    for path in PKG.rglob("*.py"):
        own = _layer(path.relative_to(PKG).parts)
        if own is None:
            continue
        for target in _imports(path):
            if LAYERS.index(target) > LAYERS.index(own):
                wrong.append(f"{path.relative_to(PKG)} ({own}) imports {target}")
    assert not wrong, "\n".join(wrong)


def test_the_checker_sees_an_upward_import(tmp_path):
    # the rule above must be able to fail: a model module importing the solver is caught
    bad = PKG / "model" / "_probe_upward.py"
    try:
        bad.write_text("from ..solver import Solver\n")
        assert _imports(bad) == {"solver"}
    finally:
        bad.unlink()


def test_no_module_is_long_without_a_reason():
    long = []
    for path in PKG.rglob("*.py"):
        text = path.read_text()
        if len(text.splitlines()) > MAX_LINES and "long because" not in (ast.get_docstring(
                ast.parse(text)) or ""):
            long.append(f"{path.relative_to(PKG)}: {len(text.splitlines())} lines")
    assert not long, "\n".join(long)


def test_public_api_is_documented_and_typed():
    missing = []
    for name in vn.__all__:
        obj = getattr(vn, name)
        if inspect.ismodule(obj):
            members = [(n, f) for n, f in vars(obj).items()
                       if not n.startswith("_") and inspect.isfunction(f)
                       and f.__module__ == obj.__name__]
        else:
            members = [(name, obj)]
            if inspect.isclass(obj):
                members += [(f"{name}.{n}", f) for n, f in vars(obj).items()
                            if not n.startswith("_") and (inspect.isfunction(f)
                                                          or isinstance(f, (property, classmethod)))]
        for label, f in members:
            f = f.fget if isinstance(f, property) else getattr(f, "__func__", f)
            if not (f.__doc__ or "").strip():
                missing.append(f"{label}: no docstring")
            if inspect.isfunction(f) and name not in ("tubelaw", "wall"):
                sig = inspect.signature(f)
                untyped = [p for p in sig.parameters if p not in ("self", "cls")
                           and sig.parameters[p].annotation is inspect.Parameter.empty]
                if untyped and sig.return_annotation is inspect.Signature.empty:
                    missing.append(f"{label}: no type hints")
    assert not missing, "\n".join(missing)


def _module_name(path):
    """'run.cohort' for vesselnet/run/cohort.py, 'network' for a package's __init__."""
    parts = list(path.relative_to(PKG).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _module_imports(path, known):
    """The package's modules that the module at `path` imports, at its top or inside a
    function (a lazy import closes a circle as surely as a top-level one)."""
    rel = path.relative_to(PKG)
    here = list(rel.parent.parts)                 # the package the module sits in
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = here[:len(here) - (node.level - 1)] if node.level > 1 else here
            mod = base + (node.module.split(".") if node.module else [])
            for alias in node.names:              # from . import x: x may be a module
                cand = ".".join(mod + [alias.name])
                out.add(cand if cand in known else ".".join(mod))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("vesselnet."):
                    out.add(alias.name.removeprefix("vesselnet."))
    return {m for m in out if m in known and m != _module_name(path)}


def import_cycles(pkg=PKG):
    """The circles of imports between the package's modules (each a list of names)."""
    import networkx as nx
    paths = list(pkg.rglob("*.py"))
    known = {_module_name(p) for p in paths}
    G = nx.DiGraph()
    for p in paths:
        for target in _module_imports(p, known):
            src = _module_name(p)
            # a package's __init__ that re-exports its modules is not a circle with them
            if not (target.startswith(src + ".") or src == ""):
                G.add_edge(src, target)
    return [c for c in nx.simple_cycles(G)]


def test_no_module_imports_itself_in_a_circle():
    cycles = import_cycles()
    assert not cycles, "\n".join(" -> ".join(c + [c[0]]) for c in cycles)


def test_the_circle_check_sees_a_lazy_circle():
    # run/ensemble.py importing run/cohort.py inside a function (as it once did) is caught
    probe = PKG / "run" / "_probe_circle.py"
    try:
        probe.write_text("def f():\n    from .cohort import sweep\n")
        known = {_module_name(p) for p in PKG.rglob("*.py")}
        assert _module_imports(probe, known) == {"run.cohort"}
        back = PKG / "run" / "_probe_back.py"
        back.write_text("from ._probe_circle import f\n")
        probe.write_text("def f():\n    from ._probe_back import f\n")
        assert any(set(c) == {"run._probe_circle", "run._probe_back"} for c in import_cycles())
    finally:
        probe.unlink()
        (PKG / "run" / "_probe_back.py").unlink(missing_ok=True)
