"""Constraint-aware PTO laws vs the paper's on the Hebrides records (known force, 500 kN).

For every 30-minute Datawell record of ../shared/data/real-waves/hebtools-datawell-hebrides-2005
and every estimator (EKF, FLL, the paper's offline HHT, the causal online HHT, and the offline
HHT with mode-mixing mitigation when asked for) × controller (the paper's passive and
reactive, the constraint-aware and smooth-saturation laws), the per-record pipeline
(:func:`wectune.pipeline.run_record`) gives the absorbed power, the PTO rating, the largest
force and excursion and the stroke exceedance; the script prints their means over the records
as JSON (and, with --per-record, every record's numbers). The excursion limit is the body's
draught (4 m); the force limit 500 kN (``--fmax``).

    PYTHONPATH=src python benchmarks/laws_hebrides.py [--records N] [--fmax 5e5] \
        [--estimators ekf,fll,hht,hht-online,hht-online:sift=mask] \
        [--hht-sift plain,mask,ensemble,ceemdan] [--out F.json]
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
HEBRIDES = REPO.parent / "shared" / "data" / "real-waves" / "hebtools-datawell-hebrides-2005"
CONTROLLERS = ("passive", "reactive", "passive-opt", "reactive-opt", "reactive-total",
               "reactive-soft")
METRICS = ("cwr", "mean_power_W", "p2a", "max_force_N", "max_excursion_m",
           "stroke_exceedance_fraction")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=48)
    ap.add_argument("--fmax", type=float, default=5e5)
    ap.add_argument("--estimators", default="ekf,fll,hht,hht-online")
    ap.add_argument("--hht-sift", default="plain",
                    help="comma-separated sift variants of the offline HHT (plain, mask, "
                         "ensemble, ceemdan)")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--per-record", action="store_true")
    ap.add_argument("--bound", action="store_true",
                    help="also the constrained optimum of each record (wectune.bound): at Fmax "
                         "(2 Fmax for the paper's RC), and at Fmax with |x| <= 4 m; each "
                         "method's mean fraction of them")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()

    from wectune.pipeline import CaseSet, ConstraintSpec, load_context, run_record
    from wectune.pipeline.cases import estimator_spec, parse_param
    from wectune.waves import load_record

    files = sorted(p for p in HEBRIDES.iterdir() if p.suffix == ".raw")[:args.records]
    estimators = []
    for entry in args.estimators.split(","):
        # "method" or "method:key=value:key=value" (e.g. hht:sift=mask); a method ending in
        # "@observed" runs in the causal closed loop on the observer's force estimate
        method, *kvs = entry.split(":")
        info = "known"
        if method.endswith("@observed"):
            method, info = method[:-len("@observed")], "observed"
        params = dict(parse_param(kv) for kv in kvs)
        if method == "hht" and not params:
            for sift in args.hht_sift.split(","):
                p = {} if sift == "plain" else {"sift": sift}
                estimators.append(estimator_spec("hht", name="HHT" + ("" if sift == "plain"
                                                                      else f"-{sift}"),
                                                 params=p))
            continue
        label = method.upper() + "".join(f"-{v}" for v in params.values())
        label += "-observed" if info == "observed" else ""
        estimators.append(estimator_spec(method, name=label, params=params, information=info))
    controllers = tuple(args.controllers.split(","))
    cases = CaseSet(tuple(estimators), controllers,
                    (ConstraintSpec("limit", args.fmax),))
    ctx = load_context()
    rows = []
    t0 = time.perf_counter()
    bounds = {}
    for path in files:
        rec = load_record(str(path))
        res = run_record(rec, cases, ctx)
        if args.bound:
            from wectune.bound import BoundConfig, constrained_optimum
            from wectune.pipeline.record import record_force

            fe = record_force(rec, ctx)
            bounds[path.name] = {
                name: float(constrained_optimum(fe, ctx.db, cfg)["mean_power_W"])
                for name, cfg in (("force", BoundConfig(fmax_N=args.fmax)),
                                  ("force_2fmax", BoundConfig(fmax_N=2 * args.fmax)),
                                  ("force_stroke", BoundConfig(fmax_N=args.fmax,
                                                               xmax_m=4.0)))}
        ds = res.dataset
        for e in ds["estimator"].values:
            for c in ds["controller"].values:
                one = ds.sel(estimator=e, controller=c, constraint="limit")
                row = {"record": path.name, "estimator": str(e), "controller": str(c),
                       "status": str(one["status"].item())}
                for k in METRICS:
                    row[k] = float(one[k].item())
                rows.append(row)
    elapsed = time.perf_counter() - t0
    summary = {}
    for e in [s.name for s in estimators]:
        for c in controllers:
            sel = [r for r in rows if r["estimator"] == e and r["controller"] == c
                   and r["status"] == "ok"]
            key = f"{e}/{c}"
            summary[key] = {"n": len(sel)}
            for k in METRICS:
                v = np.array([r[k] for r in sel])
                summary[key][f"mean_{k}"] = float(np.mean(v)) if v.size else math.nan
            v = np.array([r["max_excursion_m"] for r in sel])
            summary[key]["n_records_beyond_draught"] = int(np.count_nonzero(v > 4.0))
            if bounds:
                # the paper's RC may reach 2 Fmax: it is compared with the bound at 2 Fmax
                limit = "force_2fmax" if c == "reactive" else "force"
                for name, b in (("bound", limit), ("bound_force_stroke", "force_stroke")):
                    f = np.array([r["mean_power_W"] / bounds[r["record"]][b] for r in sel])
                    summary[key][f"mean_fraction_of_{name}"] = float(np.mean(f))
    out = {"fmax_N": args.fmax, "xmax_m": 4.0, "n_records": len(files),
           "elapsed_s": elapsed, "summary": summary}
    if args.per_record:
        out["records"] = rows
        if bounds:
            out["bounds_W"] = bounds
    text = json.dumps(out, indent=1)
    if args.out:
        Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
