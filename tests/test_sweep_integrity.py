"""Integrity of the sweep store and of the user's folders (issue 12, items 3, 4 and 9):
damaged blocks are detected and recomputed and the final ``results.csv`` is byte-identical to
an undamaged run's; a damaged manifest is refused; a folder that is not a sweep is refused
unless forced, and no file the sweep did not write is ever deleted; pool workers die with the
sweep's process."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dualarc.scale import SerialExecutor, Sweep, read_table, run_sweep
from dualarc.scale.store import Store
from dualarc.studies.feasibility import CaseConfig

#: 2 s of Phase I, one MEKF mode (~0.03 s a run).
CHEAP = CaseConfig(scenario="phase1", turbulence=True, turbulence_level="light", duration=2.0,
                   estimators=("mekf_gnss",), study="test")
FORMATS = ["csv", pytest.param("parquet", marks=pytest.mark.skipif(
    __import__("importlib").util.find_spec("pyarrow") is None, reason="pyarrow not installed"))]


def _spec() -> Sweep:
    return Sweep("integrity", CHEAP, axes={"n_per_arc": [5, 9]}, runs=5, seed=3)


def _bytes(p: Path) -> bytes:
    return p.read_bytes()


class Counting(SerialExecutor):
    """Serial, recording which blocks it ran."""

    def __init__(self) -> None:
        self.seen: list[str] = []

    def imap_unordered(self, fn, tasks):
        for task in tasks:
            self.seen.append(task.block_id)
            yield fn(task)


@pytest.fixture(scope="module", params=FORMATS)
def reference(request, tmp_path_factory):
    """An undamaged run (block size 2: 6 blocks) in each block format."""
    root = tmp_path_factory.mktemp(f"ref-{request.param}")
    res = run_sweep(_spec(), root, executor=SerialExecutor(), block=2,
                    block_format=request.param)
    assert res.complete and res.blocks_total == 6
    return request.param, res


def _copy(reference, dest: Path) -> tuple[Path, dict]:
    _, res = reference
    shutil.copytree(res.store, dest)
    man = json.loads((dest / "manifest.json").read_text())
    return dest, man


def test_manifest_records_checksums_and_rows(reference):
    fmt, res = reference
    man = json.loads((res.store / "manifest.json").read_text())
    assert man["format"] == "dualarc-sweep/2" and man["block_format"] == fmt
    assert set(man["done"]) == set(man["blocks"])
    total = 0
    for bid, rec in man["done"].items():
        path = res.store / rec["file"]
        assert rec["file"] == f"blocks/{bid}.{fmt}" and path.exists()
        assert rec["bytes"] == path.stat().st_size and len(rec["sha256"]) == 64
        total += rec["rows"]
    assert man["outputs"]["results.csv"]["rows"] == total == len(read_table(res.results_csv)
                                                                  ["value"])


def test_truncated_altered_duplicated_blocks_are_recomputed(tmp_path, reference):
    fmt, ref = reference
    root, man = _copy(reference, tmp_path / "s")
    ids = man["blocks"]
    blocks = root / "blocks"
    a, b, c, d, e = (blocks / f"{i}.{fmt}" for i in ids[:5])
    data = _bytes(a)
    a.write_bytes(data[: len(data) // 2])                     # truncated
    raw = bytearray(_bytes(b))
    raw[len(raw) // 2] ^= 0x01                                 # altered (one bit)
    b.write_bytes(bytes(raw))
    shutil.copyfile(c, d)                                      # duplicated over another block
    e.unlink()                                                 # missing
    (root / "results.csv").write_text("stale\n")
    ex = Counting()
    res = run_sweep(_spec(), root, executor=ex)
    assert sorted(ex.seen) == sorted([ids[0], ids[1], ids[3], ids[4]])
    notes = "\n".join(res.notes)
    assert f"{a} does not match its checksum in the manifest" in notes
    assert f"{b} does not match its checksum" in notes and f"{d} does not match" in notes
    assert f"{e} is recorded as finished but missing: recomputed" in notes
    assert res.blocks_skipped == 2 and res.blocks_computed == 4
    assert _bytes(res.results_csv) == _bytes(ref.results_csv)
    assert _bytes(res.summary_csv) == _bytes(ref.summary_csv)
    # a clean resume now recomputes nothing
    again = Counting()
    run_sweep(_spec(), root, executor=again)
    assert again.seen == []


def test_csv_block_cut_at_a_row_boundary_or_edited_is_caught(tmp_path):
    """Plain-text blocks can be damaged invisibly to a parser: one row less, one value
    changed.  The checksum catches both."""
    root = tmp_path / "csv"
    ref = run_sweep(_spec(), root, executor=SerialExecutor(), block=5, block_format="csv")
    good = _bytes(ref.results_csv)
    man = json.loads((root / "manifest.json").read_text())
    first, second = (root / "blocks" / f"{i}.csv" for i in man["blocks"])
    lines = first.read_text().splitlines(keepends=True)
    first.write_text("".join(lines[:-3]))                      # three rows short, still CSV
    text = second.read_text()
    second.write_text(text.replace(",0.", ",1.", 1))          # one value changed
    ex = Counting()
    res = run_sweep(_spec(), root, executor=ex)
    assert len(ex.seen) == 2
    assert _bytes(res.results_csv) == good


def test_unrecorded_block_file_is_recomputed(tmp_path, reference):
    """A block renamed into place but not yet recorded (a kill between the two) is not
    trusted."""
    _fmt, ref = reference
    root, man = _copy(reference, tmp_path / "u")
    del man["done"][man["blocks"][2]]
    (root / "manifest.json").write_text(json.dumps(man))
    ex = Counting()
    res = run_sweep(_spec(), root, executor=ex)
    assert ex.seen == [man["blocks"][2]]
    assert "has no checksum in the manifest" in "\n".join(res.notes)
    assert _bytes(res.results_csv) == _bytes(ref.results_csv)


def test_block_changed_after_verification_is_refused(tmp_path, reference):
    fmt, _ = reference
    root, _man = _copy(reference, tmp_path / "v")
    st = Store.open(_spec(), root)
    blk = _spec().blocks(st.block)[0]
    assert st.verify(blk)
    path = root / "blocks" / f"{blk.id}.{fmt}"
    path.write_bytes(_bytes(path)[:-5])
    with pytest.raises(ValueError, match=rf"{path.name} does not match its checksum.*changed "
                                         "while the sweep ran"):
        st.rows(blk)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda m: m.update(block=-1), r"field 'block' must be a positive integer; got -1"),
    (lambda m: m.update(block="2"), r"field 'block' must be a positive integer; got '2'"),
    (lambda m: m.update(blocks=m["blocks"][:2]), r"field 'blocks' must list the 6 block"),
    (lambda m: m["done"].update(x={"rows": 1}), r"field 'done' records block 'x'"),
    (lambda m: next(iter(m["done"].values())).update(sha256="00"), r"field 'done' record of "),
    (lambda m: next(iter(m["done"].values())).update(rows=-3), r"field 'done' record of "),
    (lambda m: m.update(fingerprint="0" * 64), r"field 'fingerprint' does not match"),
    (lambda m: m["spec"].update(runs="many"), r"field 'spec' is not a valid sweep"),
    (lambda m: m.update(block_format="xlsx"), r"field 'block_format' must be one of"),
    (lambda m: m.update(format="other/9"), r"is not a dualarc sweep manifest"),
])
def test_damaged_manifest_is_refused_and_nothing_is_written(tmp_path, reference, edit, message):
    root, man = _copy(reference, tmp_path / "m")
    edit(man)
    (root / "manifest.json").write_text(json.dumps(man))
    before = {p: _bytes(p) for p in root.rglob("*") if p.is_file()}
    with pytest.raises(ValueError, match=message) as info:
        run_sweep(_spec(), root, executor=SerialExecutor())
    assert "manifest.json" in str(info.value)
    assert {p: _bytes(p) for p in root.rglob("*") if p.is_file()} == before  # nothing emptied


def test_manifest_not_json_or_not_utf8(tmp_path, reference):
    root, _ = _copy(reference, tmp_path / "j")
    (root / "manifest.json").write_text("{ half")
    with pytest.raises(ValueError, match=r"manifest\.json: not valid JSON"):
        run_sweep(_spec(), root, executor=SerialExecutor())
    (root / "manifest.json").write_bytes(b"\xff\xfe{}")
    with pytest.raises(ValueError, match=r"manifest\.json: not UTF-8"):
        run_sweep(_spec(), root, executor=SerialExecutor())


def test_table_parse_errors_name_the_file_and_line(tmp_path, reference):
    _, ref = reference
    lines = ref.results_csv.read_text().splitlines()
    bad = tmp_path / "results.csv"
    fields_ = lines[3].split(",")
    fields_[2] = "three"
    bad.write_text("\n".join([*lines[:3], ",".join(fields_), *lines[4:]]) + "\n")
    with pytest.raises(ValueError, match=rf"{bad}: line 4, column 'run': 'three' is not an "
                                         "integer"):
        read_table(bad)
    bad.write_text("\n".join([*lines[:2], lines[2][:20]]) + "\n")
    with pytest.raises(ValueError, match=rf"{bad}: line 3: \d+ value\(s\), expected 24"):
        read_table(bad)
    bad.write_bytes(b"\xff\xfe")
    with pytest.raises(ValueError, match="is not a dualarc sweep results or summary table"):
        read_table(bad)


# --------------------------------------------------------------------------- user's folders
def test_folder_that_is_not_a_sweep_is_refused_and_user_files_are_kept(tmp_path, reference):
    _, ref = reference
    root = tmp_path / "mine"
    root.mkdir()
    mine = {".draft.tmp-123": b"my temp file", "results.csv": b"my own results\n",
            "notes.txt": b"keep me"}
    for name, data in mine.items():
        (root / name).write_bytes(data)
    with pytest.raises(ValueError, match=r"is not empty \(\.draft\.tmp-123, notes\.txt, "
                                         r"results\.csv\) and is not a sweep \(no manifest\.json"
                                         r"\).*--force"):
        run_sweep(_spec(), root, executor=SerialExecutor(), block=2)
    assert {p.name: _bytes(p) for p in root.iterdir()} == mine  # untouched
    # forced: the sweep's own files are written, nothing else is deleted
    (root / ".results.csv.dualarc-tmp-99-abcd").write_bytes(b"a leftover of ours")
    (root / ".notes.txt.dualarc-tmp-99-abcd").write_bytes(b"not a name we write")
    res = run_sweep(_spec(), root, executor=SerialExecutor(), block=2, force=True)
    assert _bytes(res.results_csv) == _bytes(ref.results_csv)
    assert _bytes(root / ".draft.tmp-123") == b"my temp file"
    assert _bytes(root / "notes.txt") == b"keep me"
    assert (root / ".notes.txt.dualarc-tmp-99-abcd").exists()
    assert not (root / ".results.csv.dualarc-tmp-99-abcd").exists()
    # and it is now a sweep: resuming needs no --force
    assert run_sweep(_spec(), root, executor=SerialExecutor()).blocks_computed == 0


def test_blocks_folder_keeps_foreign_files(tmp_path, reference):
    root, _man = _copy(reference, tmp_path / "f")
    foreign = root / "blocks" / ".x.tmp-77"
    foreign.write_bytes(b"x")
    extra = root / "blocks" / "copy-of-a-block.parquet"
    extra.write_bytes(b"y")
    run_sweep(_spec(), root, executor=SerialExecutor())
    assert foreign.exists() and extra.exists()


def _parser():
    from dualarc.scale.cli import add_sweep_parser

    p = argparse.ArgumentParser(prog="dualarc")
    add_sweep_parser(p.add_subparsers(dest="command"))
    return p


def test_cli_out_checks_before_computing(tmp_path, capsys, monkeypatch):
    from dualarc.scale import cli as scli

    def no_run(*_a, **_k):  # pragma: no cover - must not be reached
        raise AssertionError("the sweep ran")

    monkeypatch.setattr("dualarc.scale.sweep.run_sweep", no_run)
    f = tmp_path / "a-file"
    f.write_text("x")
    args = ["sweep", "arc_count", "--quick", "--workers", "1", "--no-progress"]
    assert scli.cmd_sweep(_parser().parse_args([*args, "--out", str(f)])) == 1
    assert "is a file, not a folder" in capsys.readouterr().err
    d = tmp_path / "d"
    d.mkdir()
    (d / "thesis.pdf").write_bytes(b"%PDF")
    assert scli.cmd_sweep(_parser().parse_args([*args, "--out", str(d)])) == 1
    err = capsys.readouterr().err
    assert "is not a sweep (no manifest.json)" in err and "--force" in err
    assert (d / "thesis.pdf").read_bytes() == b"%PDF"


def test_cli_force(tmp_path, capsys):
    from dualarc.scale.cli import cmd_sweep

    d = tmp_path / "d"
    d.mkdir()
    (d / "keep.txt").write_text("mine")
    argv = ["sweep", "turbulence_level", "--quick", "--runs", "1", "--workers", "1",
            "--no-progress", "--out", str(d)]
    assert cmd_sweep(_parser().parse_args(argv)) == 1
    capsys.readouterr()
    assert cmd_sweep(_parser().parse_args([*argv, "--force"])) == 0
    assert (d / "keep.txt").read_text() == "mine" and (d / "results.csv").exists()


# --------------------------------------------------------------------------- worker death
_CHILD = textwrap.dedent("""
    import sys
    from dualarc.scale import LocalExecutor, Sweep, run_sweep
    from dualarc.studies.feasibility import CaseConfig
    cfg = CaseConfig(scenario="phase1", turbulence=True, turbulence_level="light",
                     duration=2.0, estimators=("mekf_gnss",), study="test")
    spec = Sweep("kill", cfg, axes={"n_per_arc": [5, 7, 9, 11]}, runs=500, seed=1)
    ex = LocalExecutor(workers=2)
    def progress(msg):
        if msg.startswith("["):
            print("PIDS", *sorted(ex._pool._processes), flush=True)
    run_sweep(spec, sys.argv[1], executor=ex, progress=progress, block=1)
