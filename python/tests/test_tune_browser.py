"""The tune page in a real browser: Chromium driven by Selenium opens the URL `multirig tune`
printed, waits until the page says it is ready, types a new `start` into its number field,
and checks that the image, the p_c plot and the numbers changed; then presses Save, confirms,
and checks the shot file's new start and its untouched keys. The screenshot is kept under the
build folder (artifacts/tune-screenshot.png). Skipped when Chromium or its driver is missing;
with MULTIRIG_REQUIRE_FARM=1 (.ci/run) that fails, as the report's browser test does."""

import json
import os
import pathlib

import pytest

from conftest import BUILD, tune_server

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def browser(profile):
    missing = [p for p in (CHROMIUM, DRIVER) if not os.path.exists(p)]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        if os.environ.get("MULTIRIG_REQUIRE_FARM") == "1":
            pytest.fail(f"{', '.join(missing)} missing (scripts/install-deps.sh installs them)")
        pytest.skip(f"{', '.join(missing)} missing (scripts/install-deps.sh installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-sync",
                 "--disable-component-update", "--window-size=1500,1000",
                 f"--user-data-dir={profile}"):
        options.add_argument(flag)
    # The browser is not multirig: under the sanitizer suite it must not get the LD_PRELOAD of
    # the ASan runtime that the Python module needs (chromedriver aborts with it).
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS",
                                                             "UBSAN_OPTIONS")}
    return webdriver.Chrome(service=Service(DRIVER, env=env), options=options)


def wait_ready(driver, figures=0):
    """Until the page says ready after `figures` completed changes."""
    from selenium.webdriver.support.ui import WebDriverWait
    WebDriverWait(driver, 60).until(lambda d: d.execute_script(
        "return document.getElementById('status').textContent === 'ready' &&"
        " window.tuneFigures.length >= arguments[0]", figures))


