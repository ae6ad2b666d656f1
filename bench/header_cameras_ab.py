"""Interleaved A/B of one castle frame (2048x858, 1 thread): A a build without header cameras,
B this one with the shot's rig values typed (read and checked) and without them (read and
used). Run in a folder holding A-multirig, B-multirig, castle/ (B's renders), typed.json and
untyped.json (docs/benchmarks.md, "Cameras from the renders")."""
import subprocess, time, statistics, json
runs = {"A main typed": ["./A-multirig", "composite", "typed.json", "--threads", "1"],
        "B branch typed": ["./B-multirig", "composite", "typed.json", "--threads", "1"],
        "B branch untyped": ["./B-multirig", "composite", "untyped.json", "--threads", "1"]}
t = {k: [] for k in runs}
for r in range(7):
    for k, cmd in runs.items():
        t0 = time.perf_counter(); subprocess.run(cmd, check=True, capture_output=True); t[k].append(time.perf_counter() - t0)
for k, v in t.items():
    print(f"{k}: median {statistics.median(v):.3f} s, min {min(v):.3f} s, all {' '.join(f'{x:.3f}' for x in v)}")
