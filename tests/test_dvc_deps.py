"""Each stage lists the library modules it runs; check the list is complete (by imports)."""
import ast
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK_MODULES = {"00_world.ipynb", "01_generate_data.ipynb"}


def _imports(module: Path, seen: set[str]) -> set[str]:
    """dyngrasp modules imported at module level by ``module``, transitively.

    Imports inside functions are not followed: they run only when that function is called
    (``config.train_config`` imports the training module, the world stage never calls it).
    """
    tree = ast.parse(module.read_text())
    for node in tree.body:
        names = []
        if isinstance(node, ast.ImportFrom):
            if node.level == 1 and node.module:
                names = [node.module.split(".")[0]]
            elif node.level == 1:
                names = [a.name for a in node.names]
            elif node.module and node.module.startswith("dyngrasp"):
                parts = node.module.split(".")
                names = [parts[1]] if len(parts) > 1 else [a.name for a in node.names]
        for n in names:
            f = REPO / "dyngrasp" / f"{n}.py"
            if f.exists() and n not in seen:
                seen.add(n)
                _imports(f, seen)
    return seen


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
        used = _notebook_imports(REPO / nbs[0]) if nbs else _imports(REPO / scripts[0], set())
        listed = {Path(d).stem for d in st["deps"] if d.startswith("dyngrasp/")}
        if "dyngrasp" in st["deps"]:
            continue  # the whole package
        missing = used - listed
        assert not missing, f"stage {name} runs dyngrasp modules not in its deps: {sorted(missing)}"
