"""The import layering of ``dualarc``, checked from the source with :mod:`ast` (nothing is
imported or run).

Every ``import`` and ``from ... import`` counts: at module level, inside functions, under
``if TYPE_CHECKING:``; relative imports are resolved.  The checks:

(a) no import cycle among the modules of ``src/dualarc`` (the test names the cycle);
(b) no private name (``_name``, not a dunder) imported from another module, in ``src/dualarc``
    and ``benchmarks/``, except from or into the modules of :data:`PRIVATE_IMPORTS_ALLOWED`;
(c) the layers: a module imports only modules of its own layer or of a lower one;
(d) a ratchet on long functions (issue 19): no more functions of ``src/dualarc`` longer than
    :data:`LONG_FUNCTION_LINES` lines than :data:`MAX_LONG_FUNCTIONS` (lower it when a split
    brings the count down; never raise it);
(e) a ratchet on wide functions (issue 19): no more Python functions of ``src/dualarc`` with
    more than :data:`WIDE_FUNCTION_PARAMETERS` parameters than :data:`MAX_WIDE_FUNCTIONS`
    (compiled kernels are left out: a numba kernel takes its arrays one by one).

The layers, lowest first:

0. the foundation (these import only one another):
   ``dualarc`` itself (``__init__``: ``__version__``), ``units``, ``validation`` (input checks),
   ``attitude`` (quaternions, DCMs, Euler angles), ``_jit`` (numba or plain Python),
   ``provenance`` (``TRUTH_FED``), ``progress`` (the console progress line), ``outputs`` (the
   command line's output folders and :func:`~dualarc.outputs.json_ready`) and ``trajectory``
   (the truth record the plant writes and the sensors read), ``frames`` (sensor axes and
   navigation frames at the edges: FRD/FLU/mounting matrices, NED/ENU), ``kernels`` (which
   compiled kernels a job calls, by name, and the progress line while they compile);
1. ``plant/``: the simulated aircraft (truth);
2. ``sensors/``: sensor models, the array's geometry, the sensor log;
3. ``estimators/``: filters and the array algorithms;
4. ``readers``, ``readers_base``, ``readers_blocks``, ``readers_rows``, ``readers_ardupilot``,
   ``readers_ros``,
   ``api``: recorded
   logs (BROAD HDF5, PX4 ULog, ArduPilot DataFlash, ROS 2 bags, CSV) read into a
   :class:`~dualarc.sensors.log.SensorLog`, and attitude metrics against their reference; it
   sits above ``estimators`` (its metrics take their estimates), and only the command line,
   ``api`` (and the benchmarks) import it; ``api`` (``dualarc.estimate``,
   ``dualarc.read_log``) wraps the filter and the readers; the package's ``__getattr__``
   loads it by name on first use (``importlib``, no import statement: ``import dualarc``
   stays light);
5. ``studies/``, ``design/``, ``scale/``: the analyses (they import one another; (a) keeps that
   free of cycles); their ``cli.py`` modules (``dualarc design``, ``dualarc sweep``) belong to
   their package's layer;
6. ``report/``: the HTML report of the studies;
7. ``cli``, ``__main__``, ``commands/``: the command line (one module per command).

A module added at the top level must be given a layer in :data:`TOP_LEVEL`.
"""

from __future__ import annotations

import ast
import itertools
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = SRC / "dualarc"
BENCHMARKS = ROOT / "benchmarks"

FOUNDATION, PLANT, SENSORS, ESTIMATORS, READERS, ANALYSES, REPORT, CLI = range(8)
LAYER_NAMES = ("foundation", "plant", "sensors", "estimators", "readers",
               "studies/design/scale", "report", "cli")
#: Layer of each subpackage.
SUBPACKAGES = {"plant": PLANT, "sensors": SENSORS, "estimators": ESTIMATORS,
               "studies": ANALYSES, "design": ANALYSES, "scale": ANALYSES, "report": REPORT,
               "commands": CLI}
