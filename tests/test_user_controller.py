"""A user's own controller class, named FILE.py:Class or module:Class, run like a built-in one."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from pipesim.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pd_gravity.py"


def _run(capsys, *args):
    status = main(["run", *args])
    out = capsys.readouterr()
    return status, out.out, out.err


def _manifest(path):
    return json.loads((Path(path) / "manifest.json").read_text())


def test_example_from_a_file_on_the_analytic_plant_and_its_gains(tmp_path, capsys):
    runs = {}
    for kp, kd in ((2500, 100), (10000, 200)):
        out = tmp_path / f"kp{kp}"
        status, stdout, stderr = _run(capsys, "--controller", f"{EXAMPLE}:PD", "--controller-option", f"kp={kp}",
                                      "--controller-option", f"kd={kd}", "--t-end", "1", "--out", str(out))
        assert status == 0, stderr
        assert stdout.startswith(f"{EXAMPLE}:PD[corrected] on analytic/corrected")
        runs[kp] = _manifest(out)
    lo, hi = runs[2500], runs[10000]
    assert lo["run"]["controller_options"] == {"kp": 2500.0, "kd": 100.0}
    assert hi["controller"]["own"] == {"controller": "pd_gravity", "kp": [10000.0] * 2, "kd": [200.0] * 2}
    assert hi["controller"]["source"]["sha256"] and hi["controller"]["receives"] == ["model"]
    assert lo["run_key"] != hi["run_key"]
    # without acceleration feedforward the PD's error is mostly phi_d'' / kp (the ramp's lag,
    # (kd / kp) phi_d', is smaller on Eq. 50): four times kp gives about a quarter of the error
    from pipesim.results import load_result

    rms = {}
    for kp in (2500, 10000):
        r = load_result(tmp_path / f"kp{kp}")
        rms[kp] = float(((r.x[:, 0] - r.ref[:, 0]) ** 2).mean() ** 0.5)
    assert 0.2 < rms[10000] / rms[2500] < 0.35


def test_example_on_the_mujoco_plant(tmp_path, capsys):
    out = tmp_path / "mj"
    status, stdout, stderr = _run(capsys, "--controller", f"{EXAMPLE}:PD", "--params", "table3", "--plant",
                                  "mujoco", "--reference", "eq61", "--t-end", "0.3", "--out", str(out))
    assert status == 0, stderr
    assert "on mujoco, table3" in stdout and _manifest(out)["status"] == "ok"


def test_from_a_module_with_the_runs_arguments_and_an_option(tmp_path, capsys, monkeypatch):
    pkg = tmp_path / "mypkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "ctrl.py").write_text(textwrap.dedent('''
        class Hold:
            """Constant motor torque; records what the run gave it."""
            def __init__(self, params, loads, control_dt, torque=0.0):
                self.params, self.loads, self.control_dt, self.torque = params, loads, control_dt, torque
            def __call__(self, t, x, r):
                return (self.torque, 0.0)
            def describe(self):
                return {"params": self.params.name, "loads": [ld.name for ld in self.loads],
                        "control_dt": self.control_dt}
        '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    for plant in ("analytic", "mujoco"):
        out = tmp_path / plant
        status, _, stderr = _run(capsys, "--controller", "mypkg.ctrl:Hold", "--controller-option", "torque=0.5",
                                 "--params", "table3", "--plant", plant, "--drag", "eq60", "--control-dt", "2e-3",
                                 "--t-end", "0.1", "--out", str(out))
        assert status == 0, stderr
        man = _manifest(out)
        assert man["controller"]["own"] == {"params": "table3", "loads": ["eq60"], "control_dt": 2e-3}
        assert man["controller"]["source"]["module"] == "mypkg.ctrl"
        from pipesim.results import load_result

        assert set(load_result(out).u[:, 0].tolist()) == {0.5}


def test_from_a_scenario_file(tmp_path, capsys):
    sc = tmp_path / "mine.toml"
    sc.write_text(textwrap.dedent(f'''
        name = "mine"
        title = "my PD"
        [defaults]
        params = "table1"
        t_end = 0.2
        [[runs]]
        id = "pd"
        controller = "{EXAMPLE}:PD"
        controller_options = {{ kp = 900.0 }}
        '''))
    status, stdout, stderr = _run(capsys, "--scenario", str(sc), "--out", str(tmp_path / "o"))
    assert status == 0, stderr
    assert _manifest(tmp_path / "o")["run"]["controller_options"] == {"kp": 900.0}


BROKEN = {
    "syntax.py": "class PD(:\n",
    "noncall.py": "class PD:\n    pass\n",
    "shape.py": "class PD:\n    def __call__(self, t, x, r):\n        return [0.0, 0.0, 0.0]\n",
    "raises.py": "class PD:\n    def __init__(self, kp=1.0):\n        raise ValueError('kp too small')\n"
                 "    def __call__(self, t, x, r):\n        return (0.0, 0.0)\n",
    "abstract.py": "from pipesim.controllers import Controller\nclass PD(Controller):\n    pass\n",
    "ok.py": "class PD:\n    def __init__(self, kp=1.0):\n        self.kp = kp\n"
             "    def __call__(self, t, x, r):\n        return (0.0, 0.0)\n",
}


@pytest.mark.parametrize("spec, extra, message", [
    ("missing.py:PD", [], "no such file 'missing.py'"),
    ("syntax.py:PD", [], "syntax.py does not load: SyntaxError"),
    ("ok.py:Nope", [], "ok.py has no class 'Nope' (its classes: PD)"),
    ("noncall.py:PD", [], "class PD has no __call__(t, x, r)"),
    ("abstract.py:PD", [], "class PD is abstract (not implemented: __call__)"),
    ("shape.py:PD", [], "__call__(t, x (4,), r (6,)) must return shape (2,) (T_m, T_s), got shape (3,)"),
    ("raises.py:PD", [], "PD() raised ValueError: kp too small"),
    ("ok.py:PD", ["--controller-option", "kq=2"], "'kq' does not apply to controller ok.py:PD; its options: kp"),
    ("no_such_module_xyz:PD", [], "module 'no_such_module_xyz' does not load: ModuleNotFoundError"),
])
def test_a_broken_controller_is_refused_in_one_line(tmp_path, capsys, monkeypatch, spec, extra, message):
    for name, text in BROKEN.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    status, stdout, stderr = _run(capsys, "--controller", spec, *extra, "--t-end", "0.01", "--out", "o")
    assert status == 2
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert message in stderr, stderr
    assert not (tmp_path / "o").exists()
