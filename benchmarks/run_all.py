"""Run every benchmark script of this folder in turn (``make bench``) and print their JSON.

Each ``bench_*.py`` runs with its own defaults in a fresh process; a script that fails is
reported and the others still run. The figures recorded in README.md come from these scripts
(some with the options given there).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def main() -> int:
    here = Path(__file__).resolve().parent
    failed = []
    for script in sorted(here.glob("bench_*.py")):
        print(f"# {script.name}", flush=True)
        out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
        if out.returncode != 0:
            failed.append(script.name)
            print(json.dumps({"script": script.name, "returncode": out.returncode,
                              "stderr": out.stderr[-2000:]}, indent=2), flush=True)
        else:
            print(out.stdout, flush=True)
    if failed:
        print(f"# failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
