#!/usr/bin/env python3
"""Makes tests/data/runner-results.tar.zst, the stored results directory of RunnerRenderTest.cpp,
from a real occnl-bench results directory (the cpu-small run of Tables I-III, 3 seeds, 2026-12-22):
the files the report and the leaderboard read (occnl-bench.json, rows.json, each run's
result.json, seconds and config.yaml, and its train/log.json without the per-epoch records), one
run's result.json left out (so that a row shows a missing seed), and two leaderboard entries made
from the in-tree runs' results in the entry format (a method with every setting and seed, and
predictions with a single seed on two settings), so that every part of the page is drawn.

    make_results_fixture.py RESULTS_DIR OUT.tar.zst
"""
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile

T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776}  # t(0.975, n - 1)
SETTINGS = [("asym-50", "II"), ("asym-70", "II"), ("asym-90", "II"),
            ("trail-mild", "III"), ("trail-moderate", "III"), ("trail-severe", "III")]
LEFT_OUT = "II/asym-70/agce"


def seed_set(results, ids):
    runs = [json.load(open(os.path.join(results, "runs", i, "result.json"))) for i in ids]
    def half(xs):
        return None if len(xs) < 2 else T95[len(xs) - 1] * statistics.stdev(xs) / len(xs) ** 0.5
    ious = [r["iou"] for r in runs]
    mious = [r["miou"] for r in runs]
    classes = {}
    for c in range(1, 20):
        vals = [r["class_iou"][c]["iou"] for r in runs]
        classes[runs[0]["class_iou"][c]["name"]] = statistics.fmean(vals)
    return {"iou": statistics.fmean(ious), "miou": statistics.fmean(mious), "classes": classes,
            "seeds": [{"seed": r["seed"], "iou": r["iou"], "miou": r["miou"], "run_id": r["run_id"]}
                      for r in runs],
            "iou_half_width": half(ious), "miou_half_width": half(mious)}


def entry(name, kind, settings, profile, pack_id):
    return {"format": "occnl-leaderboard-entry", "name": name, "author": "fixture", "kind": kind,
            "profile": profile, "pack_id": pack_id,
            "tool": {"version": "0.1.0", "commit": "f3696d66d420"}, "device": "cpu",
            "submitted": "2026-12-22T09:00:00Z", "settings": settings}


def main():
    results, out = sys.argv[1:3]
    rows = json.load(open(os.path.join(results, "rows.json")))
    files = {}
    def add(rel, data):
        files[rel] = data if isinstance(data, bytes) else data.encode()
    for f in ("occnl-bench.json", "rows.json"):
        add(f, open(os.path.join(results, f), "rb").read())
    left_out = {v for k, v in rows.items() if k.startswith(LEFT_OUT + "/seed-")}
    left_out = {sorted(left_out)[0]}
    for run in sorted(os.listdir(os.path.join(results, "runs"))):
        d = os.path.join(results, "runs", run)
        for f in ("seconds", "config.yaml") + (() if run in left_out else ("result.json",)):
            add("runs/%s/%s" % (run, f), open(os.path.join(d, f), "rb").read())
        log = json.load(open(os.path.join(d, "train", "log.json")))
        log["epochs"] = log["epochs"][-1:]
        add("runs/%s/train/log.json" % run, json.dumps(log, indent=1) + "\n")
    ids = lambda key: sorted(v for k, v in rows.items() if k.startswith(key + "/seed-"))
    first = json.load(open(os.path.join(results, "runs", ids("II/asym-50/sntd")[0], "result.json")))
    profile, pack_id = first["profile"], first["pack_id"]
    method = {v: seed_set(results, ids("%s/%s/sntd" % (t, v))) for v, t in SETTINGS}
    preds = {v: seed_set(results, ids("%s/%s/jal" % (t, v))[:1]) for v, t in SETTINGS[::3]}
    add("leaderboard/entries/fixture-method.json",
        json.dumps(entry("fixture-method", "method", method, profile, pack_id), indent=1) + "\n")
    add("leaderboard/entries/fixture-predictions.json",
        json.dumps(entry("fixture-predictions", "predictions", preds, profile, pack_id), indent=1) + "\n")
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=tarfile.PAX_FORMAT) as tar:
        for rel in sorted(files):
            info = tarfile.TarInfo("results/" + rel)
            info.size, info.mtime, info.mode = len(files[rel]), 0, 0o644
            tar.addfile(info, io.BytesIO(files[rel]))
    with open(out, "wb") as f:
        f.write(subprocess.run(["zstd", "-19", "-q", "-c"], input=buf.getvalue(),
                               stdout=subprocess.PIPE, check=True).stdout)


main()