#: Layer of each top-level module (``""``: the package's ``__init__``).
TOP_LEVEL = {"": FOUNDATION, "units": FOUNDATION, "validation": FOUNDATION,
             "attitude": FOUNDATION, "_jit": FOUNDATION, "provenance": FOUNDATION,
             "progress": FOUNDATION, "outputs": FOUNDATION, "trajectory": FOUNDATION,
             "frames": FOUNDATION, "kernels": FOUNDATION,
             "readers": READERS, "readers_base": READERS, "readers_blocks": READERS,
             "readers_ardupilot": READERS, "readers_rows": READERS,
             "readers_ros": READERS, "api": READERS, "cli": CLI, "__main__": CLI}

#: Modules that may import private names of other modules, or whose private names others
#: may import.  Empty: keep it so.
PRIVATE_IMPORTS_ALLOWED: frozenset[str] = frozenset()

#: Imports against the layer order that are accepted for now: ``(importer, imported)`` ->
#: the reason.  Empty: keep it so.
LAYER_EXCEPTIONS: dict[tuple[str, str], str] = {}

#: A function longer than this (lines from its ``def`` to its last line, docstring included)
#: counts as long.
LONG_FUNCTION_LINES = 60
#: The most long functions ``src/dualarc`` may hold (issue 19: 66 when the ratchet was set
#: up, 40 after the split of the studies, design, plant, sensors and api modules, 38 after
#: read_broad's and read_px4's steps were shared with their block readers, issue 21; 15
#: after the split of the filter, sensor log, smoother, scale, reader and thesis functions,
#: the rest being compiled kernels but complementary_filter; 14 after it, every one left a
#: compiled kernel, whose split measured slower: issue 19's notes).
#: Only lower it.
MAX_LONG_FUNCTIONS = 14

#: A function with more parameters than this (``self`` / ``cls``, ``*args`` and ``**kwargs``
#: not counted) counts as wide: the brief's "more than about eight parameters
#: is a design smell".
WIDE_FUNCTION_PARAMETERS = 8
#: The most wide Python functions ``src/dualarc`` may hold (issue 19: 19 when the ratchet was
#: set up; 7 once the detectors', filters' and studies' settings became frozen dataclasses:
#: left are the public entry points whose keywords a user passes by name (``da.estimate``,
#: ``simulate``, ``monte_carlo``, ``run_sweep``, ``da.Filter``) and the kernel's two batch
#: runners).  Only lower it.
MAX_WIDE_FUNCTIONS = 7


