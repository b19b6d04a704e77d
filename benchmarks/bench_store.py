"""The sweep store's block files as CSV or Parquet (issue 21): size, write and read speed,
and the integrity cases, measured on the same rows through the store itself
(``dualarc.scale.store.Store``: ``write_block``, ``verify``, ``finalise``).

Run on demand (not a unit test; about a minute)::

    python benchmarks/bench_store.py                  # 200 blocks of 20 runs
    python benchmarks/bench_store.py --blocks 50 --flips 300

The rows: one block of a real sweep (2 s of Phase I in light turbulence, 20 runs,
``mekf_gnss``: its metric rows as the study writes them), replicated into ``--blocks``
blocks with their run numbers and values redrawn (seeded ``numpy.random.Generator``:
every value a fresh float, as recorded metrics are, so neither format compresses repeats).
Per format, in a temporary folder:

* size: the block files' bytes (mean and total), and the final tables';
* write: ``Store.write_block`` for every block (encode, SHA-256, write to a temporary name,
  fsync, rename, the manifest at most once a second), the fastest of ``--repeats``;
* verify: ``Store.open`` and ``Store.verify`` for every block, as a resume does (read,
  SHA-256, decode, count the rows); finalise: ``Store.finalise(blocks, "csv")`` (every
  block verified again and streamed into ``results.csv``, with the summary: the same bytes
  from either block format); read: ``read_table`` of ``results.csv``, and for the Parquet
  store the optional typed ``results.parquet`` (``format="parquet"``) through
  ``pyarrow.parquet.read_table``;
* integrity through the store: one block with a bit flipped, one truncated to half, one
  deleted, then the store reopened (a resume): which ``verify`` finds damaged (each with its
  note), and whether ``results.csv`` is the same bytes once those blocks are written again;
* integrity of the format alone: ``--flips`` single-bit flips at seeded random positions of
  one block, each decoded without the manifest's checksum: how many the decoder refuses, how
  many it reads as other values (silent), how many change nothing it returns.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from dualarc.scale import SerialExecutor, Sweep, run_sweep
from dualarc.scale.schema import ROW_COLUMNS, ROW_NAMES, read_rows, read_table
from dualarc.scale.store import Store, decode_block
from dualarc.studies.feasibility import CaseConfig

SEED = 20261221
RUNS = 20
CHEAP = CaseConfig(scenario="phase1", turbulence=True, turbulence_level="light", duration=2.0,
                   estimators=("mekf_gnss",), study="bench")


def template_rows(tmp: Path) -> list[tuple]:
    """The metric rows of one real block (one cell, ``RUNS`` runs)."""
    spec = Sweep("bench-template", CHEAP, runs=RUNS, seed=1)
    res = run_sweep(spec, tmp / "template", executor=SerialExecutor(), block=RUNS)
    return list(read_rows(res.results_csv, ROW_COLUMNS))


def workload(template: list[tuple], n_blocks: int) -> tuple[Sweep, list, list[list[tuple]]]:
    """A sweep of ``n_blocks`` one-block cells (its blocks, in order) and their rows: the
    template's rows with the cell, run number and value redrawn per block."""
    spec = Sweep("bench", CHEAP, axes={"duration": [2.0 + 0.001 * k for k in range(n_blocks)]},
                 runs=RUNS, seed=2)
    blocks = spec.blocks(RUNS)
    rng = np.random.default_rng(SEED)
    i_cell, i_run, i_value = (ROW_NAMES.index(c) for c in ("cell", "run", "value"))
    out = []
    for b in blocks:
        values = rng.lognormal(-3.0, 1.0, len(template))
        rows = []
        for row, v in zip(template, values, strict=True):
            r = list(row)
            r[i_cell], r[i_value] = b.cell.key, float(v)
            r[i_run] = b.start + int(row[i_run])
            rows.append(tuple(r))
        out.append(rows)
    return spec, blocks, out


