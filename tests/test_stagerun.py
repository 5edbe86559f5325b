"""The stage recorder: wall time and peak memory of a command's process tree, written on success only."""
import json
import os
import sys

import pytest

from dyngrasp.infra import stagerun


def test_a_stage_record_has_its_time_memory_and_date(tmp_path):
    # a child that holds ~80 MB in a grandchild: the tree's memory counts the grandchild
    code = ("import subprocess, sys; subprocess.run([sys.executable, '-c', "
            "'import time; a = bytes(80_000_000) + bytes([1]); time.sleep(1.5)'], check=True)")  # pages written
    rc = stagerun.run_stage("demo", [sys.executable, "-c", code], tmp_path)
    assert rc == 0
    r = json.loads((tmp_path / "demo.json").read_text())
    assert r["stage"] == "demo" and r["wall_s"] >= 1.5 and r["cpu"]
    assert r["peak_rss_bytes"] >= 80_000_000  # sampled while the grandchild held it
    assert r["largest_process_rss_bytes"] >= 80_000_000
    assert r["computed_at"].endswith("+00:00")


def test_a_failing_stage_writes_nothing_and_passes_its_status_on(tmp_path):
    assert stagerun.run_stage("bad", [sys.executable, "-c", "raise SystemExit(3)"], tmp_path) == 3
    assert not (tmp_path / "bad.json").exists()
    with pytest.raises(ValueError, match="plain file name"):
        stagerun.run_stage("../x", ["true"], tmp_path)
    with pytest.raises(ValueError, match="no command"):
        stagerun.run_stage("x", [], tmp_path)


def test_the_command_line_needs_a_command(tmp_path, capsys):
    with pytest.raises(SystemExit):
        stagerun.main(["demo"])
    assert "--" in capsys.readouterr().err
    assert stagerun.main(["demo", "--out-dir", str(tmp_path), "--", sys.executable, "-c", "pass"]) == 0
    assert (tmp_path / "demo.json").is_file()


def test_tree_memory_includes_this_process():
    assert stagerun.tree_rss_bytes(os.getpid()) > 10_000_000  # this interpreter with pytest loaded
    assert stagerun.tree_rss_bytes(2 ** 22 + 12345) == 0  # no such process
