"""The book (docs/book, `make docs`): RESULTS.md as the front page, every executed report a chapter in
the paper's order, with its figures inline."""
import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
pytest.importorskip("myst_nb", reason="the docs extra (environment-docs.lock, installed by make test / make docs)")


def _builder():
    spec = importlib.util.spec_from_file_location("book_build", REPO / "docs" / "book" / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_book_builds_with_results_first_and_the_reports_in_the_papers_order(tmp_path):
    book = _builder()
    index = book.build(tmp_path / "html")
    html = index.read_text()
    assert "Results: the paper" in re.search(r"<title>([^<]*)", html).group(1)
    assert "Grasp success, unseen objects" in html  # RESULTS.md's table, not only its title
    links = re.findall(r'href="reports/([0-9a-z_]+)\.html"', html)
    order = list(dict.fromkeys(links))
    assert order == [name for name, _ in book.CHAPTERS]
    for name, _ in book.CHAPTERS:
        page = (tmp_path / "html" / "reports" / f"{name}.html").read_text()
        assert "<img" in page, f"{name}: no figure inline"


def test_the_book_names_a_missing_report(tmp_path):
    book = _builder()
    repo = tmp_path / "repo"
    (repo / "reports").mkdir(parents=True)
    (repo / "RESULTS.md").write_text("# Results\n")
    with pytest.raises(FileNotFoundError, match="run dvc repro first"):
        book.stage(tmp_path / "src", repo)
