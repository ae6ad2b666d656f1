#!/usr/bin/env python3
"""The overhead of a Python multirig.composite() call against the CLI, on castle (one run, the
two side by side, so that the machine's load affects both alike).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [BUILD] [WORK] [--size WxH]

Renders castle once into WORK (default /tmp/multirig-python-bench) with the CLI, then alternates
N times: `multirig composite shot.json --threads T` (a process) and multirig.composite(shot,
threads=T) in this process (the call alone), plus whole `python3 -c "import multirig; ..."`
processes with and without multirig.set_openexr_threads(T) (the CLI sizes OpenEXR's pool so),
and, for scale, the cost of starting each process alone (`multirig --version`, `import multirig`).
Prints the median seconds of each and the ratios to the CLI composite.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import multirig


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build", nargs="?", default="build")
    ap.add_argument("work", nargs="?", default="/tmp/multirig-python-bench")
    ap.add_argument("--size", default="1024x429")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    cli = os.path.join(a.build, "multirig")
    renders = os.path.join(a.work, a.size, "renders")
    if not os.path.exists(os.path.join(renders, "bg.right.exr")):
        subprocess.run([cli, "render", "--scene", "castle", "--size", a.size, "-o", renders],
                       check=True)
    shot_path = os.path.join(a.work, a.size, "shot.json")
    with open(shot_path, "w") as f:
        json.dump({"rigs": [{"name": n, "interaxial": b, "convergence": zc,
                             "left": f"renders/{n}.left.exr", "right": f"renders/{n}.right.exr"}
                            for n, b, zc in (("fg", 0.2, 10.0), ("bg", 1.0, 30.0))],
                   "blends": [{"start": 20.0, "end": 60.0}],
                   "output": {"left": "left.exr", "right": "right.exr", "preview": "preview"}}, f)
    shot = multirig.Shot.load(shot_path)
    threads = str(a.threads)
    env = dict(os.environ)
    multirig.set_openexr_threads(a.threads)  # this script is the application, as the CLI is
    call = f"multirig.composite(sys.argv[1], threads={a.threads})"
    py_process = [sys.executable, "-c", f"import multirig, sys; "
                  f"multirig.set_openexr_threads({a.threads}); {call}", shot_path]
    py_no_pool = [sys.executable, "-c", f"import multirig, sys; {call}", shot_path]
    runs = {"cli": [], "python call": [], "python process": [], "process, no pool": [],
            "cli --version": [], "python import": []}
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    for _ in range(a.runs):
        runs["cli"].append(timed(lambda: subprocess.run(
            [cli, "composite", shot_path, "--threads", threads], check=True, capture_output=True)))
        runs["python call"].append(timed(lambda: multirig.composite(shot, threads=a.threads)))
        runs["python process"].append(timed(lambda: subprocess.run(
            py_process, check=True, capture_output=True, env=env)))
        runs["process, no pool"].append(timed(lambda: subprocess.run(
            py_no_pool, check=True, capture_output=True, env=env)))
        # What starting each process costs by itself, with no composite.
        runs["cli --version"].append(timed(lambda: subprocess.run(
            [cli, "--version"], check=True, capture_output=True)))
        runs["python import"].append(timed(lambda: subprocess.run(
            [sys.executable, "-c", "import multirig"], check=True, capture_output=True, env=env)))
    base = statistics.median(runs["cli"])
    print(f"castle {a.size}, threads {a.threads}, median of {a.runs} interleaved runs")
    for name, t in runs.items():
        m = statistics.median(t)
        print(f"  {name:16s} {m:7.3f} s  ratio {m / base:5.3f}  (all: "
              f"{', '.join(f'{x:.3f}' for x in t)})")
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
