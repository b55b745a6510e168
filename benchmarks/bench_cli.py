"""CLI start-up: wall time of quick commands in fresh processes, and where the imports go.

Each command runs as a user runs it (``python -m wectune ...`` in a new process), with numba's
compile cache warm (one untimed run first). ``--baseline-src DIR`` runs the same commands
against another source tree (e.g. a checkout of an earlier commit, ``DIR/src``) interleaved
with this one, so both see the same machine load; ratios are baseline / this.

For the last run of each command, ``python -X importtime`` gives the cumulative import time
of the heaviest top-level packages.

Usage: ``python benchmarks/bench_cli.py [--repeats N] [--baseline-src DIR]``. Prints JSON.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEBRIDES = (ROOT.parent / "shared" / "data" / "real-waves" / "hebtools-datawell-hebrides-2005")
TARGET_S = 1.5


def commands() -> dict[str, list[str]]:
    raw = sorted(HEBRIDES.glob("*.raw"))[0]
    return {
        "version": ["version"],
        "spectrum_S1_json": ["spectrum", "builtin:S1", "--json"],
        "simulate_file_json": ["simulate", str(raw), "--estimator", "ekf", "--controller",
                               "passive", "--json"],
    }


def run(args: list[str], src: Path | None, importtime: bool = False) -> tuple[float, str]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    cmd = [sys.executable] + (["-X", "importtime"] if importtime else []) + ["-m", "wectune"]
    start = time.perf_counter()
    out = subprocess.run(cmd + args, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({out.returncode}): {out.stderr[-2000:]}")
    return wall, out.stderr


def heaviest_imports(stderr: str, n: int = 12) -> dict[str, float]:
    """Cumulative import time (ms) of the top-level packages, heaviest first."""
    totals: dict[str, float] = {}
    for line in stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \| (\s*)(\S+)", line)
        if not m:
            continue
        cumulative_us, indent, name = int(m.group(1)), m.group(2), m.group(3)
        if len(indent) <= 1:  # imported at the top level of the command
            root = name.split(".")[0] if not name.startswith("wectune") else name
            totals[root] = totals.get(root, 0.0) + cumulative_us / 1e3
    return dict(sorted(totals.items(), key=lambda kv: -kv[1])[:n])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--baseline-src", type=Path, default=None,
                        help="source tree (its src/) of the baseline to compare with")
    args = parser.parse_args()
    trees = {"this": ROOT / "src"}
    if args.baseline_src is not None:
        trees["baseline"] = args.baseline_src
    cmds = commands()
    walls = {t: {k: [] for k in cmds} for t in trees}
    for tree, src in trees.items():
        for argv in cmds.values():
            run(argv, src)  # warm numba's compile cache for this tree
    for _ in range(args.repeats):
        for key, argv in cmds.items():
            for tree, src in trees.items():
                walls[tree][key].append(run(argv, src)[0])
    out: dict = {"repeats": args.repeats, "load_average_1min": os.getloadavg()[0],
                 "target_wall_s": TARGET_S}
    for tree, src in trees.items():
        entry = {}
        for key, argv in cmds.items():
            _, stderr = run(argv, src, importtime=True)
            entry[key] = {"wall_s_median": statistics.median(walls[tree][key]),
                          "wall_s_all": [round(w, 3) for w in walls[tree][key]],
                          "heaviest_imports_ms": heaviest_imports(stderr)}
        out[tree] = entry
    if "baseline" in trees:
        out["baseline_over_this"] = {
            k: out["baseline"][k]["wall_s_median"] / out["this"][k]["wall_s_median"]
            for k in cmds}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
