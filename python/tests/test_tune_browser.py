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

            driver.find_element(By.ID, "save").click()
            confirm = driver.find_element(By.ID, "dconfirm")
            WebDriverWait(driver, 30).until(lambda d: confirm.is_enabled())
            assert "start" in driver.find_element(By.ID, "ddiff").text
            confirm.click()
            WebDriverWait(driver, 30).until(lambda d: d.find_element(By.ID, "status")
                                            .text.startswith("saved"))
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