def save_confirmed(driver, changed):
    """Presses Save, checks that the change shown names `changed`, confirms, waits for it."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    driver.find_element(By.ID, "save").click()
    confirm = driver.find_element(By.ID, "dconfirm")
    WebDriverWait(driver, 30).until(lambda d: confirm.is_enabled())
    assert changed in driver.find_element(By.ID, "ddiff").text
    confirm.click()
    WebDriverWait(driver, 30).until(lambda d: d.find_element(By.ID, "status")
                                    .text.startswith("saved"))


def wait_frame(driver, done, frame):
    """Until the page is ready after more than `done` changes, the last at `frame`."""
    from selenium.webdriver.support.ui import WebDriverWait
    WebDriverWait(driver, 60).until(lambda d: d.execute_script(
        "const f = window.tuneFigures; return document.getElementById('status')"
        ".textContent === 'ready' && f.length > arguments[0] &&"
        " f[f.length - 1].frame === arguments[1]", done, frame))


def snapshot(driver):
    return driver.execute_script(
        "return [document.getElementById('image').toDataURL(),"
        " [...document.querySelectorAll('#plots canvas')].map(c => c.toDataURL()).join(),"
        " document.getElementById('numbers').textContent]")


def test_change_start_see_it_and_save_it(castle, tmp_path):
    shot = castle / "shot.json"
    before = json.loads(shot.read_text())
    driver = browser(tmp_path / "profile")
    try:
        with tune_server(shot, "--threads", "2") as (url, _):
            from selenium.webdriver.common.by import By
            from selenium.webdriver.support.ui import WebDriverWait
            driver.get(url)
            wait_ready(driver, 1)
            # A control for every key of the server's table, of the table's kind.
            controls = driver.execute_script(
                "return KEYS.map(k => [k.key, k.kind, (document.getElementById('b0-' + k.key)"
                " || {}).tagName || null])")
            written = driver.execute_script("return Object.keys(state.saved.blends[0])")
            assert sorted(c[0] for c in controls) == sorted(written), (controls, written)
            tags = {"choice": "SELECT", "bool": "INPUT", "depth": "INPUT", "log": "INPUT",
                    "linear": "INPUT"}
            assert all(tag == tags[kind] for _, kind, tag in controls), controls
            image0, plot0, numbers0 = snapshot(driver)
            field = driver.find_element(By.ID, "b0-start")
            field.clear()
            field.send_keys("26")
            done = driver.execute_script("return window.tuneFigures.length")
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "const f = window.tuneFigures; return document.getElementById('status')"
                ".textContent === 'ready' && f.length > arguments[0] &&"
                " f[f.length - 1].start === 26", done))
            image1, plot1, numbers1 = snapshot(driver)
            assert image1 != image0, "the image did not change"
            assert plot1 != plot0, "the p_c plot did not change"
            assert numbers1 != numbers0 and "p_c(mid)" in numbers1
            # The full frame's stereo QC is shown, with a verdict (docs/qc.md).
            qc = WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "const t = document.getElementById('qctable'); return t && t.textContent"))
            assert "0.1 / 99.9 %" in qc and "verdict" in qc, qc
            # Nothing but the server itself was fetched.
            assert driver.execute_script(
                "return performance.getEntriesByType('resource')"
                ".every(e => e.name.startsWith(location.origin))")
            artifacts = BUILD / "artifacts"
            artifacts.mkdir(exist_ok=True)
            driver.save_screenshot(str(artifacts / "tune-screenshot.png"))

            save_confirmed(driver, "start")
    finally:
        driver.quit()
    after = json.loads(shot.read_text())
    assert after["blends"][0]["start"] == 26
    assert list(after) == list(before)
    for key in before:
        if key != "blends":
            assert after[key] == before[key], key
    for key, value in before["blends"][0].items():
        if key != "start":
            assert after["blends"][0][key] == value, key


def castle_frames(folder, frames):
    """Renders the castle once per frame (its own jitter seed, so that the frames differ) as
    renders/<rig>.<eye>.####.exr and writes shot.json over them."""
    from conftest import CASTLE_SIZE, CASTLE_SPP, demo_shot_dict, run_cli
    for f in frames:
        out = folder / "frames" / str(f)
        run_cli("render", "--scene", "castle", "-o", out, "--size", CASTLE_SIZE, "--spp",
                CASTLE_SPP, "--seed", f)
        for name in ("fg.left", "fg.right", "bg.left", "bg.right"):
            link = folder / "renders" / f"{name}.{f:04d}.exr"
            link.parent.mkdir(exist_ok=True)
            link.symlink_to(out / f"{name}.exr")
    shot = demo_shot_dict()
    for rig in shot["rigs"]:
        for eye in ("left", "right"):
            rig[eye] = rig[eye].replace(".exr", ".####.exr")
    shot["output"] = {"left": "left.####.exr", "right": "right.####.exr"}
    (folder / "shot.json").write_text(json.dumps(shot, indent=2))
    return folder / "shot.json"


def test_frames_slider_and_arrow_keys(tmp_path):
    """The frame slider and the arrow keys move over --frames: each image drawn is the frame
    asked for (its meta's frame), the image changes with the frame, and the keys stop at the
    range's ends. The QC chart holds the frames composited, and Measure gives every frame's."""
    shot = castle_frames(tmp_path, [1, 2, 3])
    driver = browser(tmp_path / "profile")
    try:
        with tune_server(shot, "--frames", "1-3", "--frame", "2", "--threads", "2") as (url, _):
            from selenium.webdriver.common.by import By
            from selenium.webdriver.common.keys import Keys
            from selenium.webdriver.support.ui import WebDriverWait
            driver.get(url)
            wait_ready(driver, 1)
            assert driver.find_element(By.ID, "frametext").text.startswith("2 (2 of 3)")
            body = driver.find_element(By.TAG_NAME, "body")

            def press(key, frame):
                done = driver.execute_script("return window.tuneFigures.length")
                image = snapshot(driver)[0]
                body.send_keys(key)
                wait_frame(driver, done, frame)
                assert driver.execute_script("return shown.meta.frame") == frame
                assert snapshot(driver)[0] != image, f"frame {frame}: the image did not change"

            press(Keys.ARROW_RIGHT, 3)
            press(Keys.ARROW_LEFT, 2)
            press(Keys.ARROW_LEFT, 1)
            body.send_keys(Keys.ARROW_LEFT)  # the range's start: nothing to do
            assert driver.execute_script("return values.frame") == 1
            # The slider: its last position is the range's last frame.
            done = driver.execute_script("return window.tuneFigures.length")
            driver.execute_script(
                "const s = document.getElementById('frameslider'); s.value = s.max;"
                " s.dispatchEvent(new Event('input'))")
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "const f = window.tuneFigures; return f.length > arguments[0] &&"
                " f[f.length - 1].frame === 3 && shown.meta.frame === 3", done))
            # The QC chart: the frames composited here have their QC; Measure gives every one.
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "const q = tuneQc.frames(); return q && q.frames.length === 3 &&"
                " q.frames.filter(f => f.qc).length >= 2"))
            driver.find_element(By.ID, "qcmeasure").click()
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "const q = tuneQc.frames(); return q && q.frames.every(f => f.qc &&"
                " f.source === 'measured' && f.blends.length === 1)"))
            # The line under the chart is written once the figures are drawn: waited for too.
            WebDriverWait(driver, 60).until(lambda d: "3 of 3 frames with QC" in d.find_element(
                By.ID, "qcsource").text)
            artifacts = BUILD / "artifacts"
            artifacts.mkdir(exist_ok=True)
            driver.save_screenshot(str(artifacts / "tune-frames-screenshot.png"))
    finally:
        driver.quit()


