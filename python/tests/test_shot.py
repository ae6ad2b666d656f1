"""Shot (load, from_dict, to_dict, validate) and analyze against `multirig analyze --json`."""

import json
import warnings

import pytest

import multirig
from conftest import cli_error, demo_shot_dict, run_cli


def inconsistent(d):
    # p_fg(20) = 0.01 f > p_bg(25) = -0.0067 f: the far rig's parallax at the end is smaller.
    d["blends"][0]["end"] = 25.0
    return d


def test_load_and_dict_round_trip(castle):
    path = castle / "shot.json"
    shot = multirig.Shot.load(path)
    assert shot.file == str(path)
    assert shot.to_dict() == json.loads(path.read_text())
    again = multirig.Shot.from_dict(shot.to_dict(), file=str(path))
    assert again.to_dict() == shot.to_dict()
    assert not shot.has_frame_patterns
    d = demo_shot_dict()
    d["output"]["left"] = "comp/left.####.exr"
    assert multirig.Shot.from_dict(d).has_frame_patterns


def test_validate(castle):
    assert multirig.Shot.load(castle / "shot.json").validate() == []
    path = castle / "bad.json"
    path.write_text(json.dumps(inconsistent(demo_shot_dict())))
    shot = multirig.Shot.load(path)
    with pytest.raises(multirig.Error) as e:
        shot.validate()
    # The CLI refuses the same shot with the same line before writing anything.
    assert str(e.value) == cli_error("composite", path)
    assert e.value.where.startswith(str(path))
    with pytest.warns(multirig.MultirigWarning) as w:
        found = shot.validate(allow_inconsistent=True)
    assert len(found) == 1 and str(w[0].message) == found[0]


@pytest.mark.parametrize("make", [demo_shot_dict, lambda: inconsistent(demo_shot_dict())],
                         ids=["consistent", "inconsistent"])
def test_analyze_equals_cli(castle, make):
    path = castle / "analyze.json"
    path.write_text(json.dumps(make()))
    cli = json.loads(run_cli("analyze", path, "--json", "--svg", castle / "cli.svg").stdout)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        ours = multirig.analyze(multirig.Shot.load(path), svg=castle / "py.svg")
        by_name = multirig.analyze(str(path))
    assert ours == cli
    assert by_name == cli
    assert (castle / "py.svg").read_bytes() == (castle / "cli.svg").read_bytes()


def test_analyze_svg_replaces_no_file_of_the_shot(castle):
    path = castle / "analyze.json"
    path.write_text(json.dumps(demo_shot_dict()))
    before = path.read_bytes()
    with pytest.raises(multirig.Error, match=r"analyze: svg: '.*analyze.json' must end in .svg"):
        multirig.analyze(str(path), svg=path)
    assert path.read_bytes() == before


def test_blend_options_reach_analyze(castle):
    """The design.md 3.6 options of a blend dict are parsed and reported, as by the CLI."""
    d = demo_shot_dict()
    d["blends"][0]["resample"] = "nearest"
    d["blends"][0]["visibility"] = False
    path = castle / "options.json"
    path.write_text(json.dumps(d))
    blend = multirig.analyze(multirig.Shot.load(path))["blends"][0]
    assert (blend["resample"], blend["visibility"]) == ("nearest", False)
    d["blends"][0]["resample"] = "cubic"
    with pytest.raises(multirig.Error) as e:
        multirig.Shot.from_dict(d)
    assert "resample" in str(e.value) and "linear, nearest" in str(e.value)
