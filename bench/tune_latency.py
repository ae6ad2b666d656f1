"""The tune page's latency, measured in the browser (docs/benchmarks.md, "tune").

Starts `multirig tune SHOT --threads N`, opens its page in headless Chromium (Selenium), and
for each image transport (raw RGBA, PNG) types `--changes` new `start` values into the page's
number field one after another. The page records, per change, the time from the input event to
the first image drawn (the preview of every k-th row) and to the full frame drawn, with the
server's split of each image (compositing, encoding; the sending of each image is reported by
the next response). Prints the medians. Then a drag: `start` changed every 16 ms for a second
(a slider dragged at 60 Hz), and the time from the last change to the full frame drawn.
Then frame switches (docs/tune.md, "Frames"): from the first frame one frame on at a time, each
after a pause (`--pause`, an artist looking: the server reads the neighbours meanwhile), then
jumps to frames it does not keep; for each, the time from the switch to the first image and to
the full frame drawn.

    /usr/bin/python3 bench/tune_latency.py build/multirig RENDERS|SHOT.json [--changes 10] [--threads 2]
                                           [--frames 1-9] [--pause 1.5] [--screenshot FILE.png]

RENDERS is a folder of `multirig render` output (fg/bg x left/right): the script writes the
demo's shot for it (rigs fg and bg, blend [20, 60) bezier/mix) into a scratch folder, its
frames `--frames` being links to the same renders (renders/fg.left.0001.exr ...): each frame is
read and composited as a frame of its own. A SHOT.json is given `--frames` as it is.
"""

import argparse
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")


def wait_for(driver, count):
    WebDriverWait(driver, 120).until(lambda d: d.execute_script(
        "return document.getElementById('status').textContent === 'ready' &&"
        " window.tuneFigures.length >= arguments[0]", count))


def switch(driver, frame):
    """Switches the page to `frame` (as the arrow keys do); its figure once the full frame is
    drawn."""
    done = driver.execute_script("return window.tuneFigures.length") + 1
    driver.execute_script("window.tuneSetFrame(arguments[0])", frame)
    wait_for(driver, done)
    f = driver.execute_script("return window.tuneFigures")[-1]
    assert f["frame"] == frame and f["full"]["frame"] == frame, f
    return f


