"""The command line's edges: a closed stdout, the --json error object, and the range checks
of option values (simulate --duration, estimate --gyro-noise / --accel-noise, design
--radius-in), and the runs the study's JSON reports."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dualarc.cli import main

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _stdout_closed_early(*args: str, read: int) -> subprocess.CompletedProcess:
    """Run ``dualarc ARGS`` with a stdout pipe closed after reading ``read`` bytes (0: closed
    before the command writes anything)."""
    r, w = os.pipe()
    if read == 0:
        os.close(r)
    proc = subprocess.Popen([sys.executable, "-m", "dualarc", *args], stdout=w,
                            stderr=subprocess.PIPE, text=True, env=_env())
    os.close(w)
    if read:
        os.read(r, read)
        os.close(r)
    _, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, "", err)


def test_a_closed_stdout_exits_quietly():
    proc = _stdout_closed_early("trim", "--json", read=0)  # every write fails: EPIPE
    assert proc.stderr == ""
    assert proc.returncode == 141
    proc = _stdout_closed_early("trim", "--json", read=10)  # as `| head -c 10`
    assert proc.stderr == ""
    assert proc.returncode in (0, 141)


def test_json_usage_error_is_a_json_object_on_stdout(capsys):
    assert main(["trim", "--json", "--airspeed-kt", "-5"]) == 2
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert data["command"] == "trim" and data["exit_code"] == 2 and data["version"]
    assert "--airspeed-kt" in data["error"] and "-5" in data["error"]
    assert data["error"] in cap.err
    # an argparse error too (a bad choice), the flags before the command included
    assert main(["--json", "trim", "--density", "x"]) == 2
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert data["exit_code"] == 2 and "--density" in data["error"] and "--density" in cap.err


def test_json_run_failure_is_a_json_object_on_stdout(tmp_path, capsys):
    missing = tmp_path / "nope.csv"
    assert main(["estimate", str(missing), "--json", "--out", str(tmp_path / "o")]) == 1
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert data == {"command": "estimate", "version": data["version"],
                    "error": f"sensor log file not found: {missing}", "exit_code": 1}
    assert "not found" in cap.err
    # a command that prints its own error (design) gives the object as well
    assert main(["design", "--json", "--radius-in", "-1", "--out", str(tmp_path / "d")]) == 2
    data = json.loads(capsys.readouterr().out)
    assert data["command"] == "design" and "--radius-in" in data["error"]


def test_without_json_an_error_prints_nothing_on_stdout(capsys):
    assert main(["trim", "--airspeed-kt", "-5"]) == 2
    assert capsys.readouterr().out == ""


def test_simulate_refuses_a_duration_above_the_config_files_limit(tmp_path, capsys):
    from dualarc.validation import CONFIG_RANGES

    high = CONFIG_RANGES["duration"][1]
    for value in ("1e9", f"{high + 0.01:g}"):
        assert main(["simulate", "--duration", value, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert "--duration" in err and f"{high:g} s" in err and f"got {float(value):g} s" in err
        assert "Traceback" not in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


@pytest.mark.parametrize("flag,value,expect", [
    ("--gyro-noise", "1e9", "57.3 deg/s"), ("--gyro-noise", "0", "57.3 deg/s"),
    ("--gyro-noise", "60", "1 rad/s"), ("--accel-noise", "1e9", "10 m/s^2"),
    ("--accel-noise", "-1", "10 m/s^2"), ("--accel-bias", "20", "2 m/s^2"),
    ("--accel-bias", "-0.1", "2 m/s^2")])
def test_estimate_noise_options_have_a_plausible_range(tmp_path, capsys, flag, value, expect):
    log = tmp_path / "log.npz"
    log.write_bytes(b"")  # never read: the options are checked first
    assert main(["estimate", str(log), flag, value, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert flag in err and expect in err and f"got {float(value):g}" in err


@pytest.mark.parametrize("value", ["1e9", "0.05", "394"])
def test_design_radius_has_a_plausible_range(tmp_path, capsys, value):
    from dualarc.validation import CONFIG_RANGES

    assert main(["design", "--radius-in", value, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--radius-in" in err and f"got {float(value):g}" in err
    assert "0.1" in err and f"{CONFIG_RANGES['radius'][1]:g} m" in err


def test_study_json_gives_the_runs_actually_used(tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text('[study]\nruns = 3\nscenarios = ["phase1"]\nturbulence = [false]\n'
                   "duration = 2.0\n")
    out = tmp_path / "report"
    assert main(["study", "sensors", "--quick", "--config", str(cfg), "--no-peers", "--out",
                 str(out), "--json", "-q", "--workers", "1"]) == 0
    (s,) = json.loads(capsys.readouterr().out)["studies"]
    assert s["study"] == "sensors" and s["runs"] == 1  # --quick: 1 run per case, not 3
