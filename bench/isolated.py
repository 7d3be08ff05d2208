"""Run one benchmark configuration in a fresh process (so its peak RSS is its own) and parse its JSON line."""
from __future__ import annotations

import json
import subprocess
import sys

# Memory layouts the benches compare: NCHW throughout, channels-last encoders (the model default), all.
LAYOUTS = ("nchw", "encoders", "all")


def run_isolated(cmd: list[str], ident: dict) -> dict:
    res = subprocess.run(cmd, capture_output=True, text=True)
    row = json.loads(res.stdout.strip().splitlines()[-1]) if res.returncode == 0 else {**ident, "error": res.stderr[-500:]}
    print(json.dumps(row), file=sys.stderr, flush=True)
    return row
