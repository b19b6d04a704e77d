"""The command line: the default job, sub-commands, exit codes, output folders, --json, -q."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dualarc import cli
from dualarc.cli import main
from dualarc.commands import estimate as estimate_cmd
from dualarc.commands import measure as measure_cmd
from dualarc.commands import simulate as simulate_cmd
from dualarc.outputs import MARKER
from dualarc.trajectory import Trajectory


def _run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "dualarc", *args], capture_output=True,
                          text=True, **kw)


def test_simulate_writes_a_trajectory_named_by_scenario_turbulence_and_seed(tmp_path, capsys):
    code = main(["simulate", "--out", str(tmp_path), "--seed", "3"])
    out = capsys.readouterr().out
    assert code == 0
    assert "Phase III" in out and "peak_pitch_rate_deg_s" in out
    traj = Trajectory.load(tmp_path / "phase3-severe-seed3.npz")
    summary = json.loads((tmp_path / "phase3-severe-seed3-summary.json").read_text())
    assert summary["seed"] == 3 and summary["turbulence"] == "severe"
    assert summary["max_load_factor_g"] == np.nanmax(traj.load_factor)
    assert traj.metadata["turbulence"]["model"] == "von_karman"
    assert (tmp_path / MARKER).exists()
    # what distinguishes two runs is in the name: no overwriting
    assert main(["simulate", "--out", str(tmp_path), "--seed", "4", "--turbulence", "none",
                 "--duration", "1", "-q"]) == 0
    assert (tmp_path / "phase3-none-seed4-1s.npz").exists()
    assert (tmp_path / "phase3-severe-seed3.npz").exists()


def test_options_without_a_command_run_the_default_study(monkeypatch):
    """``dualarc [options]`` is ``dualarc study [options]``: the main job."""
    seen = {}

    def fake(args):
        seen["which"], seen["quick"], seen["out"] = args.which, args.quick, args.out
        seen["quiet"] = args.quiet
        return 0

    monkeypatch.setattr("dualarc.commands.study.run", fake)
    assert main(["--quick", "--out", "x"]) == 0
    assert seen == {"which": "nominal", "quick": True, "out": Path("x"), "quiet": False}
    seen.clear()
    assert main([]) == 0
    assert seen["which"] == "nominal" and seen["quick"] is False
    assert main(["-q"]) == 0 and seen["quiet"] is True
    assert main(["-q", "study", "--quick"]) == 0 and seen["quiet"] and seen["quick"]


def test_trim_subcommand_text_json_and_messages_in_the_users_units(capsys):
    assert main(["trim", "--density", "thesis"]) == 0
    out = capsys.readouterr().out
    assert "elevator_deg" in out and "19.4" in out
    assert main(["trim", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["command"] == "trim" and data["airspeed_kt"] == 300.0 and "elevator_deg" in data
    assert main(["trim", "--airspeed-kt", "-5"]) == 2
    err = capsys.readouterr().err
    assert "--airspeed-kt" in err and "-5 kt" in err and "m/s" not in err
    assert main(["trim", "--altitude-ft", "200000"]) == 2
    err = capsys.readouterr().err
    assert "--altitude-ft" in err and "200000 ft" in err and "60960" not in err
    assert main(["trim", "--airspeed-kt", "2000"]) == 1
    assert "kt" in capsys.readouterr().err


def test_errors_have_shell_exit_codes(tmp_path, capsys):
    assert main(["simulate", "--runs", "0", "--out", str(tmp_path)]) == 2
    assert "--runs" in capsys.readouterr().err
    assert main(["simulate", "--duration", "-3", "--out", str(tmp_path)]) == 2
    assert "--duration" in capsys.readouterr().err
    assert main(["simulate", "--duration", "0.005", "--out", str(tmp_path)]) == 2
    assert "0.01 s time step" in capsys.readouterr().err
    assert main(["study", "--seed", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--seed" in err and "'seed'" not in err
    assert main(["study", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert main(["simulate", "--scenario", "x"]) == 2
    assert "invalid choice" in capsys.readouterr().err
    proc = _run("simulate", "--scenario", "x")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_help_version_and_python_dash_m():
    proc = _run("--help")
    assert proc.returncode == 0
    for word in ("simulate", "measure", "estimate", "study", "design", "sweep", "examples",
                 "exit codes"):
        assert word in proc.stdout, word
    proc = _run("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"dualarc {cli.__version__}"


def test_simulate_help_says_what_the_default_turbulence_is(capsys):
    with pytest.raises(SystemExit):
        cli._parser().parse_args(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "default: severe" in text and "'none' for calm air" in text
    assert "turn60" in text and "turn30" in text
    epilog = cli._parser().epilog
    assert "--scenario phase1 --turbulence none" in epilog


def test_name_lists_agree_with_the_library():
    from dualarc.plant.scenarios import SCENARIOS
    from dualarc.sensors.errors import PRESETS

    assert set(simulate_cmd.SCENARIOS) == set(SCENARIOS)
    assert set(measure_cmd.SENSOR_PRESETS) == set(PRESETS)


def test_simulate_measure_estimate_end_to_end(tmp_path, capsys):
    """The whole pipeline from the command line: truth -> sensor log -> estimate."""
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "phase2", "--duration", "3", "--out", str(out),
                 "-q"]) == 0
    traj = out / "phase2-severe-seed0-3s.npz"
    assert traj.exists()
    capsys.readouterr()
    # a trajectory is not a sensor log: the message says what to run
    assert main(["estimate", str(traj), "--out", str(out), "-q"]) == 1
    assert "dualarc measure" in capsys.readouterr().err
    assert main(["measure", str(traj), "--out", str(out), "--json", "-q"]) == 0
    m = json.loads(capsys.readouterr().out)
    log = Path(m["log_file"])
    assert log == out / "phase2-severe-seed0-3s-thesis-seed0-log.npz" and log.exists()
    assert m["runs"] == 1 and m["samples"] == 301 and m["gnss_velocity"]
    assert main(["estimate", str(log), "--out", str(out), "--json", "-q", "--no-plot"]) == 0
    e = json.loads(capsys.readouterr().out)
    assert e["command"] == "estimate" and e["reference"] == "truth (simulation)"
    assert e["inclination_rmse_deg"] < 3.0
    assert Path(e["estimate_file"]).exists() and Path(e["metrics_file"]).exists()
    # a sensor log is not a trajectory either
    assert main(["measure", str(log), "--out", str(out)]) == 1
    assert "dualarc estimate" in capsys.readouterr().err


def _tiny_log(tmp_path: Path) -> Path:
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    sc = __import__("dualarc.plant.scenarios", fromlist=["get_scenario"]).get_scenario("phase1")
    traj = run_scenario(sc.with_options(duration=1.0))
    log = measure(traj, "thesis", np.random.default_rng(0), array=None)
    return log.to_csv(tmp_path / "flight.csv")


def test_estimate_outputs_of_two_logs_with_the_same_stem_do_not_collide(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    la, lb = _tiny_log(a), _tiny_log(b)
    out = tmp_path / "out"
    for log in (la, lb, la):  # the third run rewrites the first log's own outputs
        assert main(["estimate", str(log), "--out", str(out), "--no-plot", "-q"]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([MARKER, "flight-estimate.npz", "flight-metrics.json",
                            "flight-2-estimate.npz", "flight-2-metrics.json"])
    assert json.loads((out / "flight-metrics.json").read_text())["log"] == str(la)
    assert json.loads((out / "flight-2-metrics.json").read_text())["log"] == str(lb)


def test_estimate_runs_a_long_log_in_chunks(tmp_path, capsys, monkeypatch):
    """Above LONG_LOG_SAMPLES the command writes the estimate chunk by chunk as .npy files
    (estimate_to_disk) and computes the metrics on every k-th sample; on a log short enough
    for k = 1 its numbers are those of the one-shot run."""
    path = _tiny_log(tmp_path)
    assert main(["estimate", str(path), "--out", str(tmp_path / "one"), "--json", "-q",
                 "--no-plot", "--causal"]) == 0
    one = json.loads(capsys.readouterr().out)
    monkeypatch.setattr(estimate_cmd, "LONG_LOG_SAMPLES", 50)
    out = tmp_path / "long"
    assert main(["estimate", str(path), "--out", str(out), "--json", "-q"]) == 0
    long = json.loads(capsys.readouterr().out)
    assert long["chunked"] and long["metrics_on"] == "every sample"
    folder = Path(long["estimate_folder"])
    assert sorted(p.name for p in folder.iterdir()) == sorted(long["estimate_files"])
    q = np.load(folder / "quaternion.npy", mmap_mode="r")
    assert q.shape == (1, one["samples"], 4)
    assert long["inclination_rmse_deg"] == pytest.approx(one["inclination_rmse_deg"],
                                                         rel=1e-12)
    assert long["health"]["verdict"] == one["health"]["verdict"]
    # every k-th sample when the log is longer than LONG_LOG_METRIC_SAMPLES, and it says so
    monkeypatch.setattr(estimate_cmd, "LONG_LOG_METRIC_SAMPLES", 30)
    assert main(["estimate", str(path), "--out", str(tmp_path / "dec"), "--json", "-q"]) == 0
    dec = json.loads(capsys.readouterr().out)
    k = int(np.ceil(one["samples"] / 30))
    assert dec["metrics_on"] == f"every {k} sample(s)"
    assert dec["scored_samples"] == len(range(0, one["samples"], k))


def test_estimate_flags_for_missing_samples_and_unknown_columns(tmp_path, capsys):
    path = _tiny_log(tmp_path)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    row = lines[5].split(",")
    row[header.index("gyro_x_rad_s")] = ""
    lines[5] = ",".join(row)
    lines = [f"{ln},extra" if i == 0 else f"{ln},1" for i, ln in enumerate(lines)]
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    assert main(["estimate", str(path), "--out", str(out), "--no-plot", "-q"]) == 1
    err = capsys.readouterr().err
    assert "--ignore-unknown-columns" in err and "unknown_columns=" not in err
    assert main(["estimate", str(path), "--out", str(out), "--no-plot", "-q",
                 "--ignore-unknown-columns"]) == 1
    err = capsys.readouterr().err
    assert "--allow-missing" in err and "metadata['allow_missing']" not in err
    assert main(["estimate", str(path), "--out", str(out), "--no-plot", "-q",
                 "--ignore-unknown-columns", "--allow-missing"]) == 0
    capsys.readouterr()
    npz = tmp_path / "x.npz"
    npz.write_bytes(b"")
    assert main(["estimate", str(npz), "--allow-missing", "--out", str(out)]) == 2
    assert "CSV logs only" in capsys.readouterr().err


def test_out_folders_are_checked_first_and_never_lose_a_foreign_file(tmp_path, capsys,
                                                                   monkeypatch):
    called = []
    monkeypatch.setattr("dualarc.plant.scenarios.run_scenario",
                        lambda *a, **k: called.append(1))
    afile = tmp_path / "afile"
    afile.write_text("mine")
    assert main(["simulate", "--out", str(afile)]) == 2
    assert "existing file" in capsys.readouterr().err
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    assert main(["simulate", "--out", str(foreign)]) == 2
    assert "--force" in capsys.readouterr().err
    for cmd in (["study"], ["estimate", str(afile)], ["measure", str(afile)]):
        assert main([*cmd, "--out", str(foreign)]) in (1, 2)
        capsys.readouterr()
    assert not called  # nothing was computed
    monkeypatch.undo()
    assert main(["simulate", "--out", str(foreign), "--force", "--duration", "1", "-q"]) == 0
    assert (foreign / "notes.txt").read_text() == "keep me"
    assert (foreign / "phase3-severe-seed0-1s.npz").exists()
    assert not [p for p in tmp_path.iterdir() if "dualarc-tmp" in p.name]


def test_interrupt_exits_130_without_a_partial_file(tmp_path, capsys, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("dualarc.plant.scenarios.run_scenario", interrupted)
    out = tmp_path / "out"
    assert main(["simulate", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_on_the_default_job_exits_130(tmp_path):
    """A real SIGINT to the whole process group (what Ctrl-C sends) while the study's worker
    processes run (sent once the progress shows the cases' phase, not after a fixed sleep,
    whose phase depends on the machine's speed and on what is compiled): exit code 130, no
    traceback, no output folder, no process left."""
    import threading

    out = tmp_path / "report"
    # SIGINT at its default, as in a terminal: a test runner started in the background of a
    # non-interactive shell ignores it, and a child inherits an ignored signal across exec
    # (Python then installs no KeyboardInterrupt handler; `dualarc &` is rightly deaf to it)
    proc = subprocess.Popen([sys.executable, "-m", "dualarc", "study", "--quick", "--out",
                             str(out), "--workers", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines: list[str] = []
    running = threading.Event()

    def read() -> None:
        for line in proc.stderr:
            lines.append(line)
            if line.startswith("cases and peers") or line.startswith("cases ("):
                running.set()  # the cases' phase: the worker processes run the estimators

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert running.wait(timeout=120), "".join(lines)
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    reader.join(timeout=10)
    err = "".join(lines)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if "dualarc-tmp" in p.name]


def test_unwrapped_roll_has_no_jumps():
    t = np.linspace(0.0, 1.0, 200)
    roll = 179.0 + 3.0 * np.sin(2 * np.pi * t)  # crosses +180 deg
    wrapped = (roll + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(np.diff(wrapped))) > 300
    un = estimate_cmd.unwrapped_roll(wrapped)
    assert np.max(np.abs(np.diff(un))) < 1.0
    assert abs(np.median(un)) <= 180.0
    with_nan = wrapped.copy()
    with_nan[50:60] = np.nan
    un = estimate_cmd.unwrapped_roll(with_nan)
    assert np.isnan(un[55]) and np.nanmax(np.abs(np.diff(un))) < 5.0


def test_study_json_and_quiet(tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text('[study]\nruns = 1\nscenarios = ["phase1"]\nturbulence = [false]\n'
                   "duration = 2.0\n")
    out = tmp_path / "report"
    assert main(["study", "--config", str(cfg), "--no-peers", "--out", str(out), "--json",
                 "-q", "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # -q: no progress
    data = json.loads(captured.out)
    (s,) = data["studies"]
    assert s["report"] == str(out / "index.html") and Path(s["report"]).exists()
    assert "identity map" in s["finding"]
    assert s["best_honest"]["estimator"] and s["thesis"]["table"] == "4.8"
    # the same folder again: dualarc made it, so it is rewritten without --force
    assert main(["study", "--config", str(cfg), "--no-peers", "--out", str(out), "-q",
                 "--workers", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 5
    assert "identity map" in lines[1] and "truth-fed" in lines[2]
    assert "best honest" in lines[3] and lines[4].strip().endswith("index.html")


def test_sweep_json(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", "turbulence_level", "--quick", "--runs", "1", "--workers", "1",
                 "--out", str(out), "--json", "-q"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["command"] == "sweep" and data["summary"]
    assert {"estimator", "quantity", "mean"} <= set(data["summary"][0])


def test_force_never_replaces_a_file_dualarc_did_not_write(tmp_path, capsys):
    from dualarc.outputs import OutputError, Staging

    folder = tmp_path / "f"
    folder.mkdir()
    theirs = folder / "phase3-severe-seed0-1s.npz"
    theirs.write_text("not ours")
    assert main(["simulate", "--out", str(folder), "--force", "--duration", "1", "-q"]) == 2
    assert "did not write" in capsys.readouterr().err
    assert theirs.read_text() == "not ours"
    # the last line of defence, at the rename: a foreign file that appeared meanwhile
    with Staging(folder, command="test") as stage:
        stage.path("phase3-severe-seed0-1s.npz").write_text("ours")
        with pytest.raises(OutputError, match="did not write"):
            stage.commit()
    assert theirs.read_text() == "not ours"
    # an estimate's outputs step around a foreign file of the same name
    with Staging(folder, command="test") as stage:
        theirs2 = folder / "x-estimate.npz"
        theirs2.write_text("not ours")
        assert stage.claim("x", str(tmp_path / "x.csv"), ("-estimate.npz",)) == "x-2"


def test_a_bad_config_value_names_the_file_and_its_key(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[study]\nruns = 0\n")
    assert main(["study", "--config", str(cfg), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert str(cfg) in err and "key 'runs'" in err and "--runs" not in err


def test_estimate_prints_a_likely_frame_error_loudly(tmp_path, capsys):
    """An accelerometer of the other sign (+g on z at rest): `dualarc estimate` names the
    likely causes on stderr, in the summary's warnings and in the metrics file."""
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    sc = __import__("dualarc.plant.scenarios", fromlist=["get_scenario"]).get_scenario("phase1")
    log = measure(run_scenario(sc.with_options(duration=2.0)), "thesis",
                  np.random.default_rng(0), array=None)
    import dataclasses

    flipped = dataclasses.replace(log, accel=-log.accel, gnss_velocity=None, airspeed=None,
                                  alpha=None, beta=None)
    path = flipped.to_csv(tmp_path / "flipped.csv")
    out = tmp_path / "out"
    assert main(["estimate", str(path), "--out", str(out), "--no-plot", "-q"]) == 0
    err = capsys.readouterr().err
    assert "WARNING" in err and "upside down" in err and "z-up" in err
    metrics = json.loads(next(out.glob("*-metrics.json")).read_text())
    assert any("upside down" in w for w in metrics["health"]["warnings"])


def test_estimate_smooths_a_recorded_trial_by_default(tmp_path, capsys):
    """`dualarc estimate` (and `--smooth`): the forward-backward estimate of a recorded log,
    labelled so, with a lower inclination RMSE than the causal one (`--causal`) on BROAD trial
    02 (0.361 against 0.427 deg, measured by benchmarks/bench_smoother.py)."""
    from golden_cases import BROAD, data_dir

    path = data_dir() / BROAD["02"]
    if not path.exists():
        pytest.skip(f"real data not found: {path} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/ and px4/)")
    runs = {}
    for name, flag in (("causal", ["--causal"]), ("default", []), ("smooth", ["--smooth"])):
        out = tmp_path / name
        assert main(["estimate", str(path), "--out", str(out), "--json", "-q", "--no-plot",
                     *flag]) == 0
        runs[name] = json.loads(capsys.readouterr().out)
    assert "smoothed" in runs["default"]["estimator"]
    assert "smoothed" not in runs["causal"]["estimator"]
    assert runs["smooth"]["inclination_rmse_deg"] == runs["default"]["inclination_rmse_deg"]
    assert (runs["default"]["inclination_rmse_deg"]
            < runs["causal"]["inclination_rmse_deg"] - 0.03)
    # the summary names the reference's clock and the score against it aligned
    assert main(["estimate", str(path), "--out", str(tmp_path / "text"), "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "reference_delay_samples" in text and "ms ahead of the gyro" in text
    assert "inclination_rmse_aligned_deg" in text


def test_estimate_in_another_sensor_frame_on_a_reference_with_gaps(tmp_path, capsys):
    """`--frame` on a recorded trial whose reference has NaN rows (BROAD trial 15: the
    tracker lost the markers on 344 samples) is estimated, not refused with 'argument p
    must be finite'; the reference's lost rows stay lost (the frames keep NaN rows)."""
    from golden_cases import BROAD, data_dir

    path = data_dir() / BROAD["15"]
    if not path.exists():
        pytest.skip(f"real data not found: {path} (set DUALARC_SHARED_DATA to the folder that "
                    "holds broad/ and px4/)")
    out = tmp_path / "rfu"
    assert main(["estimate", str(path), "--out", str(out), "--json", "-q", "--no-plot",
                 "--causal", "--frame", "FLU"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert np.isfinite(res["inclination_rmse_deg"])


def test_estimate_too_long_to_smooth_is_causal_and_says_so(tmp_path, capsys, monkeypatch):
    """A log longer than the smoothing limit is estimated causally with a note; `--smooth`
    on it is refused, naming the limit and `--causal`; `--smooth --causal` is refused.  The
    limit is SMOOTH_MAX_SAMPLES for a 6-state filter, times (6/n)^2: this log has GNSS
    velocity (the INS's 12 states), so 50 becomes 12."""
    path = _tiny_log(tmp_path)
    monkeypatch.setattr(estimate_cmd, "SMOOTH_MAX_SAMPLES", 50)
    assert main(["estimate", str(path), "--out", str(tmp_path / "a"), "--json", "-q",
                 "--no-plot"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "smoothed" not in out["estimator"]
    assert any("causal estimate" in n and "than the 12 that" in n for n in out["notes"])
    assert main(["estimate", str(path), "--out", str(tmp_path / "b"), "-q", "--no-plot",
                 "--smooth"]) == 2
    err = capsys.readouterr().err
    assert "--smooth" in err and "the 12 that" in err and "--causal" in err
    assert main(["estimate", str(path), "--smooth", "--causal"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_plot_envelope_keeps_every_extreme_in_few_points():
    """A long line is drawn as its per-bucket envelope: at most 2 points a bucket, in time
    order, each bucket's smallest and largest value kept (so the drawn band is the line's),
    a bucket with no finite value a gap; a short line unchanged."""
    rng = np.random.default_rng(4)
    n = 1_000_003
    t = np.arange(n) / 100.0
    y = np.cumsum(rng.standard_normal(n))
    y[500_000:503_000] = np.nan  # a gap of 3 buckets
    tt, yy = estimate_cmd.plot_envelope(t, y, buckets=1000)
    assert tt.size <= 2000 and np.all(np.diff(tt) >= 0)
    assert np.nanmax(yy) == np.nanmax(y) and np.nanmin(yy) == np.nanmin(y)
    edges = np.linspace(0, n, 1001).round().astype(int)
    for a, b in zip(edges[:-1:97], edges[1::97], strict=True):  # every 97th bucket
        inside = (tt >= t[a]) & (tt <= t[b - 1])
        seg = y[a:b]
        if np.any(np.isfinite(seg)):
            assert np.nanmax(yy[inside]) == np.nanmax(seg)
            assert np.nanmin(yy[inside]) == np.nanmin(seg)
    assert np.isnan(yy[(tt >= t[500_000]) & (tt < t[503_000])]).any()
    ts, ys = t[:5000], y[:5000]
    out = estimate_cmd.plot_envelope(ts, ys)
    assert out[0] is ts and out[1] is ys  # drawn as they are


def test_estimate_reports_the_accelerometer_bias_it_considered(tmp_path, capsys):
    """``--accel-bias`` is the bias the reported tilt sigma carries (``considered`` in the
    metrics, a summary line saying where it came from); 0 adds none; GNSS velocity estimates
    it in its own states (the log's default mode), so nothing is added there."""
    log = _tiny_log(tmp_path)
    assert main(["estimate", str(log), "--out", str(tmp_path / "g"), "--json", "-q",
                 "--no-plot", "--accel-bias", "0.05"]) == 0
    assert json.loads(capsys.readouterr().out)["considered"] is None
    assert main(["estimate", str(log), "--out", str(tmp_path / "a"), "--json", "-q",
                 "--no-plot", "--accel-bias", "0.05", "--mode", "gravity"]) == 0
    e = json.loads(capsys.readouterr().out)
    assert e["considered"]["accel_bias_sigma_m_s2"] == 0.05
    assert e["considered"]["tilt_sigma_rad"] == pytest.approx(0.05 / e["gravity_m_s2"])
    assert main(["estimate", str(log), "--out", str(tmp_path / "b"), "--no-plot",
                 "--accel-bias", "0.05", "--mode", "gravity"]) == 0
    line = [s for s in capsys.readouterr().out.splitlines() if "accel_bias_considered" in s]
    assert len(line) == 1 and "0.05 m/s^2 (--accel-bias)" in line[0]
    assert main(["estimate", str(log), "--out", str(tmp_path / "c"), "--json", "-q",
                 "--no-plot", "--accel-bias", "0", "--mode", "gravity"]) == 0
    assert json.loads(capsys.readouterr().out)["considered"] is None
