"""The command line: the default job, sub-commands, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from dualarc.cli import main
from dualarc.trajectory import Trajectory


def test_default_job_simulates_phase3_and_writes_trajectory(tmp_path, capsys):
    code = main(["simulate", "--out", str(tmp_path), "--seed", "3"])
    out = capsys.readouterr().out
    assert code == 0
    assert "Phase III" in out and "peak_pitch_rate_deg_s" in out
    traj = Trajectory.load(tmp_path / "phase3.npz")
    summary = json.loads((tmp_path / "phase3-summary.json").read_text())
    assert summary["seed"] == 3 and summary["turbulence"] == "severe"
    assert summary["max_load_factor_g"] == np.nanmax(traj.load_factor)
    assert traj.metadata["turbulence"]["model"] == "von_karman"


def test_options_without_a_command_run_the_default_study(monkeypatch):
    """``dualarc [options]`` is ``dualarc study [options]``: the main job."""
    seen = {}

    def fake(args):
        seen["which"], seen["quick"], seen["out"] = args.which, args.quick, args.out
        return 0

    monkeypatch.setattr("dualarc.cli._cmd_study", fake)
    assert main(["--quick", "--out", "x"]) == 0
    assert seen == {"which": "nominal", "quick": True, "out": Path("x")}
    seen.clear()
    assert main([]) == 0
    assert seen["which"] == "nominal" and seen["quick"] is False


def test_trim_subcommand(capsys):
    assert main(["trim", "--density", "thesis"]) == 0
    out = capsys.readouterr().out
    assert "elevator_deg" in out and "19.4" in out


def test_errors_have_shell_exit_codes(tmp_path, capsys):
    assert main(["simulate", "--runs", "0", "--out", str(tmp_path)]) == 2
    assert "--runs" in capsys.readouterr().err
    assert main(["simulate", "--duration", "-3", "--out", str(tmp_path)]) == 1
    assert "duration" in capsys.readouterr().err
    proc = subprocess.run([sys.executable, "-m", "dualarc.cli", "simulate", "--scenario", "x"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "invalid choice" in proc.stderr


def test_help_tells_a_newcomer_what_to_run():
    proc = subprocess.run([sys.executable, "-m", "dualarc.cli", "--help"], capture_output=True,
                          text=True)
    assert proc.returncode == 0
    assert "simulate" in proc.stdout and "examples" in proc.stdout
