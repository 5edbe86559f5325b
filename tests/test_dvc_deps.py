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


# papermill options that pass parameter values (a YAML string, a raw string, a file, base64)
_VALUE_OPTIONS = {"-y", "--parameters_yaml", "-r", "--parameters_raw", "-f", "--parameters_file", "-b",
                  "--parameters_base64"}


def _keys(node) -> set[str]:
    if not isinstance(node, dict):
        return set()
    return set(node).union(*(_keys(v) for v in node.values()))


def test_stage_cmds_pass_only_the_params_file_and_paths():
    """A notebook reads every value from params.yaml itself: a papermill stage passes
    ``-p params_file params.yaml`` and paths (a name ending in _file, _dir or _root, or a value with
    a "/"), never a params.yaml value (``${...}``), so a notebook's values cannot drift from the file."""
    import shlex

    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    keys = _keys(yaml.safe_load((REPO / "params.yaml").read_text()))
    notebook_stages = 0
    for name, st in stages.items():
        words = shlex.split(st["cmd"])
        if words[0] != "papermill":
            continue
        notebook_stages += 1
        assert "${" not in st["cmd"], f"stage {name}: its cmd passes a params.yaml value; the notebook reads it"
        passed, i = {}, 0
        while i < len(words):
            assert words[i] not in _VALUE_OPTIONS, f"stage {name} passes values with {words[i]}"
            if words[i] in ("-p", "--parameters"):
                passed[words[i + 1]] = words[i + 2]
                i += 3
            else:
                i += 1
        assert passed.get("params_file") == "params.yaml", f"stage {name} must pass -p params_file params.yaml"
        for k, v in passed.items():
            if k == "params_file":
                continue
            assert k not in keys, f"stage {name} passes -p {k}, a params.yaml value"
            assert k.endswith(("_file", "_dir", "_root")) or "/" in v, f"stage {name} passes -p {k} {v}: not a path"
    assert notebook_stages >= 9
