#!/usr/bin/env python3
"""Prints the paper-vs-qtune comparison tables of docs/reproduction.md (Markdown) from qtune's JSON output.

Usage: python3 scripts/reproduction_tables.py [path/to/qtune]  (default build/cli/qtune; from the repository root;
needs python3, which the build does not)
Every number comes from a fresh `qtune evaluate/sweep --format json` run of a published parameter set; the paper's
values come from data/published/ through the same JSON ("published" key).
"""
import json
import subprocess
import sys

QTUNE = sys.argv[1] if len(sys.argv) > 1 else "build/cli/qtune"


def run(*args):
    out = subprocess.run([QTUNE, *args, "--format", "json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def flatten(j, prefix=""):
    for k, v in j.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from flatten(v, path)
        elif v is None or isinstance(v, (int, float)) and not isinstance(v, bool):
            yield path, v


def lookup(j, path):
    for k in path.split("."):
        if not isinstance(j, dict) or k not in j:
            return "missing"
        j = j[k]
    return j


def fmt(v):
    if v is None:
        return "null"
    if v == "missing":
        return "n/a"
    return f"{v:.6g}"


def table(title, doc, keys=None):
    paper = doc.get("published", {})
    rows = [(p, v) for p, v in flatten(paper) if keys is None or p in keys]
    print(f"\n#### {title}\n")
    print("| quantity | paper | qtune | deviation |")
    print("|---|---:|---:|---:|")
    for path, pv in rows:
        qv = lookup(doc, path)
        dev = ""
        if isinstance(pv, (int, float)) and isinstance(qv, (int, float)) and pv != 0:
            dev = f"{100.0 * (qv - pv) / abs(pv):+.2f} %"
        elif isinstance(pv, (int, float)) and isinstance(qv, (int, float)):
            dev = f"{qv - pv:+.3g} (abs)"
        print(f"| {path} | {fmt(pv)} | {fmt(qv)} | {dev} |")
        # qtune compares Table 9's recovery time with its own on the paper's 0.01 s output grid; the
        # continuous-time one is shown beside it.
        if path == "recovery_time_output_grid" and "recovery_time" in doc:
            cv = doc["recovery_time"]
            cdev = f"{100.0 * (cv - pv) / abs(pv):+.2f} %" if isinstance(cv, (int, float)) and pv else ""
            print(f"| recovery_time in continuous time | {fmt(pv)} | {fmt(cv)} | {cdev} |")


for scenario, label in [("s1", "Table 7 (S1, 10 s)"), ("d1", "Tables 8, A5, A6 (D1, 35 s)"), ("d2", "Table 9 (D2)")]:
    for params in ["pid-baseline", "pid-pso", "lqr-pso", "hinf-pso", "smc-pso"]:
        controller = params.split("-")[0]
        doc = run("evaluate", "--controller", controller, "--params", params, "--scenario", scenario)
        if "published" in doc:
            table(f"{label}: {params}", doc)
for params in ["pid-pso", "lqr-pso", "hinf-pso", "smc-pso"]:
    doc = run("sweep", "--controller", params.split("-")[0], "--params", params, "--quiet")
    table(f"Table 10 (D3): {params}", doc)
