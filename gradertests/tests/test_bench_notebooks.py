"""The timing entry point runs and prints its lines (no test asserts a time)."""

from __future__ import annotations

import re

import pytest

import gradertests.bench.notebooks as bench


def test_import_timing_measures_both_imports():
    timing = bench.import_timing(repetitions=1)
    assert timing.repetitions == 1
    assert timing.numpy > 0 and timing.numpy_and_graspkit > 0
    assert timing.overhead == timing.numpy_and_graspkit - timing.numpy
    with pytest.raises(ValueError, match="repetitions"):
        bench.import_timing(repetitions=0)


def test_main_prints_one_line_per_notebook_and_one_for_the_import(monkeypatch, capsys):
    monkeypatch.setattr(bench, "time_notebooks", lambda assignments: {"01_x": 1.5, "02_y": 2.25})
    monkeypatch.setattr(
        bench, "import_timing", lambda repetitions: bench.ImportTiming(0.1, 0.15, 1)
    )
    bench.main([])
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == ["notebook 01_x: 1.50 s", "notebook 02_y: 2.25 s"]
    assert re.fullmatch(r"import graspkit: \+0\.050 s over numpy", lines[2])
