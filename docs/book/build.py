"""Build the dyngrasp book: RESULTS.md as the front page, the executed reports in the paper's order.

``python docs/book/build.py [--out DIR]`` (``make docs``) copies RESULTS.md and reports/*.ipynb into
a staging folder beside this file's configuration and runs Sphinx (myst-nb, the book theme) on it;
the HTML lands in ``docs/_build/html`` (open ``docs/_build/html/index.html``). Nothing is executed:
the book shows the outputs of the last ``dvc repro``.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

# (report, the paper's section it belongs to), in the paper's order
CHAPTERS = (
    ("00_world", "3.1 Definitions: the hand, the gestures, the objects, the camera"),
    ("00b_hand", "3.1-3.2 The hand, the arm and the episode, measured"),
    ("02_train_gsnn", "3.3.1 Gesture selection neural network"),
    ("01_generate_data", "3.3.2 Grasp action dataset"),
    ("03_train_dgqnn", "3.3.3 Dynamic grasp quality neural network"),
    ("04_evaluate", "4.1 Simulation results"),
    ("07_hardware", "4.2 Real robot experiments (the MuJoCo twin)"),
    ("05_q1_comparison", "4.3 Evaluation metric: Q1 against static grasps"),
    ("06_figures", "The paper's figures and Table 3"),
)


def stage(src: Path, repo: Path = REPO) -> Path:
    """Lay out the book's sources in ``src``: the configuration, the front page, the reports."""
    if src.exists():
        shutil.rmtree(src)
    (src / "reports").mkdir(parents=True)
    shutil.copy(HERE / "conf.py", src / "conf.py")
    results = (repo / "RESULTS.md").read_text()
    missing = [name for name, _ in CHAPTERS if not (repo / "reports" / f"{name}.ipynb").is_file()]
    if missing:
        raise FileNotFoundError(f"reports/ lacks {', '.join(missing)}: run dvc repro first")
    for name, _ in CHAPTERS:
        shutil.copy(repo / "reports" / f"{name}.ipynb", src / "reports" / f"{name}.ipynb")
    toc = ["", "```{toctree}", ":maxdepth: 1", ":caption: The pipeline, in the paper's order", ""]
    toc += [f"{title} <reports/{name}>" for name, title in CHAPTERS]
    toc += ["```", ""]
    (src / "index.md").write_text(results + "\n".join(toc))
    return src


def build(out: Path, repo: Path = REPO) -> Path:
    from sphinx.cmd.build import build_main
    src = stage(out.parent / "book-src", repo)
    rc = build_main(["-b", "html", "-q", str(src), str(out)])
    if rc != 0:
        raise RuntimeError(f"sphinx-build failed with status {rc}")
    return out / "index.html"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(REPO / "docs" / "_build" / "html"), help="the HTML folder")
    args = ap.parse_args(argv)
    index = build(Path(args.out))
    print(f"the book: {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
