"""The library's layers and its import graph (every import followed, those inside functions too).

A module imports only from its own layer or from those below it (:data:`LAYERS`, bottom first); the
graph has no cycles; no module imports another module's ``_private`` name. ``tests/test_layers.py``
checks all three, and that each ``dvc.yaml`` stage lists, as ``deps``, exactly the library files
that its notebook, script or ``python -m`` command reaches (:func:`stage_files`), so that a change
re-runs the stages that run the changed code and no others. ``python -m dyngrasp.infra.layers``
prints the graph by layer; ``--stage-deps`` the files each stage needs; ``--write-stage-deps``
writes them into ``dvc.yaml``.
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from dyngrasp.infra.paths import PACKAGE_DIR, REPO_ROOT

# bottom first; a module may import its own layer and those before it. studies and hardware share a rank.
LAYERS: tuple[tuple[str, int], ...] = (
    ("infra", 0), ("sim", 1), ("sim.episode", 2), ("learn", 3), ("plan", 4), ("datasets", 5), ("evaluate", 6),
    ("studies", 7), ("hardware", 7), ("report", 8), ("config", 9), ("review", 10), ("__main__", 11),
)


def layer_of(module: str) -> str:
    """The layer of a dotted module name (``dyngrasp.sim.episode.cpu`` -> ``sim.episode``)."""
    rest = module.removeprefix("dyngrasp.")
    best = ""
    for name, _ in LAYERS:
        if (rest == name or rest.startswith(name + ".")) and len(name) > len(best):
            best = name
    if not best:
        raise ValueError(f"{module} belongs to no layer of {[n for n, _ in LAYERS]}")
    return best


def rank(module: str) -> int:
    return dict(LAYERS)[layer_of(module)]


# files of the package that a module reads (not imports): a stage that runs the module depends on them
PACKAGE_DATA: dict[str, tuple[str, ...]] = {"dyngrasp.report.published": ("dyngrasp/report/published.yaml",)}


def module_files(root: Path = PACKAGE_DIR) -> dict[str, Path]:
    """Every module of the package: dotted name -> file (a package by its ``__init__.py``)."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = p.relative_to(root.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


@dataclass(frozen=True)
class Import:
    """One import of a dyngrasp module: where it stands and what it takes."""

    source: str  # importing module (or file)
    target: str  # imported dyngrasp module
    line: int
    lazy: bool  # inside a function or class body
    names: tuple[str, ...] = field(default=())  # names taken from the module (``from m import a, b``)


def _package_of(name: str, file: Path) -> str:
    return name if file.name == "__init__.py" else name.rpartition(".")[0]


def imports_of(source: str, text: str, modules: dict[str, Path], package: str = "dyngrasp") -> list[Import]:
    """The dyngrasp imports in ``text`` (a module or a notebook's code), module-level and lazy ones."""
    tree = ast.parse(text)
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in modules:
                    out.append(Import(source, a.name, node.lineno, id(node) not in top))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not (mod == "dyngrasp" or mod.startswith("dyngrasp.")):
                continue
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in modules]
            rest = tuple(a.name for a in node.names if f"{mod}.{a.name}" not in modules)
            lazy = id(node) not in top
            out += [Import(source, s, node.lineno, lazy) for s in subs]
            if rest and mod in modules:
                out.append(Import(source, mod, node.lineno, lazy, rest))
    return out


def graph(root: Path = PACKAGE_DIR) -> tuple[dict[str, Path], list[Import]]:
    """All modules and every import between them."""
    modules = module_files(root)
    edges = []
    for name, f in modules.items():
        edges += imports_of(name, f.read_text(), modules, _package_of(name, f))
    return modules, [e for e in edges if e.target != "dyngrasp"]