def test_keys_moved_in_the_page_are_the_files_keys(tmp_path):
    """A keyed start: its control says so with the keys around the frame; one key dragged on the
    strip (a real mouse drag), a key set on tension at another frame with its Key button, then
    Save: the file's keys are exactly the page's, and nothing else in it changed."""
    shot = castle_frames(tmp_path, [1, 2, 3])
    before = json.loads(shot.read_text())
    before["blends"][0]["start"] = {"keys": [[1, 20.0], [3, 26.0]], "interp": "linear"}
    shot.write_text(json.dumps(before, indent=2))
    driver = browser(tmp_path / "profile")
    try:
        with tune_server(shot, "--frames", "1-3", "--threads", "2") as (url, _):
            from selenium.webdriver.common.action_chains import ActionChains
            from selenium.webdriver.common.by import By
            from selenium.webdriver.common.keys import Keys
            from selenium.webdriver.support.ui import WebDriverWait
            driver.get(url)
            wait_ready(driver, 1)
            row = driver.find_element(By.ID, "b0-start-keys")
            assert "keyed" in row.find_element(By.XPATH, "..").get_attribute("class")
            assert "key here" in row.text and "3: 26" in row.text, row.text
            # Drag the second key left and up on the strip.
            strip = driver.find_element(By.ID, "strip")
            dot = driver.execute_script("return tuneKeys.stripDot('blends[0].start', 1)")
            size = strip.size
            done = driver.execute_script("return window.tuneFigures.length")
            ActionChains(driver).move_to_element_with_offset(
                strip, dot["x"] - size["width"] / 2, dot["y"] - size["height"] / 2) \
                .click_and_hold().move_by_offset(-100, -8).release().perform()
            moved = driver.execute_script("return tuneKeys.keyEntry(0, 'start').keys")
            assert moved[0] == [1, 20] and moved[1] != [3, 26], moved
            assert 1 < moved[1][0] < 3 or moved[1][1] != 26, moved
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                "return document.getElementById('status').textContent === 'ready' &&"
                " window.tuneFigures.length > arguments[0]", done))
            # At frame 3, a key on tension with its Key button.
            done = driver.execute_script("return window.tuneFigures.length")
            driver.find_element(By.TAG_NAME, "body").send_keys(Keys.ARROW_RIGHT, Keys.ARROW_RIGHT)
            wait_frame(driver, done, 3)
            driver.find_element(By.ID, "b0-tension-key").click()
            assert "key here" in driver.find_element(By.ID, "b0-tension-keys").text
            keys = driver.execute_script("return values.keys")
            save_confirmed(driver, "tension")
    finally:
        driver.quit()
    after = json.loads(shot.read_text())
    page = {k["path"]: {"keys": k["keys"], "interp": k["interp"]} for k in keys}
    assert set(page) == {"blends[0].start", "blends[0].tension"}, page
    assert after["blends"][0]["start"] == page["blends[0].start"]
    assert after["blends"][0]["tension"] == page["blends[0].tension"]
    assert page["blends[0].tension"]["keys"][0][0] == 3
    assert list(after) == list(before)
    for key in before:
        if key != "blends":
            assert after[key] == before[key], key
    for key, value in before["blends"][0].items():
        if key not in ("start", "tension"):
            assert after["blends"][0][key] == value, key
