"""The library's layers and its import graph (every import followed, those inside functions too).

A module imports only from its own layer or from those below it (:data:`LAYERS`, bottom first); the
graph has no cycles; no module imports another module's ``_private`` name. ``tests/test_layers.py``
checks all three, and that each ``dvc.yaml`` stage lists, as ``deps``, the layer folders that its
notebook or script reaches. ``python -m dyngrasp.infra.layers`` prints the graph by layer and the
folders each stage needs.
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


def layer_folder(module: str) -> str:
    """The dvc dependency folder of a module's top-level layer package (``dyngrasp/sim``), or its file."""
    top = module.removeprefix("dyngrasp.").split(".")[0]
    return f"dyngrasp/{top}" if (PACKAGE_DIR / top).is_dir() else f"dyngrasp/{top}.py"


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


def stage_folders(entry_points: list[Path], root: Path = PACKAGE_DIR) -> set[str]:
    """The layer folders (``dyngrasp/sim`` ...) that running ``entry_points`` (notebooks, scripts) may import."""
    modules, edges = graph(root)
    starts = []
    for p in entry_points:
        starts += [e.target for e in imports_of(str(p), code_of(p), modules)]
        if p.suffix == ".py" and p.resolve().is_relative_to(root):
            starts.append(".".join(p.resolve().relative_to(root.parent).with_suffix("").parts))
    return {layer_folder(m) for m in closure(starts, edges)}


def stage_entry_points(stage: dict) -> list[Path]:
    """The notebooks and scripts a ``dvc.yaml`` stage runs: its deps outside the library that its
    command names (an executed report that a stage reads is data, not code it runs)."""
    words = set(str(stage.get("cmd", "")).split())
    return [REPO_ROOT / d for d in stage.get("deps", [])
            if d.endswith((".ipynb", ".py")) and not d.startswith("dyngrasp/") and d in words]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dyngrasp.infra.layers", description=__doc__.split("\n")[0])
    ap.add_argument("--stage-deps", action="store_true", help="the layer folders each dvc.yaml stage needs")
    args = ap.parse_args(argv)
    modules, edges = graph()
    if args.stage_deps:
        import yaml

        stages = yaml.safe_load((REPO_ROOT / "dvc.yaml").read_text())["stages"]
        for name, st in stages.items():
            entry = stage_entry_points(st)
            print(f"{name}: {sorted(stage_folders(entry))}")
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
