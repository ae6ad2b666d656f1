"""Every command README.md and docs/*.md show runs: each `multirig ...` line and each Python call
in their code blocks, against the demo's files, exits 0 (an unknown command, option or Python
name fails). Placeholders of a synopsis (FILE, SHOT.json, DIR ...) become the demo's files and
optional parts ([...]) are left out; shots/sh010.json is a two-frame sequence of the demo's
renders. A command that needs what a test cannot have (2048x858 renders for a benchmark, a farm
of another kind) is run with its arguments made small, never skipped: see `adapt`."""

import json
import os
import pathlib
import re
import shlex
import subprocess
import urllib.request

import pytest

from conftest import BUILD, CLI, SOURCE, demo_shot_dict, run_cli, tune_server

DOCS = [SOURCE / "README.md", *sorted((SOURCE / "docs").glob("*.md"))]

# Synopsis placeholders and the example names of the docs, as the test's own files.
PLACEHOLDERS = [
    (r"\bSHOT\.json\b|\bSHOT\b", "demo-out/shot.json"),
    (r"\bOUT\.exr\b", "out/flat.exr"),
    (r"\bOUT\.png\b", "out/flat.png"),
    (r"\bIN\b|\bFILE\b|\bFILE\.exr\b", "demo-out/renders/fg.left.exr"),
    (r"\bDIR\b", "out/dir"),
    (r"\bWxH\b", "96x40"),
    (r"\bSCENE\b", "castle"),
    (r"\bZ0,Z1\b", "10,50"),
    (r"\bA-B\b", "1001-1002"),
    (r"\bNAME\b", "sh010-farm"),
    (r"/abs/shot\.json", "shots/sh010.json"),
    (r"<first>-<last>|<all frames>", "1001-1002"),
    (r"<report folder>", "out/report"),
]


