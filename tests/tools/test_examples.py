"""The examples run offline, end to end, as a user would start them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_create_agent_drives_tools(tmp_path: Path) -> None:
    trace = tmp_path / "trace.jsonl"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "create_agent_drives_tools.py"), "--features", "hashing",
         "--size", "112", "--trace", str(trace)],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    out = proc.stdout
    for tool in ("look_around", "describe_map", "navigate_to_object", "pickup", "put"):
        assert f"[{tool} success]" in out, out
    assert "[assistant] Done:" in out
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert {r["event"] for r in records} >= {"start", "step", "tool"}