def frame_switches(driver, first, last, pause):
    """One frame on at a time after a pause (the neighbour read meanwhile), then jumps to
    frames not kept: the medians and each switch's figures."""
    import time
    mid = (first + last) // 2
    steps, jumps = [], []
    for frame in range(first + 1, mid + 1):
        time.sleep(pause)
        steps.append(switch(driver, frame))
    for frame in (last, first, mid):
        time.sleep(pause)
        jumps.append(switch(driver, frame))
    summary = lambda fs: {"first_ms": median([f["first_ms"] for f in fs]),
                          "full_ms": median([f["full_ms"] for f in fs]),
                          "each_full_ms": [round(f["full_ms"]) for f in fs]}
    return {"to_the_next_frame": summary(steps), "jump_to_a_frame_not_kept": summary(jumps),
            "pause_s": pause}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cli")
    ap.add_argument("shot")
    ap.add_argument("--changes", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--window", default="1600,1000")
    ap.add_argument("--screenshot", help="keep a screenshot of the page at the end (PNG)")
    ap.add_argument("--frames", default="1-9", help="the frames tune is given (A-B)")
    ap.add_argument("--pause", type=float, default=1.5,
                    help="seconds between two switches to the next frame")
    a = ap.parse_args()
    frame_first, frame_last = (int(x) for x in a.frames.split("-"))
    scratch = tempfile.TemporaryDirectory()
    if os.path.isdir(a.shot):
        renders = os.path.join(scratch.name, "renders")
        os.mkdir(renders)
        for n in ("fg.left", "fg.right", "bg.left", "bg.right"):
            for f in range(frame_first, frame_last + 1):
                os.symlink(os.path.abspath(os.path.join(a.shot, n + ".exr")),
                           os.path.join(renders, f"{n}.{f:04d}.exr"))
        rigs = [{"name": n, "interaxial": b, "convergence": zc,
                 "left": f"{renders}/{n}.left.####.exr", "right": f"{renders}/{n}.right.####.exr"}
                for n, b, zc in (("fg", 0.2, 10.0), ("bg", 1.0, 30.0))]
        shot = {"rigs": rigs, "blends": [{"start": 20.0, "end": 60.0}],
                "output": {"left": "left.####.exr", "right": "right.####.exr"}}
        a.shot = os.path.join(scratch.name, "shot.json")
        with open(a.shot, "w") as f:
            json.dump(shot, f, indent=2)

    server = subprocess.Popen([a.cli, "tune", a.shot, "--threads", str(a.threads),
                               "--frames", a.frames, "--frame", str(frame_first)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = server.stdout.readline().strip()
    m = re.fullmatch(r"multirig: tune: (http://\S+)", line)
    if not m:
        server.kill()
        sys.exit(f"multirig tune: {line} {server.communicate()[1]}")
    url = m.group(1)
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    profile = tempfile.TemporaryDirectory()
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", f"--window-size={a.window}",
                 f"--user-data-dir={profile.name}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    results = {}
    try:
        driver.get(url)
        wait_for(driver, 1)
        state = driver.execute_script("return state")
        start = state["saved"]["blends"][0]["start"]
        end = state["saved"]["blends"][0]["end"]
        for fmt in ("rgba", "png"):
            driver.execute_script(
                "const f = document.getElementById('format'); f.value = arguments[0];"
                " f.dispatchEvent(new Event('change'))", fmt)
            done = driver.execute_script("return window.tuneFigures.length") + 1
            wait_for(driver, done)
            first = done
            field = driver.find_element(By.ID, "b0-start")
            for k in range(a.changes):
                value = round(start + (end - start) * (0.05 + 0.3 * ((k % 5) / 4)), 3)
                if k % 2:
                    value += 0.01 * k
                # One input event with the whole new value, as a paste or a spinner gives.
                driver.execute_script(
                    "const f = arguments[0]; f.value = arguments[1];"
                    " f.dispatchEvent(new Event('input', {bubbles: true}))", field, value)
                done += 1
                wait_for(driver, done)
            figs = driver.execute_script("return window.tuneFigures")[first:]
            # The sending of each image, from the responses that came after it.
            sends = {}
            for f in driver.execute_script("return window.tuneFigures"):
                for meta in (f.get("preview"), f.get("full")):
                    if meta:
                        s = meta["last_send"]
                        sends[(s["gen"], s["step"])] = s["ms"]
            full_send = [sends.get((f["full"]["gen"], 1)) for f in figs]
            prev_send = [sends.get((f["preview"]["gen"], f["preview"]["step"]))
                         for f in figs if f.get("preview")]
            pv = [f["preview"] for f in figs if f.get("preview")]
            results[fmt] = {
                "first_ms": median([f["first_ms"] for f in figs]),
                "full_ms": median([f["full_ms"] for f in figs]),
                "preview_step": pv[0]["step"] if pv else 1,
                "preview": {"composite_ms": median([p["composite_ms"] for p in pv]),
                            "encode_ms": median([p["encode_ms"] for p in pv]),
                            "send_ms": median(prev_send),
                            "receive_ms": median([p["receive_ms"] for p in pv]),
                            "draw_ms": median([p.get("draw_ms") for p in pv]),
                            "bytes": median([p["bytes"] for p in pv])},
                "full": {"composite_ms": median([f["full"]["composite_ms"] for f in figs]),
                         "encode_ms": median([f["full"]["encode_ms"] for f in figs]),
                         "send_ms": median(full_send),
                         "receive_ms": median([f["full"]["receive_ms"] for f in figs]),
                         "draw_ms": median([f["full"].get("draw_ms") for f in figs]),
                         "bytes": median([f["full"]["bytes"] for f in figs])},
            }
        # A drag: a change every 16 ms for one second, then the time to the full frame.
        driver.execute_script(
            "const f = document.getElementById('format'); f.value = 'rgba';"
            " f.dispatchEvent(new Event('change'))")
        done = driver.execute_script("return window.tuneFigures.length") + 1
        wait_for(driver, done)
        drag_ms = driver.execute_async_script("""
            const [field, start, end, ready] = [arguments[0], arguments[1], arguments[2],
                                                arguments[arguments.length - 1]];
            let k = 0;
            const n0 = window.tuneFigures.length;
            const timer = setInterval(() => {
              field.value = (start + (end - start) * 0.3 * k / 60).toFixed(3);
              field.dispatchEvent(new Event('input', {bubbles: true}));
              if (++k < 60) return;
              clearInterval(timer);
              const t = performance.now();
              const poll = () => {
                const s = document.getElementById('status').textContent;
                if (s === 'ready' && window.tuneFigures.length > n0) ready(performance.now() - t);
                else setTimeout(poll, 5);
              };
              poll();
            }, 16);""", driver.find_element(By.ID, "b0-start"), start, end)
        results["drag_60hz_last_change_to_full_ms"] = drag_ms
        results["frame_switch"] = frame_switches(driver, frame_first, frame_last,
                                                  a.pause)
        if a.screenshot:
            driver.save_screenshot(a.screenshot)
        results["frame"] = f'{state["width"]}x{state["height"]}'
        results["threads"] = state["threads"]
        results["server_full_ms"] = state["full_ms"]
    finally:
        driver.quit()
        server.send_signal(signal.SIGTERM)
        err = server.communicate(timeout=60)[1]
    results["server_start"] = err.strip().splitlines()[0] if err.strip() else ""
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
