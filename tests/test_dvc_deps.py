"""Each stage lists the library modules it runs; check the list is complete (by imports)."""
import ast
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK_MODULES = {"00_world.ipynb", "01_generate_data.ipynb"}


def _resolve(path: str) -> Path | None:
    """The file of a dotted dyngrasp module (a package: its ``__init__.py``), or None."""
    f = REPO / (path.replace(".", "/") + ".py")
    if f.exists():
        return f
    f = REPO / path.replace(".", "/") / "__init__.py"
    return f if f.exists() else None


def _imports(module: Path, seen: set[str]) -> set[str]:
    """dyngrasp modules imported at module level by ``module``, transitively, as dep names:
    ``name`` for ``dyngrasp/name.py``, ``hardware/`` for anything in the ``dyngrasp/hardware`` package.

    Imports inside functions are not followed: they run only when that function is called
    (``config.train_config`` imports the training module, the world stage never calls it).
    """
    tree = ast.parse(module.read_text())
    try:
        pkg = module.resolve().relative_to(REPO).parent.as_posix().replace("/", ".")
    except ValueError:
        pkg = "dyngrasp"
    if not pkg.startswith("dyngrasp"):
        pkg = "dyngrasp"
    for node in tree.body:
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(pkg.split(".")[:len(pkg.split(".")) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            elif node.module and node.module.startswith("dyngrasp"):
                mod = node.module
            else:
                continue
            targets = [f"{mod}.{a.name}" for a in node.names if _resolve(f"{mod}.{a.name}")] or [mod]
        for t in targets:
            f = _resolve(t)
            if f is None or t == "dyngrasp":
                continue
            if t not in seen:
                seen.add(t)
                _imports(f, seen)
    return seen


def _dep_names(modules: set[str]) -> set[str]:
    out = set()
    for t in modules:
        parts = t.split(".")
        out.add(f"{parts[1]}/" if (REPO / "dyngrasp" / parts[1]).is_dir() else parts[1])
    return out


def _notebook_imports(nb: Path) -> set[str]:
    import nbformat

    src = "\n".join(c.source for c in nbformat.read(nb, as_version=4).cells if c.cell_type == "code")
    tmp = REPO / ".cache" / f"_{nb.stem}.py"
    tmp.parent.mkdir(exist_ok=True)
    tmp.write_text(src)
    try:
        return _imports(tmp, set())
    finally:
        tmp.unlink()


def test_stage_deps_cover_imported_modules():
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    for name, st in stages.items():
        nbs = [d for d in st["deps"] if d.startswith("notebooks/")]
        scripts = [d for d in st["deps"] if d.startswith("benchmarks/") and d.endswith(".py")]
        assert len(nbs) + len(scripts) == 1, f"stage {name} needs one notebook or one script as its entry point"
        used = _dep_names(_notebook_imports(REPO / nbs[0]) if nbs else _imports(REPO / scripts[0], set()))
        listed = {Path(d).stem + ("/" if (REPO / d).is_dir() else "") for d in st["deps"] if d.startswith("dyngrasp/")}
        if "dyngrasp" in st["deps"]:
            continue  # the whole package
        missing = used - listed
        assert not missing, f"stage {name} runs dyngrasp modules not in its deps: {sorted(missing)}"
