"""`multirig tune` as a user runs it: it prints one URL with a 128-bit token, serves the page
and its API only with that token, refuses bad options in one line (exit 2), and stops cleanly
on SIGTERM and SIGINT (exit 0); 50 clients at once are all answered. The server's other tests
(token, Host, Origin, body cap, refusals, hostile requests, Save, same pixels) are
tests/app/tune/tune_server_test.cpp."""

import json
import signal
import threading
import urllib.error
import urllib.request

import pytest

from conftest import cli_error, tune_server


def fetch(url, data=None, headers=None):
    request = urllib.request.Request(url, data=data, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_serves_the_page_with_its_token_only(castle):
    with tune_server(castle / "shot.json", "--threads", "2") as (url, _):
        base, token = url.split("/?token=")
        status, page = fetch(url)
        assert status == 200 and b"multirig tune" in page
        assert fetch(base + "/")[0] == 401
        assert fetch(base + "/tune.js")[0] == 401
        assert fetch(base + "/tune.js?token=" + token)[0] == 200
        status, body = fetch(base + "/api/state", headers={"X-Multirig-Token": token})
        state = json.loads(body)
        assert status == 200 and state["width"] == 96 and state["rigs"][0]["name"] == "fg"
        assert state["qc"] is None  # the stereo QC figures' place
        values = json.dumps({"blends": state["saved"]["blends"]}).encode()
        status, image = fetch(base + "/api/render?step=1&view=anaglyph&format=rgba", values,
                              {"X-Multirig-Token": token, "Content-Type": "application/json"})
        assert status == 200 and len(image) == 96 * 40 * 4


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_stops_cleanly_on_a_signal(castle, stop):
    with tune_server(castle / "shot.json", stop=stop) as (url, _):
        assert fetch(url)[0] == 200


@pytest.mark.parametrize("args,message", [
    (["--port", "70000"], "--port"),
    (["--port", "x"], "--port"),
    (["--threads", "-1"], "--threads"),
    (["--frame", ""], "--frame"),
])
def test_bad_options_are_one_line(castle, args, message):
    assert cli_error("tune", castle / "shot.json", *args).startswith(message)


def test_a_missing_shot_is_one_line(tmp_path):
    assert "no-such.json" in cli_error("tune", tmp_path / "no-such.json")


def test_fifty_concurrent_clients_are_all_answered(castle):
    with tune_server(castle / "shot.json", "--threads", "2") as (url, _):
        base, token = url.split("/?token=")
        headers = {"X-Multirig-Token": token, "Content-Type": "application/json"}
        blend = json.loads(fetch(base + "/api/state", headers=headers)[1])["saved"]["blends"][0]
        answers = []

        def client(k):
            state = fetch(base + "/api/state", headers=headers)[0]
            values = json.dumps({"blends": [dict(blend, start=20.0 + k % 10)]}).encode()
            answers.append((state, fetch(base + "/api/render?step=auto", values, headers)[0]))

        threads = [threading.Thread(target=client, args=(k,)) for k in range(50)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        # Each render is drawn (200) or superseded by a newer change (409): none queues or fails.
        assert len(answers) == 50 and all(s == 200 and r in (200, 409) for s, r in answers)
        values = json.dumps({"blends": [blend]}).encode()
        assert fetch(base + "/api/render?step=1", values, headers)[0] == 200


def test_a_port_in_use_is_one_line_before_the_frame_is_read(castle):
    with tune_server(castle / "shot.json") as (url, _):
        port = url.split(":")[2].split("/")[0]
        message = cli_error("tune", castle / "shot.json", "--port", port)
        assert message.startswith("--port: cannot listen on 127.0.0.1:" + port), message