def cycles(edges: list[Import]) -> list[list[str]]:
    """The import cycles (strongly connected components of more than one module)."""
    adj: dict[str, set[str]] = {}
    for e in edges:
        if e.source != e.target:
            adj.setdefault(e.source, set()).add(e.target)
            adj.setdefault(e.target, set())
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):  # Tarjan, iterative enough for a few hundred modules
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(adj[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(adj):
        if v not in index:
            visit(v)
    return out


def upward(edges: list[Import]) -> list[Import]:
    """Imports of a layer above the importer's own."""
    return [e for e in edges if rank(e.target) > rank(e.source)]


def private_imports(edges: list[Import]) -> list[Import]:
    """``from other_module import _name``: a private name taken across modules."""
    return [e for e in edges if e.source != e.target and any(n.startswith("_") for n in e.names)]


def closure(starts: list[str], edges: list[Import]) -> set[str]:
    """Every module reached from ``starts`` by any import (a package's ``__init__`` included)."""
    adj: dict[str, set[str]] = {}
    for e in edges:
        adj.setdefault(e.source, set()).add(e.target)
    seen, todo = set(), list(starts)
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        parts = m.split(".")
        todo += [".".join(parts[:k]) for k in range(2, len(parts))]  # importing a.b.c runs a.b's __init__
        todo += sorted(adj.get(m, ()))
    return seen - {"dyngrasp"}


def source_hash(modules: list[str], root: Path = PACKAGE_DIR) -> str:
    """A digest of the source of ``modules`` and of every module they import (their closure): the code
    part of a result cache's key, so that a code change recomputes."""
    files, edges = graph(root)
    h = hashlib.sha256()
    for m in sorted(closure(list(modules), edges)):
        h.update(m.encode() + b"\0" + files[m].read_bytes() + b"\0")
    return h.hexdigest()[:16]


def code_of(path: Path) -> str:
    """The Python source of a module, a script or a notebook's code cells."""
    if path.suffix == ".ipynb":
        nb = json.loads(path.read_text())
        return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code")
    return path.read_text()


def command_modules(cmd: str) -> list[str]:
    """The library modules a stage command runs as ``python -m dyngrasp...``."""
    w = str(cmd).split()
    return [b for a, b in zip(w, w[1:]) if a == "-m" and (b == "dyngrasp" or b.startswith("dyngrasp."))]


def stage_files(entry_points: list[Path], cmd: str = "", root: Path = PACKAGE_DIR) -> list[str]:
    """The library files (repository paths, sorted) that running ``entry_points`` (notebooks, scripts)
    and the ``python -m`` modules of ``cmd`` may execute or read: every module in the closure of their
    imports, the package's ``__init__.py`` and the modules' :data:`PACKAGE_DATA`."""
    modules, edges = graph(root)
    starts = command_modules(cmd)
    for p in entry_points:
        starts += [e.target for e in imports_of(str(p), code_of(p), modules)]
        if p.suffix == ".py" and p.resolve().is_relative_to(root):
            starts.append(".".join(p.resolve().relative_to(root.parent).with_suffix("").parts))
    reached = closure(starts, edges)
    files = {modules["dyngrasp"].relative_to(root.parent).as_posix()}  # importing any module runs it
    files |= {modules[m].relative_to(root.parent).as_posix() for m in reached}
    files |= {f for m in reached for f in PACKAGE_DATA.get(m, ())}
    return sorted(files)


def stage_deps(dvc_yaml: Path = REPO_ROOT / "dvc.yaml") -> dict[str, list[str]]:
    """Each ``dvc.yaml`` stage's :func:`stage_files`."""
    import yaml

    stages = yaml.safe_load(Path(dvc_yaml).read_text())["stages"]
    return {name: stage_files(stage_entry_points(st), st.get("cmd", "")) for name, st in stages.items()}


def write_stage_deps(dvc_yaml: Path = REPO_ROOT / "dvc.yaml") -> list[str]:
    """Rewrite the library entries (``- dyngrasp/...``) of each stage's ``deps`` in ``dvc_yaml`` as its
    :func:`stage_deps`, in place of the first of them (the other lines, comments included, stay).
    Returns the names of the stages whose entries changed.

    Raises:
        ValueError: a stage lists no library file to replace.
    """
    path = Path(dvc_yaml)
    want = stage_deps(path)
    out: list[str] = []
    had: dict[str, list[str]] = {}
    stage, in_deps = None, False
    for line in path.read_text().splitlines(keepends=True):
        body = line.rstrip("\n")
        indent = len(body) - len(body.lstrip(" "))
        if indent == 2 and body.rstrip().endswith(":"):  # a stage's name under ``stages:``
            stage, in_deps = body.strip()[:-1], False
        elif indent == 4 and body.strip():  # one of the stage's keys
            in_deps = body.strip().startswith("deps:")
        if stage in want and in_deps and body.strip().startswith("- dyngrasp/"):
            if stage not in had:  # the first library entry: the whole list goes here
                out += [f"      - {f}\n" for f in want[stage]]
            had.setdefault(stage, []).append(body.strip()[2:].strip())
            continue
        out.append(line)
    missing = sorted(set(want) - set(had))
    if missing:
        raise ValueError(f"{path}: stages {', '.join(missing)} list no library file (- dyngrasp/...) in their deps")
    path.write_text("".join(out))
    return [name for name in want if sorted(had[name]) != want[name]]


def stage_entry_points(stage: dict) -> list[Path]:
    """The notebooks and scripts a ``dvc.yaml`` stage runs: its deps outside the library that its
    command names (an executed report that a stage reads is data, not code it runs)."""
    words = set(str(stage.get("cmd", "")).split())
    return [REPO_ROOT / d for d in stage.get("deps", [])
            if d.endswith((".ipynb", ".py")) and not d.startswith("dyngrasp/") and d in words]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dyngrasp.infra.layers", description=__doc__.split("\n")[0])
    ap.add_argument("--stage-deps", action="store_true", help="the library files each dvc.yaml stage needs")
    ap.add_argument("--write-stage-deps", action="store_true", help="write them into dvc.yaml's deps")
    args = ap.parse_args(argv)
    modules, edges = graph()
    if args.write_stage_deps:
        changed = write_stage_deps()
        print(f"dvc.yaml: library deps rewritten for {', '.join(changed) or 'no stage (all were right)'}")
        return 0
    if args.stage_deps:
        for name, files in stage_deps().items():
            print(f"{name}: {len(files)} files\n  " + "\n  ".join(files))
        return 0
    by_layer: dict[str, list[str]] = {}
    for m in modules:
        if m != "dyngrasp":
            by_layer.setdefault(layer_of(m), []).append(m.removeprefix("dyngrasp."))
    for name, r in LAYERS:
        deps = sorted({layer_of(e.target) for e in edges if layer_of(e.source) == name} - {name})
        print(f"{r:2d} {name:12s} {len(by_layer.get(name, [])):2d} modules; imports {', '.join(deps) or '-'}")
    print(f"{len(edges)} imports, {len(cycles(edges))} cycles, {len(upward(edges))} upward, "
          f"{len(private_imports(edges))} private")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
