"""The layering of ``docs/design.md`` holds for the imports: every arrow points down, no
module imports another's private names, and nothing imports in a cycle."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sweep", "identify")

#: The layers, bottom up (``docs/design.md``, "Layers"): each package of ``sweep`` (or
#: module at its top) and what it may import from the two packages besides itself.
#: An entry allows that module and everything under it.
_BASE = ("sweep._names", "sweep._lazy", "sweep.signals")
_ONE_RUN = (*_BASE, "sweep._kernels", "sweep.model", "sweep.io")
ALLOWED = {
    "sweep._names": (),
    "sweep._lazy": (),
    "sweep._version": (),
    "sweep.signals": (),
    "sweep.model": ("sweep._names", "sweep.signals"),
    "sweep._kernels": ("sweep._names", "sweep.model"),
    "sweep.io": (*_BASE, "sweep._version"),
    "sweep.motion": _ONE_RUN,
    "sweep.batch": (*_ONE_RUN, "sweep.motion"),
    "sweep.forced": (*_ONE_RUN, "sweep.motion", "sweep.batch"),
    "sweep.plot": (*_BASE, "sweep.model", "sweep.io", "sweep.batch.period_map"),
    "sweep.cli": ("sweep",),
    "sweep.console": ("sweep.signals", "sweep.cli"),
    "sweep": ("sweep._lazy", "sweep._version"),
    # identification builds on the public API, the model, one run, files and pictures
    "identify": ("identify", "=sweep", "sweep.signals", "sweep.model", "sweep.motion", "sweep.io",
                 "sweep.plot"),
}
#: Third-party modules and the layers that may import them (nothing else may).
ONLY_IN = {"matplotlib": ("sweep.plot", "sweep.cli", "identify.plot", "identify.cli"),
           "dask": ("sweep.batch.distributed",)}
#: Third-party modules these layers must not import (the kernels, the model and what the
#: command line's parsers load stay free of xarray).
NEVER_IN = {"xarray": ("sweep._kernels", "sweep.model", "sweep._names", "sweep._lazy",
                       "sweep._version", "sweep.signals", "sweep.io.terminal", "sweep.io.config",
                       "sweep.io.csv_files", "sweep.cli")}


def _under(name, prefixes):
    """Whether module ``name`` is one of ``prefixes`` or lies under one (``=p``: p
    itself only)."""
    return any(name == p[1:] if p.startswith("=") else name == p or name.startswith(p + ".")
               for p in prefixes)


def _layer(name):
    """The most specific layer ``name`` belongs to."""
    return max((layer for layer in ALLOWED if _under(name, (layer,))), key=len, default=None)


def _modules():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            yield name, path


def _imports(name, path):
    """(imported module, imported names) for every import in the file, wherever it is."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            yield module, tuple(a.name for a in node.names)


MODULES = dict(_modules())


def _internal(module, names):
    """The package modules an import statement reaches (a ``from package import mod``
    reaches the submodule)."""
    if module in MODULES:
        subs = [f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES]
        return subs or [module]
    return []


def test_every_module_belongs_to_a_layer():
    assert not [name for name in MODULES if _layer(name) is None]
    assert set(ALLOWED) >= {f"sweep.{p.name}" for p in (ROOT / "sweep").iterdir()
                            if p.is_dir() and (p / "__init__.py").exists()}


@pytest.mark.parametrize("name", list(MODULES))
def test_each_layer_imports_only_what_lies_below_it(name):
    layer = _layer(name)
    for module, names in _imports(name, MODULES[name]):
        for target in _internal(module, names):
            assert _under(target, (layer, *ALLOWED[layer])), (name, target)
        top = module.split(".")[0]
        if top in ONLY_IN:
            assert _under(name, ONLY_IN[top]), (name, module)
        if top in NEVER_IN:
            assert not _under(name, NEVER_IN[top]), (name, module)


def test_identify_uses_no_private_name_of_sweep():
    for name in (n for n in MODULES if n.startswith("identify")):
        for module, names in _imports(name, MODULES[name]):
            if module.startswith("sweep"):
                assert not any(part.startswith("_") for part in module.split(".")), module
                assert not [n for n in names if n.startswith("_") and not n.startswith("__")], \
                    (name, module)


@pytest.mark.parametrize("name", list(MODULES))
def test_no_module_imports_another_modules_private_names(name):
    for module, names in _imports(name, MODULES[name]):
        if module in MODULES and module != name:
            private = [n for n in names if n.startswith("_") and not n.startswith("__")
                       and f"{module}.{n}" not in MODULES]
            assert not private, (name, module, private)


def test_the_package_imports_form_no_cycle():
    graph = {name: set() for name in MODULES}
    for name, path in MODULES.items():
        for module, names in _imports(name, path):
            graph[name].update(t for t in _internal(module, names)
                               if t != name and not name.startswith(t + "."))
    # a package's __init__ re-exports its modules: an edge into it is an edge into
    # the module that defines the name, so leave __init__ files out of the cycle search
    inits = {n for n, p in MODULES.items() if p.name == "__init__.py"}
    state = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node] - inits):
            if state.get(nxt) == "open":
                raise AssertionError("import cycle: " + " -> ".join(trail + [nxt]))
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for start in sorted(set(graph) - inits):
        if start not in state:
            visit(start, [start])


@pytest.mark.slow
def test_no_code_is_repeated_in_the_packages():
    # pylint's similarity checker at 6 lines, as docs/design.md promises
    lint = pytest.importorskip("pylint.lint")
    import io
    from contextlib import redirect_stdout

    out = io.StringIO()
    with redirect_stdout(out):
        run = lint.Run(["--disable=all", "--enable=duplicate-code",
                        "--min-similarity-lines=6", "--score=n",
                        str(ROOT / "sweep"), str(ROOT / "identify")], exit=False)
    assert run.linter.msg_status == 0, out.getvalue()


def test_no_kernel_takes_more_than_eight_arguments():
    # the model travels as one record, the grid and the limits as tuples
    kernels = [p for n, p in MODULES.items()
               if n.startswith("sweep._kernels.") or n == "identify._nnls"]
    assert len(kernels) >= 7
    for path in kernels:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef):
                n_args = len(node.args.args) + len(node.args.kwonlyargs)
                assert n_args <= 8, (path.name, node.name, n_args)


def test_no_line_is_longer_than_100_characters():
    sources = [path for folder in (*PACKAGES, "tests", "scripts")
               for path in sorted((ROOT / folder).rglob("*.py"))]
    long = [f"{path.relative_to(ROOT)}:{n}" for path in sources
            for n, line in enumerate(path.read_text().splitlines(), 1) if len(line) > 100]
    assert len(sources) > 50 and not long, long