def timed(fn, repeats: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def write_all(spec: Sweep, blocks, rows, root: Path, fmt: str) -> Store:
    if root.exists():
        shutil.rmtree(root)
    st = Store.open(spec, root, block=RUNS, block_format=fmt)
    for b, r in zip(blocks, rows, strict=True):
        st.write_block(b.id, r)
    st.flush(force=True)
    return st


def damage_and_resume(spec: Sweep, blocks, rows, root: Path, fmt: str, good: bytes) -> dict:
    """Flip a bit in block 0, cut block 1 to half, delete block 2; reopen (a resume) and
    verify every block; write the damaged ones again and finalise."""
    st = Store.open(spec, root)
    paths = [st.block_path(b.id) for b in blocks[:3]]
    raw = bytearray(paths[0].read_bytes())
    raw[len(raw) // 2] ^= 0x10
    paths[0].write_bytes(bytes(raw))
    data = paths[1].read_bytes()
    paths[1].write_bytes(data[: len(data) // 2])
    paths[2].unlink()
    st = Store.open(spec, root)
    bad = [b.id for b in blocks if not st.verify(b)]
    for b in blocks:
        if b.id in bad:
            st.write_block(b.id, rows[blocks.index(b)])
    res_csv = st.finalise(blocks, "csv")[0]
    return {"found": bad == [b.id for b in blocks[:3]], "notes": len(st.notes),
            "results_csv_identical": res_csv.read_bytes() == good}


def format_alone(path: Path, fmt: str, rows: list[tuple], flips: int) -> dict:
    """Single-bit flips of one block file, decoded without the checksum."""
    data = path.read_bytes()
    rng = np.random.default_rng(SEED + 1)
    refused = silent = unchanged = 0
    for pos in rng.integers(0, len(data) * 8, flips):
        raw = bytearray(data)
        raw[pos // 8] ^= 1 << (pos % 8)
        try:
            got = decode_block(path, bytes(raw), fmt)
        except ValueError:
            refused += 1
            continue
        if got == rows:
            unchanged += 1
        else:
            silent += 1
    return {"refused": refused, "silent": silent, "unchanged": unchanged}


def one_format(fmt: str, spec, blocks, rows, tmp: Path, repeats: int, flips: int) -> dict:
    root = tmp / f"store-{fmt}"
    write_s, st = timed(lambda: write_all(spec, blocks, rows, root, fmt), repeats)
    sizes = [st.block_path(b.id).stat().st_size for b in blocks]
    def verify_all() -> list[bool]:
        opened = Store.open(spec, root)
        return [opened.verify(b) for b in blocks]

    verify_s, ok = timed(verify_all, repeats)
    assert all(ok)
    final_s, out = timed(lambda: Store.open(spec, root).finalise(blocks, "csv"), repeats)
    res_csv = out[0]
    good = res_csv.read_bytes()
    read_csv_s, table = timed(lambda: read_table(res_csv), 1)
    res_pq = Store.open(spec, root).finalise(blocks, "parquet")[1] if fmt == "parquet" else None
    assert res_csv.read_bytes() == good
    row = {"format": fmt, "blocks": len(blocks), "rows_per_block": len(rows[0]),
           "block_bytes_mean": round(float(np.mean(sizes))), "blocks_bytes": int(sum(sizes)),
           "results_csv_bytes": res_csv.stat().st_size, "write_s": round(write_s, 3),
           "verify_s": round(verify_s, 3), "finalise_s": round(final_s, 3),
           "read_results_csv_s": round(read_csv_s, 3)}
    if res_pq is not None:
        import pyarrow.parquet as pq

        read_pq_s, t = timed(lambda: pq.read_table(res_pq), 3)
        assert t.num_rows == len(table["run"])
        row.update(results_parquet_bytes=res_pq.stat().st_size,
                   read_results_parquet_s=round(read_pq_s, 4))
    row["store_integrity"] = damage_and_resume(spec, blocks, rows, root, fmt, good)
    st = Store.open(spec, root)
    row["format_alone"] = format_alone(st.block_path(blocks[5].id), fmt, rows[5], flips)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--blocks", type=int, default=200)
    ap.add_argument("--flips", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    import pyarrow

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, numpy {np.__version__}, pyarrow {pyarrow.__version__}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        template = template_rows(tmp)
        spec, blocks, rows = workload(template, a.blocks)
        out = [one_format(fmt, spec, blocks, rows, tmp, a.repeats, a.flips)
               for fmt in ("csv", "parquet")]
    for r in out:
        print(json.dumps(r))
    c, p = out
    print(f"\n{a.blocks} blocks of {RUNS} runs ({c['rows_per_block']} rows each)")
    print("| | CSV blocks | Parquet blocks |\n|---|---|---|")
    for key, what in (("block_bytes_mean", "bytes per block"), ("blocks_bytes", "all blocks"),
                      ("write_s", "write every block (s)"), ("verify_s", "verify every block (s)"),
                      ("finalise_s", "finalise into results.csv (s)"),
                      ("results_csv_bytes", "results.csv bytes"),
                      ("read_results_csv_s", "read_table(results.csv) (s)")):
        print(f"| {what} | {c[key]:,} | {p[key]:,} |")
    print(f"| results.parquet (format='parquet') bytes; read (s) | | "
          f"{p['results_parquet_bytes']:,}; {p['read_results_parquet_s']} |")
    for r in out:
        s, f = r["store_integrity"], r["format_alone"]
        print(f"{r['format']}: flipped bit, cut, deleted block found by the store: {s['found']} "
              f"(results.csv identical after: {s['results_csv_identical']}); {a.flips} single "
              f"bit flips decoded without the checksum: {f['refused']} refused, {f['silent']} "
              f"silently other values, {f['unchanged']} no change")


if __name__ == "__main__":
    main()
