# Sphinx configuration of the dyngrasp book (`make docs`; docs/book/build.py assembles the sources):
# RESULTS.md as the front page, then the executed notebooks of reports/ in the paper's section order,
# rendered as they are (never re-executed), with their figures inline.
project = "dyngrasp"
author = "the dyngrasp authors"
copyright = "2026, the dyngrasp authors"
extensions = ["myst_nb"]
nb_execution_mode = "off"  # the reports are the executed notebooks of the last `dvc repro`
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
html_theme = "sphinx_book_theme"
html_title = "dyngrasp: dynamic contact grasping, reproduced"
html_theme_options = {"show_toc_level": 2, "home_page_in_toc": True}
exclude_patterns = ["_build"]
suppress_warnings = ["myst.header", "mystnb.unknown_mime_type"]
