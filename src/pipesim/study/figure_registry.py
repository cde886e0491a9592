"""The one registry of figure kinds: name -> drawing function, description, paper figures.

A scenario lists figure kinds in ``outputs.figures``; :mod:`pipesim.study.scenarios` validates
them against :data:`FIGURES` when it loads a file. This module imports nothing heavy: each kind
names its drawing function by import path (``module:function``, a
:class:`~pipesim.study.kinds.Kind`), and :func:`figure_function` imports it (and with it matplotlib) only when a figure is drawn.

Every drawing function has the signature ``fn(scenario, results, out_dir) -> Path | None``
(see :mod:`pipesim.study.figures`); ``results`` holds the scenario's runs by id and its sweeps'
summaries as ``"sweep:ID"``. Adding a figure: write the function there and add one
:class:`FigureKind` line below.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable

from pipesim.study.kinds import Kind, kind_function

__all__ = ["FigureKind", "FIGURES", "FIGURE_KINDS", "figure_function", "paper_reference"]


@dataclass(frozen=True)
class FigureKind(Kind):
    """One figure kind.

    Attributes
    ----------
    name : str
        The name a scenario lists in ``outputs.figures`` (also the file stem's suffix).
    function : str
        Import path ``"package.module:function"`` of the drawing function.
    description : str
        What the figure shows, in one line.
    paper_figures : tuple of str
        Numbers of the paper's figures it corresponds to (a scenario shows those of them it
        reproduces, see :func:`paper_reference`); empty for figures of our own.
    """

    paper_figures: tuple[str, ...] = ()


_F = "pipesim.study.figures"

#: Every figure kind, in the order they are documented.
FIGURES: dict[str, FigureKind] = {k.name: k for k in (
    FigureKind("helix", f"{_F}:fig_helix", "wheel path on the pipe wall (3-D) and on the unrolled wall", ("3", "15")),
    FigureKind("axial_velocity", f"{_F}:fig_axial_velocity", "axial velocity z' of SMC runs against the reference",
               ("4",)),
    FigureKind("joint_space", f"{_F}:fig_joint_space", "the four joint-space states of SMC runs", ("5",)),
    FigureKind("inverse_dynamics", f"{_F}:fig_inverse_dynamics",
               "inverse-dynamics inputs along the reference, paper and corrected models", ("6",)),
    FigureKind("states", f"{_F}:fig_states", "phi and alpha against the reference", ("7", "8", "19")),
    FigureKind("inputs", f"{_F}:fig_inputs", "the inputs T_m and T_s", ("9", "10")),
    FigureKind("errors", f"{_F}:fig_errors", "tracking errors |phi - phi_d|, |alpha - alpha_d| (log scale)",
               ("11", "12", "20")),
    FigureKind("wheel_path_error", f"{_F}:fig_wheel_path_error",
               "distance of the wheel from the reference wheel on the unrolled wall", ("15",)),
    FigureKind("mujoco_vs_analytic", f"{_F}:fig_mujoco_vs_analytic",
               "MuJoCo against the analytic models: open-loop replay and closed loop on each plant"),
    FigureKind("fl_error_split", f"{_F}:fig_fl_error_split",
               "FL's RMS errors with and without drag, paper and corrected internal models, against SMC"),
    FigureKind("fluid_input", f"{_F}:fig_fluid_input", "phi and T_m with and without flow, SMC", ("16",)),
    FigureKind("doa", f"{_F}:fig_doa",
               "domains of attraction: outcome of each initial phi / alpha offset, per controller and plant",
               ("13", "14")),
    FigureKind("bypass_wall", "pipesim.study.bypass_figures:fig_bypass_wall",
               "unrolled wall: deposits, stator lines, planned and recorded rotor-wheel paths, fixed against planned"),
    FigureKind("bypass_forces", "pipesim.study.bypass_figures:fig_bypass_forces",
               "normal force of each wheel against time, fixed pitch against planned pitch"),
    FigureKind("bypass_3d", "pipesim.study.bypass_figures:fig_bypass_3d",
               "3-D view of the pipe wall, the deposits and the recorded rotor-wheel paths"),
)}

#: The names a scenario may list in ``outputs.figures``.
FIGURE_KINDS: tuple[str, ...] = tuple(FIGURES)


def figure_function(name: str) -> Callable:
    """The drawing function of figure kind ``name`` (imports its module on first use)."""
    return kind_function(FIGURES, name, "figure kind")


def paper_reference(name: str, scenario_figures: Iterable[str]) -> str:
    """``"paper Figs. 7-8"``: the paper figures of kind ``name`` that the scenario reproduces ('' if none).

    ``scenario_figures`` are the scenario's ``paper_figures``; consecutive numbers are joined by a dash.
    """
    have = set(scenario_figures)
    nums = [f for f in FIGURES[name].paper_figures if f in have]
    if not nums:
        return ""
    if len(nums) == 2 and nums[0].isdigit() and nums[1].isdigit() and int(nums[1]) == int(nums[0]) + 1:
        return f"paper Figs. {nums[0]}-{nums[1]}"
    return f"paper Fig{'s' if len(nums) > 1 else ''}. {', '.join(nums)}"