""")


def _alive(pid: int) -> bool:
    stat = Path(f"/proc/{pid}/stat")
    if stat.parent.parent.exists() and Path("/proc/self/stat").exists():
        try:
            text = stat.read_text()
        except (FileNotFoundError, ProcessLookupError):
            return False
        return text[text.rindex(")") + 2] != "Z"  # a zombie is dead
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL")
@pytest.mark.parametrize("reaped", [True, False])
def test_pool_workers_die_with_the_killed_sweep(tmp_path, reaped):
    """``kill -9`` of a sweep run by a script: its workers end within seconds, whether the
    script reaps the killed process or leaves it a zombie (a ``Popen`` never waited for
    still answers ``os.kill(pid, 0)``)."""
    script = tmp_path / "child.py"
    script.write_text(_CHILD)
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path / "store")],
                            stdout=subprocess.PIPE, text=True)
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 120
        for line in proc.stdout:
            if line.startswith("PIDS"):
                pids = [int(x) for x in line.split()[1:]]
                break
            if time.monotonic() > deadline:  # pragma: no cover
                break
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        os.kill(proc.pid, signal.SIGKILL)
        if reaped:
            proc.wait(timeout=10)
        t0 = time.monotonic()
        while any(_alive(p) for p in pids) and time.monotonic() - t0 < 5.0:
            time.sleep(0.05)
        left = [p for p in pids if _alive(p)]
        assert not left, f"pool workers {left} outlived the killed sweep"
        print(f"workers gone {time.monotonic() - t0:.2f} s after SIGKILL of the sweep")
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in pids:
            if _alive(p):
                os.kill(p, signal.SIGKILL)


def test_csv_blocks_without_pyarrow(tmp_path, monkeypatch, reference):
    """Without pyarrow a new store writes CSV blocks; the results are the same bytes."""
    _, ref = reference
    monkeypatch.setattr("dualarc.scale.store.have_pyarrow", lambda: False)
    res = run_sweep(_spec(), tmp_path / "np", executor=SerialExecutor(), block=2)
    man = json.loads((tmp_path / "np" / "manifest.json").read_text())
    assert man["block_format"] == "csv"
    assert _bytes(res.results_csv) == _bytes(ref.results_csv)
    with pytest.raises(ImportError, match="needs pyarrow"):
        run_sweep(_spec(), tmp_path / "np2", executor=SerialExecutor(), format="parquet")


def _sigint_handler(_task):
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def test_pool_workers_leave_ctrl_c_to_the_parent():
    """A Ctrl-C reaches the whole process group; the workers ignore it (the parent stops
    them), so that none dies at a random point, in the middle of sending a result."""
    from dualarc.scale import LocalExecutor

    with LocalExecutor(workers=2) as ex:
        assert all(ex.imap_unordered(_sigint_handler, range(4)))
