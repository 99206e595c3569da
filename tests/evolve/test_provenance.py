"""run.json records the build; resume and show name what differs on this machine."""

from __future__ import annotations

import json

import pytest

from evorob.cli.main import main
from evorob.evolve.provenance import LIBRARIES, build_differences, build_info, simd_level


def test_build_info_names_versions_cpu_and_simd():
    info = build_info()
    for name in ("numpy", "numba", "llvmlite", "scipy", "mujoco", "dask"):
        assert name in info
    assert info["numpy"] and info["numba"] and info["scipy"]
    assert info["cpu"] and info["simd"] == simd_level()
    assert set(LIBRARIES) <= set(info)


def test_same_build_has_no_differences_and_changes_are_named():
    info = build_info()
    assert build_differences(info) == []
    other = dict(info, numpy="1.0.0", simd="SSE42")
    lines = build_differences(other)
    assert any(line.startswith("numpy ") and "1.0.0 in the run" in line for line in lines)
    assert any(line.startswith("simd ") for line in lines)
    assert len(lines) == 2
    assert build_differences(None) == [
        "the run does not record its build (made by an older evorob)"
    ]


def _cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out


def test_show_and_resume_warn_when_the_build_differs(tmp_path, capsys):
    code, _ = _cli(
        ["evolve", "demo", "--preset", "smoke", "--out", str(tmp_path), "--no-progress"], capsys
    )
    assert code in (0, None)
    run = next((tmp_path / "demo").iterdir())
    info = json.loads((run / "run.json").read_text())
    assert info["build"]["numpy"] == build_info()["numpy"]
    code, out = _cli(["show", str(run)], capsys)
    assert code in (0, None) and "built with" in out and "warning" not in out
    info["build"]["numpy"] = "0.0.1"
    (run / "run.json").write_text(json.dumps(info))
    for command in (["show", str(run)], ["resume", str(run), "--no-progress"]):
        code, out = _cli(command, capsys)
        assert code in (0, None)
        assert "warning" in out and "numpy" in out and "0.0.1 in the run" in out
