"""render() writes `multirig render`'s files byte for byte (built-in scene, a scene file, a dict;
multi-view), and refuses bad input with the CLI's message."""

import json

import pytest

import multirig
from conftest import SOURCE, cli_error, run_cli

SIZE = "64x27"


def same_files(a, b):
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    return names


@pytest.mark.parametrize("multiview", [False, True])
def test_builtin_scene_equals_cli(tmp_path, multiview):
    flag = ["--multiview"] if multiview else []
    run_cli("render", "--scene", "castle", "-o", tmp_path / "cli", "--size", SIZE, "--spp", 2,
            "--seed", 3, *flag)
    files = multirig.render("castle", size=SIZE, spp=2, seed=3, out_dir=tmp_path / "py",
                            multiview=multiview, threads=2)
    names = same_files(tmp_path / "cli", tmp_path / "py")
    assert sorted(f["name"] for f in files) == names
    assert all(f["samples"] > 0 for f in files)
    assert names == (["bg.exr", "fg.exr"] if multiview else
                     ["bg.left.exr", "bg.right.exr", "fg.left.exr", "fg.right.exr"])


def test_scene_and_rigs_from_files_and_dicts(tmp_path):
    scene_file = SOURCE / "scenes" / "fog.json"
    rigs_file = SOURCE / "scenes" / "fog.rigs.json"
    run_cli("render", "--scene", scene_file, "--rigs", rigs_file, "-o", tmp_path / "cli",
            "--size", SIZE, "--spp", 1)
    multirig.render(scene_file, rigs_file, size=(64, 27), spp=1, out_dir=tmp_path / "files")
    same_files(tmp_path / "cli", tmp_path / "files")
    # From dicts: the same pixels; only multirig:scene differs (a dict has no file name).
    rigs = json.loads(rigs_file.read_text())
    multirig.render(json.loads(scene_file.read_text()), rigs, size=SIZE, spp=1,
                    out_dir=tmp_path / "dicts")
    for name in ("fg.left.exr", "bg.right.exr"):
        a = multirig.read_deep(tmp_path / "cli" / name)
        b = multirig.read_deep(tmp_path / "dicts" / name)
        assert a.channels == b.channels
        assert (a.offsets == b.offsets).all()
        for c in a.channels:
            assert (a[c] == b[c]).all()


def test_bad_render_input(tmp_path):
    out = tmp_path / "out"
    msg = cli_error("render", "--scene", tmp_path / "nope.json", "-o", out)
    with pytest.raises(multirig.Error) as e:
        multirig.render(str(tmp_path / "nope.json"), out_dir=out)
    assert str(e.value) == msg
    with pytest.raises(multirig.Error, match="render: rigs: required when the scene is not "
                                             "built in"):
        multirig.render(SOURCE / "scenes" / "fog.json", out_dir=out)
    for kwargs, problem in [({"size": "big"}, None), ({"size": (0, 5)}, "render: size[0]: must "
                                                                          "be in [1, 65536]"),
                            ({"spp": 0}, "render: spp: must be in [1, 1024]"),
                            ({"multiview": "yes"}, "render: multiview: must be a bool, not str"),
                            ({"rigs": {"camera": {}}}, None),
                            ({"scene": {"objects": [{"type": "cube"}]}}, None)]:
        args = {"scene": "castle", "out_dir": out, **kwargs}
        with pytest.raises(multirig.Error) as e:
            multirig.render(**args)
        if problem:
            assert str(e.value) == problem
    assert not out.exists()  # every check comes before the folder is made
