#!/usr/bin/env python3
"""Whole processes side by side: `multirig composite` of a render folder's shot against OpenEXR's
CompositeDeepScanLine flattening the same four deep inputs, each in its own process
(bench/cdsl_flatten_bench, what a farm task running OpenEXR's own tool would cost).

    /usr/bin/python3 bench/process_ratio.py BUILD SHOT.json RENDER_DIR [--threads 1,2] [--runs 5]

SHOT.json names RENDER_DIR's fg/bg .left/.right .exr (multirig bench writes one:
SCRATCH/<scene>/frame-auto.shot.json). Runs alternate, so load falls on both alike; prints the
median wall seconds of each and the ratio composite / CompositeDeepScanLine per thread count.
"""

import argparse
import os
import statistics
import subprocess
import tempfile
import time


def timed(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("shot")
    ap.add_argument("renders")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    inputs = [os.path.join(a.renders, f"{rig}.{eye}.exr") for rig in ("fg", "bg")
              for eye in ("left", "right")]
    with tempfile.TemporaryDirectory() as scratch:
        for threads in (int(t) for t in a.threads.split(",")):
            composite = [os.path.join(a.build, "multirig"), "composite", a.shot,
                         "--threads", str(threads)]
            cdsl = [[os.path.join(a.build, "bench", "cdsl_flatten_bench"),
                     os.path.join(scratch, f"cdsl{k}.exr"), path, f"--threads={threads}"]
                    for k, path in enumerate(inputs)]
            ours, theirs = [], []
            for _ in range(a.runs):
                ours.append(timed(composite))
                theirs.append(sum(timed(c) for c in cdsl))
            mo, mt = statistics.median(ours), statistics.median(theirs)
            print(f"threads {threads}: multirig composite {mo:.3f} s, "
                  f"CompositeDeepScanLine x4 processes {mt:.3f} s, ratio {mo / mt:.2f} "
                  f"(median of {a.runs})")


if __name__ == "__main__":
    main()
