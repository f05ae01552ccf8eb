"""The web app's unit tests (Vitest, Angular 21's runner, in jsdom) run under pytest, so that
CI, which reads pytest's closing line, counts them: this test fails with the names of the
failing Vitest tests and prints ``N passed, N failed`` for the suite.

Outside ``make test`` a workspace without node_modules skips it (``make frontend`` installs
them); with ``SKETCH2CLOTH_REQUIRE_BROWSER=1``, as ``make test`` sets, it fails instead.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

FRONTEND = Path(__file__).resolve().parents[2] / "frontend"
NG = FRONTEND / "node_modules" / ".bin" / "ng"
TIMEOUT_S = 300


def test_vitest_suite(tmp_path: Path) -> None:
    if not NG.exists():
        reason = f"the web app's packages are not installed ({NG} is missing): run `make frontend`"
        if os.environ.get("SKETCH2CLOTH_REQUIRE_BROWSER") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    report = tmp_path / "vitest.json"
    result = subprocess.run(
        [str(NG), "test", "--watch=false", "--reporters=json", f"--output-file={report}"],
        cwd=FRONTEND, env={**os.environ, "NG_CLI_ANALYTICS": "false"},
        capture_output=True, text=True, timeout=TIMEOUT_S,
    )
    output = (result.stdout + result.stderr)[-4000:]
    assert report.is_file(), f"Vitest wrote no report (exit {result.returncode}):\n{output}"
    tests = [test for suite in json.loads(report.read_text())["testResults"]
             for test in suite["assertionResults"]]
    failed = [test for test in tests if test["status"] == "failed"]
    passed = sum(test["status"] == "passed" for test in tests)
    print(f"Vitest: {passed} passed, {len(failed)} failed")
    details = "\n".join(f"- {test['fullName']}: {(test['failureMessages'] or [''])[0][:500]}"
                        for test in failed)
    assert not failed, f"{passed} passed, {len(failed)} failed:\n{details}"
    assert tests, f"Vitest ran no test:\n{output}"
    assert result.returncode == 0, f"Vitest exited {result.returncode}:\n{output}"
