"""Every skip of ``tests/test_bad_inputs.py`` for missing real data names
``DUALARC_SHARED_DATA`` and is reported at its own test (issue 21, item 5)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_missing_data_skips_name_the_variable_at_their_own_test(tmp_path):
    env = dict(os.environ, DUALARC_SHARED_DATA=str(tmp_path / "nowhere"))
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-n", "0", "-rs", "-p", "no:cacheprovider",
         "tests/test_bad_inputs.py", "-k", "real or ulog"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300).stdout
    skips = re.findall(r"SKIPPED \[\d+\] (\S+?):(\d+): (.*)", out)
    assert len(skips) == 5, out
    lines = (ROOT / "tests" / "test_bad_inputs.py").read_text().splitlines()
    for where, line, reason in skips:
        assert where.endswith("test_bad_inputs.py"), (where, reason)
        assert "DUALARC_SHARED_DATA" in reason and "nowhere" in reason, reason
        # the test's own first line: its decorator (the skip mark) or its def
        k = int(line) - 1
        while lines[k].startswith("@"):
            k += 1
        assert lines[k].startswith("def test_"), (line, lines[int(line) - 1])
