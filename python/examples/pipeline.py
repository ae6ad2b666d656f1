#!/usr/bin/env python3
"""A shot-setup script as a pipeline TD writes one: build a shot from a dict, validate it, check
its parallax, composite a frame range with a progress bar, and print a table of statistics.

    multirig render --scene castle -o RENDERS          # deep renders of two rigs
    PYTHONPATH=build/python python3 python/examples/pipeline.py RENDERS OUT --frames 1001-1003

The renders hold one frame; the frame range shows the frame-numbered outputs (####) a farm
would write for a sequence.
"""

import argparse
import os
import sys

import multirig

try:
    from tqdm import tqdm
except ImportError:  # tqdm is optional (Debian: python3-tqdm); a plain bar otherwise
    tqdm = None


def castle_shot(renders, out):
    """The two rigs of `multirig render --scene castle`, blended over [20, 60)."""
    rigs = []
    for name, interaxial, convergence in (("fg", 0.2, 10.0), ("bg", 1.0, 30.0)):
        rigs.append({"name": name, "interaxial": interaxial, "convergence": convergence,
                     "left": os.path.join(renders, f"{name}.left.exr"),
                     "right": os.path.join(renders, f"{name}.right.exr")})
    return {
        "rigs": rigs,
        "blends": [{"start": 20.0, "end": 60.0, "shape": "bezier"}],
        "output": {"left": os.path.join(out, "left.####.exr"),
                   "right": os.path.join(out, "right.####.exr"),
                   "preview": os.path.join(out, "preview.####")},
    }


class Progress:
    """progress(frame, rows_done, rows_total) for composite(): one bar over all frames."""

    def __init__(self, frames):
        self.frames, self.done = len(frames), 0.0
        self.bar = tqdm(total=self.frames, unit="frame", file=sys.stderr) if tqdm else None

    def __call__(self, frame, rows_done, rows_total):
        step = self.frame_part(rows_done, rows_total)
        if self.bar:
            self.bar.update(step)
            self.bar.set_postfix(frame=frame)
        else:
            print(f"\rframe {frame}: {100 * self.done / self.frames:5.1f}%", end="",
                  file=sys.stderr)

    def frame_part(self, rows_done, rows_total):
        whole = int(self.done) + rows_done / rows_total
        step, self.done = whole - self.done, whole
        return step

    def close(self):
        if self.bar:
            self.bar.close()
        else:
            print(file=sys.stderr)


def print_table(stats):
    print(f"{'frame':>6} {'rays':>9} {'opaque':>7} {'empty':>7} {'px/ray':>7} {'exits':>8} "
          f"{'seconds':>8}")
    for s in stats:
        print(f"{s['frame']:>6} {s['rays']:>9} {s['fraction_opaque_before_blend']:>7.1%} "
              f"{s['fraction_blend_empty_of_rest']:>7.1%} {s['engine']['pixels_per_ray_mean']:>7.2f} "
              f"{s['early_exits']:>8} {s['seconds']['frame']:>8.3f}")
    print("(opaque: rays opaque before the blend; empty: of the rest, rays the blend gave "
          "nothing; px/ray: deep pixels crossed per ray in the blend)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("renders", help="folder of <rig>.<eye>.exr (multirig render --scene castle)")
    ap.add_argument("out", help="output folder")
    ap.add_argument("--frames", default="1001-1003", help="A-B (default 1001-1003)")
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args()

    try:
        # Paths in the dict are relative to `file`'s folder: give them absolute.
        renders, out = os.path.abspath(args.renders), os.path.abspath(args.out)
        shot = multirig.Shot.from_dict(castle_shot(renders, out),
                                       file=os.path.join(out, "shot.json"))
        shot.validate()
        for blend in multirig.analyze(shot)["blends"]:
            print(f"blend {blend['near']} -> {blend['far']} [{blend['start']}, {blend['end']}): "
                  f"parallax {blend['p_near_start']:.2f} -> {blend['p_far_end']:.2f} px, "
                  f"{'monotone' if blend['monotone'] else 'DEPTH REVERSAL'}, "
                  f"slope jumps {blend['slope_jump_start']:.2g} / {blend['slope_jump_end']:.2g}")
        first, _, last = args.frames.partition("-")
        frames = list(range(int(first), int(last or first) + 1))
        progress = Progress(frames)
        stats = multirig.composite(shot, frames=frames, threads=args.threads, progress=progress)
        progress.close()
    except multirig.Error as e:  # the CLI's one-line message
        sys.exit(f"pipeline: {e}")
    print_table(stats)


if __name__ == "__main__":
    main()