@dataclass(frozen=True)
class Import:
    """One imported name: ``source`` the module it comes from, ``name`` the name taken from
    it (``None`` for ``import x.y`` or when the name is itself a submodule)."""

    importer: str
    source: str
    name: str | None
    path: Path
    line: int

    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def _module_name(path: Path, base: Path) -> str:
    parts = list(path.relative_to(base).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules(base: Path, folder: Path) -> dict[str, Path]:
    return {_module_name(p, base): p for p in sorted(folder.rglob("*.py"))}


MODULES = _modules(SRC, PACKAGE)
BENCH_MODULES = _modules(BENCHMARKS, BENCHMARKS)


def _imports(module: str, path: Path, known: dict[str, Path]) -> list[Import]:
    """Every import of ``path`` whose source is one of the ``known`` modules."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: list[Import] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                name = alias.name
                while name and name not in known:
                    name = name.rpartition(".")[0]
                if name:
                    out.append(Import(module, name, None, path, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".") if package else []
                base = base[: len(base) - (node.level - 1)]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}" if source else alias.name
                if sub in known:
                    out.append(Import(module, sub, None, path, node.lineno))
                elif source in known:
                    out.append(Import(module, source, alias.name, path, node.lineno))
    return out


def _src_imports() -> list[Import]:
    return [i for m, p in MODULES.items() for i in _imports(m, p, MODULES)]


def _layer(module: str) -> int:
    parts = module.split(".")
    assert parts[0] == "dualarc", module
    if len(parts) > 2 or (len(parts) == 2 and parts[1] in SUBPACKAGES):
        return SUBPACKAGES[parts[1]]
    return TOP_LEVEL[parts[1] if len(parts) == 2 else ""]


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a closed path ``[a, b, ..., a]``, or ``None``."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return [*path[path.index(w):], w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        path.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


# ------------------------------------------------------------------------------- tests
def test_every_module_has_a_layer():
    missing = []
    for m in MODULES:
        try:
            _layer(m)
        except KeyError:
            missing.append(m)
    assert not missing, (f"modules without a layer: {missing}; add them to TOP_LEVEL or "
                         "SUBPACKAGES of tests/test_layering.py (and to its docstring)")


def test_the_import_graph_is_found():
    # guards the parser: a few edges that exist, relative and absolute, module and function
    # level, and a submodule imported by name (``from . import observability as O``)
    edges = {(i.importer, i.source) for i in _src_imports()}
    for edge in [("dualarc.attitude", "dualarc.validation"),
                 ("dualarc.outputs", "dualarc"),
                 ("dualarc.design.cli", "dualarc.design.observability"),
                 ("dualarc.commands.estimate", "dualarc.readers"),
                 ("dualarc.estimators.array_rates", "dualarc.sensors.geometry")]:
        assert edge in edges, edge


def test_no_import_cycles():
    graph: dict[str, set[str]] = {}
    lines: dict[tuple[str, str], str] = {}
    for i in _src_imports():
        if i.source != i.importer:
            graph.setdefault(i.importer, set()).add(i.source)
            lines.setdefault((i.importer, i.source), i.where())
    cycle = _find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle) + "\n" + "\n".join(
        f"  {a} -> {b} at {lines[a, b]}" for a, b in itertools.pairwise(cycle))


def _is_private(name: str | None) -> bool:
    return bool(name) and name.startswith("_") and not (name.startswith("__")
                                                        and name.endswith("__"))


def test_no_private_names_imported_across_modules():
    assert PRIVATE_IMPORTS_ALLOWED <= MODULES.keys(), "PRIVATE_IMPORTS_ALLOWED names no module"
    found = [i for i in _src_imports() if _is_private(i.name)]
    for m, p in BENCH_MODULES.items():
        found += [i for i in _imports(m, p, MODULES) if _is_private(i.name)]
        found += [i for i in _imports(m, p, BENCH_MODULES) if _is_private(i.name)]
    bad = [f"{i.where()}: {i.name} from {i.source}" for i in found
           if i.importer not in PRIVATE_IMPORTS_ALLOWED
           and i.source not in PRIVATE_IMPORTS_ALLOWED]
    assert not bad, ("private names imported from another module (make them public, with a "
                     "docstring and type hints, or move them where they are used):\n  "
                     + "\n  ".join(bad))


def test_the_layers():
    bad = []
    for i in _src_imports():
        low, high = _layer(i.importer), _layer(i.source)
        if high > low and (i.importer, i.source) not in LAYER_EXCEPTIONS:
            bad.append(f"{i.where()}: {i.importer} ({LAYER_NAMES[low]}) imports "
                       f"{i.source} ({LAYER_NAMES[high]})")
    assert not bad, "imports against the layer order:\n  " + "\n  ".join(bad)


def test_the_layer_exceptions_are_still_needed():
    edges = {(i.importer, i.source) for i in _src_imports()}
    stale = [e for e in LAYER_EXCEPTIONS if e not in edges]
    assert not stale, f"LAYER_EXCEPTIONS lists imports that are gone: {stale}"


def _long_functions_in(source: str, where: str) -> list[tuple[int, str]]:
    """``(lines, "where:line name")`` of every function of ``source`` longer than
    :data:`LONG_FUNCTION_LINES` (methods and nested functions included)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            if n > LONG_FUNCTION_LINES:
                out.append((n, f"{where}:{node.lineno} {node.name}"))
    return out


def _long_functions() -> list[tuple[int, str]]:
    found = []
    for p in MODULES.values():
        found += _long_functions_in(p.read_text(encoding="utf-8"), str(p.relative_to(ROOT)))
    return sorted(found, reverse=True)


def _compiled(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Decorated with a compiling decorator: ``njit``, ``jit`` or one of ``_jit``'s variants
    (``njit_inline``, ``njit_alloc``, ``K.njit``, ``_njit``), bare or called."""
    for d in node.decorator_list:
        f = d.func if isinstance(d, ast.Call) else d
        name = (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")).lstrip("_")
        if name == "jit" or name.startswith("njit"):
            return True
    return False


def _wide_functions_in(source: str, where: str) -> list[tuple[int, str]]:
    """(parameters, "where:line name") of every function of ``source`` with more than
    :data:`WIDE_FUNCTION_PARAMETERS` parameters that is not a compiled kernel."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) or _compiled(node):
            continue
        a = node.args
        names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
        n = len(names) - (1 if names and names[0] in ("self", "cls") else 0)
        if n > WIDE_FUNCTION_PARAMETERS:
            out.append((n, f"{where}:{node.lineno} {node.name}"))
    return out


def test_the_wide_function_count_sees_parameters_and_skips_kernels():
    # guards the counter: 8 parameters are not wide, 9 are; self, *args, **kwargs, the
    # compiled kernels and a nested function as the brief counts them
    def sig(n: int, first: str = "") -> str:
        return ", ".join([first] * bool(first) + [f"a{i}" for i in range(n)])

    src = (f"def f({sig(8)}):\n    pass\n"
           f"def g({sig(9)}, *args, **kw):\n    pass\n"
           f"def g2({sig(8)}, *args, **kw):\n    pass\n"
           f"class C:\n    def m({sig(8, 'self')}):\n        pass\n"
           f"    def w({sig(9, 'self')}):\n        def inner({sig(10)}):\n            pass\n"
           f"@njit(cache=True)\ndef k({sig(20)}):\n    pass\n"
           f"@_jit.njit\ndef k2({sig(20)}):\n    pass\n"
           f"@K.njit_inline\ndef k3({sig(20)}):\n    pass\n"
           f"@jit(nopython=True)\ndef k4({sig(20)}):\n    pass\n")
    assert sorted(_wide_functions_in(src, "a")) == [(9, "a:10 w"), (9, "a:3 g"),
                                                    (10, "a:11 inner")]


def _assert_ratchet(found: list[tuple[int, str]], what: str, most: int, knob: str,
                    fix: str) -> None:
    """``found`` ((measure, "where name") rows) holds at most ``most`` entries; the listing
    is printed either way."""
    found = sorted(found, reverse=True)
    listing = "\n  ".join(f"{n} {what}: {where}" for n, where in found)
    print(f"{len(found)} functions of src/dualarc over the {what} limit (at most {most}):"
          f"\n  {listing}")
    assert len(found) <= most, (
        f"{len(found)} functions of src/dualarc are over the {what} limit, more than the "
        f"{most} of {knob} (tests/test_layering.py): {fix}:\n  " + listing)


def test_wide_functions_only_get_fewer():
    found = []
    for p in MODULES.values():
        found += _wide_functions_in(p.read_text(encoding="utf-8"), str(p.relative_to(ROOT)))
    _assert_ratchet(found, "parameters", MAX_WIDE_FUNCTIONS, "MAX_WIDE_FUNCTIONS",
                    "group the new ones' parameters into an object that carries them (a "
                    f"config dataclass, a model); the limit is {WIDE_FUNCTION_PARAMETERS} "
                    "parameters, compiled kernels not counted")


def test_the_long_function_count_sees_the_length_of_a_function():
    # guards the counter: 60 lines is not long, 61 is; a method and a nested function count
    def source(lines: int, indent: str = "") -> str:
        body = "".join(f"{indent}    x = {i}\n" for i in range(lines - 1))
        return f"{indent}def f():\n{body}"

    assert _long_functions_in(source(60), "a") == []
    assert _long_functions_in(source(61), "a") == [(61, "a:1 f")]
    nested = "class C:\n" + source(61, "    ") + "    def g(self):\n" + source(70, "        ")
    assert sorted(n for n, _ in _long_functions_in(nested, "b")) == [61, 70, 71]


def test_long_functions_only_get_fewer():
    _assert_ratchet(_long_functions(), "lines", MAX_LONG_FUNCTIONS, "MAX_LONG_FUNCTIONS",
                    "split the new ones into well-named smaller functions; the limit is "
                    f"{LONG_FUNCTION_LINES} lines")