def code_lines(path):
    """(line number, text) of every line of the file's code: fenced blocks and blocks indented
    by four spaces after a blank line."""
    lines = path.read_text().splitlines()
    out, fenced, indented = [], False, False
    for n, line in enumerate(lines, 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            out.append((n, line))
            continue
        if line.startswith("    ") and (indented or n == 1 or not lines[n - 2].strip()):
            indented = True
            out.append((n, line[4:]))
        elif line.strip():
            indented = False
    return out


def commands(path):
    """The multirig and Python command lines among a file's code lines."""
    found = []
    for n, line in code_lines(path):
        text = re.sub(r"\s+#\s.*$", "", line.strip()).strip()  # a trailing comment
        text = re.sub(r"^\$\s+", "", text)
        if re.match(r"^(\S+=\S+\s+)*(taskset -c \d+\s+)?(build/)?multirig\s", text) or \
                re.match(r"^(\S+=\S+\s+)*(/usr/bin/)?python3 -c ", text):
            found.append((f"{path.name}:{n}", text))
    return found


def synopsis_to_command(text):
    """A usage line made runnable: optional parts dropped, the first of alternatives taken,
    placeholders replaced."""
    previous = None
    while previous != text:  # nested brackets, innermost first
        previous = text
        text = re.sub(r"\s*\[[^\[\]]*\]", "", text)
    text = re.sub(r"([\w.-]+)(\|[\w.-]+)+", r"\1", text)
    text = text.replace(" ...", "")
    for pattern, value in PLACEHOLDERS:
        text = re.sub(pattern, value, text)
    return text


def adapt(text):
    """The changes a test run needs, each for a reason a reader can check."""
    # A farm submission is written, not submitted: the test asserts the command and its options,
    # the farm tests submit for real.
    if re.search(r"multirig farm submit\b", text) and "--dry-run" not in text:
        text += " --dry-run"
        # A resume takes its frames from the first real submission, which a dry run never is.
        if "--resume" in text and "--frames" not in text:
            text += " --frames 1001-1002"
    # The benchmark's figures need 2048x858 renders; the command is the same on the demo's.
    text = re.sub(r"--size \d+x\d+", "--size 96x40", text)
    text = re.sub(r"--spp \d+", "--spp 1", text)
    if re.search(r"multirig demo\b", text):
        text += "" if "--size" in text else " --size 96x40"
        text += "" if "--spp" in text else " --spp 1"
    # The benchmark's inputs (scripts/bench.sh's 2048x858 renders) are the fixture's small ones;
    # every other scratch folder is the test's own.
    text = text.replace("/tmp/multirig-bench/", "bench/")
    text = re.sub(r"/tmp/([\w.-]+)", r"out/\1", text)
    return text


ALL = [(where, text) for doc in DOCS for where, text in commands(doc)]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder laid out as the docs assume: build/multirig, demo-out/ (the demo, small) and
    shots/sh010.json (frames 1001-1002 of the demo's renders, composited)."""
    w = tmp_path_factory.mktemp("docs")
    (w / "build").mkdir()
    (w / "tests").symlink_to(SOURCE / "tests")  # tests/data, as the docs name it
    (w / "build" / "multirig").symlink_to(CLI)
    (w / "build" / "python").symlink_to(BUILD / "python")
    run_cli("demo", "-o", w / "demo-out", "--size", "96x40", "--spp", "1")
    shots = w / "shots"
    (shots / "renders").mkdir(parents=True)
    d = demo_shot_dict()
    # The demo's own rigs (demo.cpp's, not the castle's defaults): the renders' headers hold
    # them, and a typed value that disagrees is refused (docs/shot-file.md).
    demo = json.loads((w / "demo-out" / "shot.json").read_text())
    for rig, own in zip(d["rigs"], demo["rigs"]):
        for key in ("interaxial", "convergence", "hit_px"):
            rig.pop(key, None)
            if key in own:
                rig[key] = own[key]
    for rig in d["rigs"]:
        for eye in ("left", "right"):
            name = pathlib.Path(rig[eye]).name.replace(".exr", "")
            for f in (1001, 1002):
                (shots / "renders" / f"{name}.{f}.exr").symlink_to(w / "demo-out" / rig[eye])
            rig[eye] = f"renders/{name}.####.exr"
    d["output"] = {"left": "comp/left.####.exr", "right": "comp/right.####.exr",
                   "preview": "comp/preview.####"}
    (shots / "sh010.json").write_text(json.dumps(d, indent=2))
    # The farm pages' status and report commands follow a run: its two frames are stamped.
    run_cli("composite", shots / "sh010.json", "--frames", "1001-1002")
    (w / "out").mkdir()
    # The benchmark pages' inputs, small: each scene's two rigs, and castle twice and four times
    # as tall (the memory table).
    for scene, size in [("castle", "96x40"), ("castle-tall", "96x80"), ("castle-taller", "96x160"),
                        ("fog", "96x40"), ("smoke", "96x40")]:
        run_cli("render", "--scene", scene.split("-")[0], "-o", w / "bench" / scene, "--size",
                size, "--spp", "1")
    return w


def test_the_docs_show_commands():
    names = {where.split(":")[0] for where, _ in ALL}
    assert "README.md" in names and len(ALL) >= 10, ALL


@pytest.mark.parametrize("where,text", ALL, ids=[w for w, _ in ALL])
def test_documented_command_runs(workdir, where, text):
    python = re.match(r"^(\S+=\S+\s+)*(/usr/bin/)?python3 -c ", text)
    command = text if python else adapt(synopsis_to_command(text))
    command = re.sub(r"^(build/)?multirig\s", "build/multirig ", command)
    if re.match(r"^build/multirig tune\s", command):
        # A server runs until stopped: it is started, its page fetched with the printed token,
        # and stopped with SIGTERM (tune_server asserts a clean exit).
        with tune_server(*shlex.split(command)[2:], cwd=workdir) as (url, _):
            with urllib.request.urlopen(url, timeout=30) as page:
                assert page.status == 200 and b"multirig tune" in page.read(), where
        return
    env = dict(os.environ, PYTHONPATH=str(BUILD / "python"))
    p = subprocess.run(["bash", "-c", command], cwd=workdir, env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, f"{where}: {text}\nran: {command}\n{p.stderr[-2000:]}"


def test_documented_python_names_exist():
    """Every multirig.NAME the docs write, and every name of the README's list of what
    `import multirig` gives, is in the module (composite_frame_arrays was promised there before
    it was bound)."""
    import multirig

    def resolves(dotted):
        obj = multirig
        for part in dotted.split("."):
            if not hasattr(obj, part):
                return False
            obj = getattr(obj, part)
        return True

    missing = []
    for doc in DOCS:
        for name in re.findall(r"\bmultirig\.([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)", doc.read_text()):
            if not resolves(name.rstrip(".")):
                missing.append(f"{doc.name}: multirig.{name}")
    readme = (SOURCE / "README.md").read_text()
    listed = re.search(r"`import multirig` gives (.*?); bad input", readme, re.S)
    assert listed, "README.md: the sentence listing what `import multirig` gives"
    names = re.findall(r"`([A-Za-z_][\w.]*)`", listed.group(1))
    assert len(names) >= 8, names
    missing += [f"README.md: {n}" for n in names if not resolves(n)]
    assert not missing, missing
