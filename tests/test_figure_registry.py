"""The figure registry: one table of figure kinds that scenarios validate against without matplotlib."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

from pipesim.errors import ConfigError
from pipesim.study.figure_registry import FIGURE_KINDS, FIGURES, figure_function, paper_reference


def test_loading_scenarios_does_not_import_matplotlib():
    code = ("import sys; from pipesim.study.scenarios import load_scenario; "
            "[load_scenario(n) for n in ('matlab_study', 'adams_study', 'fluid_vs_empty')]; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("name", FIGURE_KINDS)
def test_every_kind_names_a_drawing_function(name):
    fn = figure_function(name)
    assert list(inspect.signature(fn).parameters) == ["scenario", "results", "out_dir"]
    assert FIGURES[name].description


def test_every_drawing_function_is_registered():
    """No figure function of a drawing module is left out of the registry."""
    import importlib

    modules = {FIGURES[k].function.partition(":")[0] for k in FIGURE_KINDS} | {"pipesim.study.figures"}
    for name in modules:
        mod = importlib.import_module(name)
        drawn = {n for n, f in vars(mod).items() if n.startswith("fig_") and callable(f)
                 and getattr(f, "__module__", "") == name}
        registered = {FIGURES[k].function.partition(":")[2] for k in FIGURE_KINDS
                      if FIGURES[k].function.partition(":")[0] == name}
        assert drawn == registered, name


def test_unknown_kind_is_refused_by_name():
    with pytest.raises(ConfigError, match="figure kind must be one of helix, .* got 'pie'"):
        figure_function("pie")


def test_paper_reference_shows_the_figures_the_scenario_reproduces():
    assert paper_reference("states", ["3", "7", "8"]) == "paper Figs. 7-8"
    assert paper_reference("states", ["19", "20"]) == "paper Fig. 19"
    assert paper_reference("helix", ["3", "15"]) == "paper Figs. 3, 15"
    assert paper_reference("inputs", ["19", "20"]) == ""
    assert paper_reference("fl_error_split", ["19", "20"]) == ""
