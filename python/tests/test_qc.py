"""The stereo QC from Python: composite()'s entries carry the CLI's `qc` object, and multirig.qc()
returns `multirig qc --json`'s table, from the stamps of composited frames or composited anew."""

import json

import pytest

import multirig
from conftest import cli_error, run_cli


def test_composite_entries_carry_the_qc_the_cli_writes(castle):
    shot = castle / "shot.json"
    run_cli("composite", shot, "--stats", castle / "stats.json")
    cli = json.loads((castle / "stats.json").read_text())[0]["qc"]
    entry = multirig.composite(multirig.Shot.load(str(shot)), threads=2)[0]
    # The names scripts depend on (docs/qc.md).
    for unit in ("parallax_px", "parallax_pct"):
        assert set(entry["qc"][unit]) == {"min", "max", "p001", "p999"}
    for v in entry["qc"]["window_violations"]:
        assert {"edge", "rows", "worst_px", "window_px"} <= set(v)
    # The same frame, the same figures, whatever the thread count.
    assert entry["qc"] == cli
    # The percent figures follow from the width.
    width = entry["qc"]["width"]
    for key in ("min", "max", "p001", "p999"):
        assert entry["qc"]["parallax_pct"][key] == pytest.approx(
            100 * entry["qc"]["parallax_px"][key] / width, rel=1e-12)


def test_qc_reads_stamps_and_composites_the_rest(castle):
    shot = castle / "shot.json"
    fresh = multirig.qc(str(shot))
    assert fresh["frames"][0]["from"] == "composite"
    assert not (castle / "left.exr").exists()  # nothing written
    run_cli("composite", shot)
    stamped = multirig.qc(multirig.Shot.load(str(shot)))
    assert stamped["frames"][0]["from"] == "stamp"
    assert stamped["frames"][0]["qc"] == fresh["frames"][0]["qc"]
    # As the CLI prints it, and its verdict as its exit code.
    p = run_cli("qc", shot, "--json", check=False)
    assert p.returncode == (0 if stamped["within_limits"] else 1), p.stderr
    assert json.loads(p.stdout) == stamped


def test_qc_limits_that_hold_the_frame_exit_zero(castle):
    d = json.loads((castle / "shot.json").read_text())
    measured = multirig.qc(str(castle / "shot.json"))["frames"][0]["qc"]
    lo, hi = measured["parallax_pct"]["min"], measured["parallax_pct"]["max"]
    # Around the extremes: within; cut just inside the 99.9 percentile: outside.
    d["qc"] = {"min_pct": lo - 1, "max_pct": hi + 1}
    (castle / "wide.json").write_text(json.dumps(d))
    wide = multirig.qc(str(castle / "wide.json"))
    assert wide["frames"][0]["qc"]["budget_ok"]
    d["qc"] = {"min_pct": lo - 1, "max_pct": measured["parallax_pct"]["p999"] - 0.01}
    (castle / "narrow.json").write_text(json.dumps(d))
    narrow = multirig.qc(str(castle / "narrow.json"))
    assert not narrow["within_limits"]
    assert narrow["frames_outside"] == [0]
    assert run_cli("qc", castle / "narrow.json", check=False).returncode == 1


def test_bad_limits_are_one_line(castle):
    d = json.loads((castle / "shot.json").read_text())
    d["qc"] = {"limits": "imax"}
    (castle / "bad.json").write_text(json.dumps(d))
    with pytest.raises(multirig.Error, match=r"qc\.limits: 'imax' is not one of tv, cinema"):
        multirig.qc(str(castle / "bad.json"))
    assert "qc.limits" in cli_error("qc", castle / "bad.json")
