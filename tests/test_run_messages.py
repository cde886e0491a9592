"""What a user reads after a run: open-loop summaries, hints on known failures, save errors, MuJoCo's warnings."""

from __future__ import annotations

import numpy as np
import pytest

from pipesim.cli.main import main


def _inputs(tmp_path, t_end=0.5, tm=0.3):
    p = tmp_path / "u.csv"
    t = np.arange(0.0, t_end + 1e-9, 1e-3)
    p.write_text("t,T_m,T_s\n" + "\n".join(f"{v:.6f},{tm},0" for v in t) + "\n")
    return p


def test_an_open_loop_run_says_n_a_and_names_alpha_running_away(tmp_path, capsys):
    status = main(["run", "--controller", "none", "--inputs", str(_inputs(tmp_path)), "--params", "table3",
                   "--x0", "0,5,0.1,0", "--t-end", "0.5", "--out", str(tmp_path / "o")])
    out = capsys.readouterr()
    assert "nan" not in out.out and "phi err n/a (no reference)" in out.out
    assert "none[" not in out.out and out.out.startswith("replay of ")
    if status == 1:     # alpha, started at 0.1 rad with the rotor at 5 rad/s, runs away to the singular limit within 0.5 s
        assert "the cause is open loop: alpha ran away" in out.err
    else:
        pytest.fail(f"expected alpha to run away open loop, got status {status}: {out.out}")


def test_a_paper_model_run_under_zoh_hints_at_continuous_hold(tmp_path, capsys):
    assert main(["run", "--model", "paper", "--controller-model", "paper", "--t-end", "0.02",
                 "--out", str(tmp_path / "p")]) in (0, 1)
    err = capsys.readouterr().err
    # LSODA needs tens of wall seconds per simulated second on this model under ZOH: it crawls
    assert "--hold continuous" in err


def test_result_save_names_the_python_argument(tmp_path):
    from pipesim.errors import ConfigError
    from pipesim.results import load_result

    assert main(["run", "--t-end", "0.01", "--out", str(tmp_path / "r")]) == 0
    res = load_result(tmp_path / "r")
    with pytest.raises(ConfigError, match=r"overwrite=True") as exc:
        res.save(tmp_path / "r")
    assert "--force" not in str(exc.value)


def test_mujoco_warnings_go_to_the_manifest_not_a_log_file(tmp_path, monkeypatch):
    import mujoco

    from pipesim.plants import mujoco_plant

    monkeypatch.chdir(tmp_path)
    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body>'
                                       '</worldbody></mujoco>')
    d = mujoco.MjData(m)
    d.qvel[:] = np.nan
    mujoco.mj_step(m, d)
    assert "QVEL" in mujoco_plant._WARNINGS[-1]
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
