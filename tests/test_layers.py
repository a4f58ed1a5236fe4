"""The layering of ``docs/design.md`` holds for the imports: every arrow points down, no
module imports another's private names, and nothing imports in a cycle."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sweep", "identify")

#: What each layer may import from the two packages (module names relative to the
#: repository, prefixes allowed).
ALLOWED = {
    "sweep._names": (),
    "sweep._version": (),
    "sweep.model": ("sweep._names",),
    "sweep._kernels": ("sweep._kernels", "sweep._names", "sweep.model"),
}
#: Third-party modules only some layers may use.
HEAVY = {"xarray": ("sweep._kernels", "sweep.model", "sweep._names"),
         "matplotlib": ("sweep._kernels", "sweep.model", "sweep._names", "sweep.grid",
                        "sweep.simulation", "sweep.response", "sweep.blocks", "sweep.cases",
                        "sweep.io", "sweep.config", "identify.fit", "identify.select",
                        "identify.design")}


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


@pytest.mark.parametrize("name", list(MODULES))
def test_each_layer_imports_only_what_lies_below_it(name):
    for module, names in _imports(name, MODULES[name]):
        for layer, allowed in ALLOWED.items():
            if name == layer or name.startswith(layer + "."):
                for target in _internal(module, names):
                    assert target.startswith(allowed) and allowed, (name, target)
        top = module.split(".")[0]
        if top in HEAVY:
            assert not name.startswith(HEAVY[top]), (name, module)
        if top == "dask":
            assert name == "sweep.distributed", name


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
