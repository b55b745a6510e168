"""Time to open the study's report.html in headless Chromium (DevTools protocol on a pipe).

Default: runs `wectune study` on the shipped reference study into a temporary folder (the
per-record cache makes a second run quick) and opens its report; or give report files.
For each report: the first load in a fresh browser (cold), the median of the next loads
(warm), both from navigation to the load event, and the time to draw every interactive plot
after it (``wectuneDrawAll()``, which compiles plotly.js on first use). The baseline, in the
same run, is the same report without its interactive plots (plotly.js and the plot data
removed): what the interactivity costs.

    python benchmarks/bench_report_open.py [REPORT.html ...] [--repeats N]
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from tests.study.browser import Browser, find_chromium  # noqa: E402

DRAW_ALL = """
(async () => { const t0 = performance.now();
  if (window.wectuneDrawAll) { await window.wectuneDrawAll(); }
  return performance.now() - t0; })()
"""


def measure(chromium: str, path: Path, repeats: int, profile: Path) -> dict:
    with Browser(chromium, profile) as b:
        loads = [b.open(path.as_uri()) for _ in range(repeats + 1)]
        draw_ms = b.evaluate(DRAW_ALL)
        errors = b.console_errors()
    return {"bytes": path.stat().st_size, "load_cold_s": round(loads[0], 3),
            "load_warm_median_s": round(statistics.median(loads[1:]), 3),
            "load_warm_all_s": [round(x, 3) for x in loads[1:]],
            "draw_all_plots_s": round(draw_ms / 1e3, 3), "console_errors": len(errors)}


def static_copy(path: Path, folder: Path) -> Path:
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"<script type='text/plain' id='plotly-js'>.*?</script>", "", text, flags=re.S)
    text = re.sub(r"<script type='application/json' class='plot-spec'>.*?</script>", "", text,
                  flags=re.S)
    text = re.sub(r"<script>.*?</script>", "", text, flags=re.S)
    out = folder / f"{path.stem}-static.html"
    out.write_text(text, encoding="utf-8")
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("reports", nargs="*", type=Path)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    chromium = find_chromium()
    if chromium is None:
        print(json.dumps({"error": "Chromium not installed (apt-get install chromium)"}))
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        reports = list(args.reports)
        if not reports:
            subprocess.run([sys.executable, "-m", "wectune", "study", "--out",
                            str(tmp / "study"), "--no-progress"], check=True,
                           stdout=subprocess.DEVNULL)
            reports = [tmp / "study" / "report.html"]
        results = []
        for i, report in enumerate(reports):
            static = static_copy(report, tmp)
            # interleaved: the interactive report, then its static copy, each in a fresh browser
            inter = measure(chromium, report, args.repeats, tmp / f"p{i}a")
            base = measure(chromium, static, args.repeats, tmp / f"p{i}b")
            results.append({"report": str(report), "interactive": inter, "static": base,
                            "warm_ratio_interactive_over_static": round(
                                inter["load_warm_median_s"] / base["load_warm_median_s"], 2)})
    print(json.dumps({"benchmark": "report_open", "chromium": chromium, "results": results},
                     indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
