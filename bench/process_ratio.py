#!/usr/bin/env python3
"""Whole processes side by side: `multirig composite` of a render folder's shot against OpenEXR's
CompositeDeepScanLine flattening the same four deep inputs, each in its own process
(bench/cdsl_flatten_bench, what a farm task running OpenEXR's own tool would cost).

    /usr/bin/python3 bench/process_ratio.py BUILD SHOT.json RENDER_DIR [--threads 1,2] [--runs 5]

SHOT.json names RENDER_DIR's fg/bg .left/.right .exr (multirig bench writes one:
SCRATCH/<scene>/frame-auto.shot.json). Runs alternate, so load falls on both alike; prints the
median wall seconds of each and the ratio composite / CompositeDeepScanLine per thread count.

With --against OLD_CLI, the yardstick is another multirig CLI instead (an older commit's
`multirig` binary) running the same `composite SHOT.json --threads T`: A/B pairs, each pair in
turn new then old, the ratio of the medians and the median of the pairs' ratios, and each one's
median CPU time and peak RSS (RENDER_DIR is then not read). --fifo (root) runs each measured
process at real-time priority, so that a shared machine's other work waits while it runs: the
figures are then those of a quiet machine (each process is stopped after 120 s).
"""

import argparse
import os
import signal
import statistics
import subprocess
import tempfile
import time


FIFO = False  # --fifo: each measured process at SCHED_FIFO priority 1, this one at 2


def as_fifo():
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))


def on_alarm(signum, frame):
    raise TimeoutError("a measured process ran over 120 s")


def timed(cmd):
    """Wall seconds, peak RSS (MiB) and CPU seconds (user + system) of one whole process."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         preexec_fn=as_fifo if FIFO else None)
    signal.alarm(120)  # a real-time process that never ends would hold its cores: this one,
    try:               # at a higher priority, ends it
        _, status, usage = os.wait4(p.pid, 0)
    except TimeoutError:
        p.kill()
        raise
    finally:
        signal.alarm(0)
    seconds = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit status {status}")
    # ru_maxrss is in KiB on Linux
    return seconds, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def against_cli(a, threads):
    new = [os.path.join(a.build, "multirig"), "composite", a.shot, "--threads", str(threads)]
    old = [a.against, "composite", a.shot, "--threads", str(threads)]
    pairs = []
    for _ in range(a.runs):
        pairs.append((timed(new), timed(old)))
    tn = statistics.median(p[0][0] for p in pairs)
    to = statistics.median(p[1][0] for p in pairs)
    ratio = statistics.median(p[0][0] / p[1][0] for p in pairs)
    mn = statistics.median(p[0][1] for p in pairs)
    mo = statistics.median(p[1][1] for p in pairs)
    cn = statistics.median(p[0][2] for p in pairs)
    co = statistics.median(p[1][2] for p in pairs)
    load = os.getloadavg()[0]
    print(f"threads {threads}: new {tn:.3f} s, old {to:.3f} s, ratio of medians {tn / to:.3f}, "
          f"median of pair ratios {ratio:.3f}; CPU new {cn:.3f} s, old {co:.3f} s "
          f"({cn / co:.3f}); peak RSS new {mn:.1f} MiB, old {mo:.1f} MiB "
          f"({a.runs} pairs, load average {load:.2f} at the end)")


def against_cdsl(a, threads, scratch):
    inputs = [os.path.join(a.renders, f"{rig}.{eye}.exr") for rig in ("fg", "bg")
              for eye in ("left", "right")]
    composite = [os.path.join(a.build, "multirig"), "composite", a.shot,
                 "--threads", str(threads)]
    cdsl = [[os.path.join(a.build, "bench", "cdsl_flatten_bench"),
             os.path.join(scratch, f"cdsl{k}.exr"), path, f"--threads={threads}"]
            for k, path in enumerate(inputs)]
    ours, theirs = [], []
    for _ in range(a.runs):
        ours.append(timed(composite)[0])
        theirs.append(sum(timed(c)[0] for c in cdsl))
    mo, mt = statistics.median(ours), statistics.median(theirs)
    print(f"threads {threads}: multirig composite {mo:.3f} s, "
          f"CompositeDeepScanLine x4 processes {mt:.3f} s, ratio {mo / mt:.2f} "
          f"(median of {a.runs})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("shot")
    ap.add_argument("renders", nargs="?", default="")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--against", default="", help="another multirig CLI: A/B pairs against it")
    ap.add_argument("--fifo", action="store_true",
                    help="run each measured process at SCHED_FIFO priority 1 (root): on a shared "
                         "machine the other processes then do not share its cores while it runs")
    a = ap.parse_args()
    signal.signal(signal.SIGALRM, on_alarm)
    if a.fifo:
        global FIFO
        FIFO = True
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(2))
    if not a.against and not a.renders:
        ap.error("RENDER_DIR is needed unless --against is given")
    with tempfile.TemporaryDirectory() as scratch:
        for threads in (int(t) for t in a.threads.split(",")):
            if a.against:
                against_cli(a, threads)
            else:
                against_cdsl(a, threads, scratch)


if __name__ == "__main__":
    main()
