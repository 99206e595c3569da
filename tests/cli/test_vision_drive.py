"""The driving commands' check of the training camera against the robot's mount."""

from __future__ import annotations

import io
from types import SimpleNamespace

import pytest
import tomli_w
from rich.console import Console

from evorob.cli import common
from evorob.cli.vision_drive import _check_mount, trained_mount


def test_plain_renders_use_the_configured_camera_for_every_frame():
    scenes = {"randomise": False, "camera": {"pitch_deg": 31.0, "height_m": 0.6}}
    assert trained_mount(scenes) == ((31.0, 31.0), (0.6, 0.6))


def test_randomised_renders_draw_the_pitch_and_ignore_the_camera_pitch():
    scenes = {
        "randomise": True,
        "camera": {"pitch_deg": 39.5, "height_m": 0.6},
        "randomisation": {"pitch_deg": [25.0, 45.0], "height_jitter_m": 0.1},
    }
    (p_lo, p_hi), (h_lo, h_hi) = trained_mount(scenes)
    assert (p_lo, p_hi) == (25.0, 45.0)
    assert (h_lo, h_hi) == pytest.approx((0.5, 0.7))
    # Missing keys take the defaults: randomised, 25-45 degrees.
    assert trained_mount({})[0] == (25.0, 45.0)


@pytest.fixture
def notes(monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(common, "err_console", Console(file=out, width=300))
    return out


def _run(tmp_path, data: dict) -> SimpleNamespace:
    (tmp_path / "config.toml").write_text(tomli_w.dumps({"data": data}))
    (tmp_path / "best.txt").write_text("rpb: 1.0\n")
    return SimpleNamespace(source=str(tmp_path / "best.txt"), name="evolved:run")


def _robot(pitch: float, height: float = 0.6) -> SimpleNamespace:
    return SimpleNamespace(
        robot=SimpleNamespace(camera=SimpleNamespace(pitch_deg=pitch, height_m=height))
    )


def test_a_note_names_both_mounts_when_the_robot_lies_outside_the_training_range(tmp_path, notes):
    perception = _run(tmp_path, {"scenes": {"randomise": False, "camera": {"pitch_deg": 31.0}}})
    _check_mount(perception, _robot(39.5))
    text = notes.getvalue()
    assert "pitch 31 deg" in text and "the robot's is pitch 39.5 deg" in text


def test_no_note_when_randomised_training_covered_the_robots_mount(tmp_path, notes):
    perception = _run(tmp_path, {"scenes": {"randomise": True}})
    _check_mount(perception, _robot(39.5))
    assert notes.getvalue() == ""
    _check_mount(perception, _robot(50.0))
    assert "pitch 25-45 deg" in notes.getvalue()


def test_no_note_for_a_program_trained_on_photographs_only(tmp_path, notes):
    perception = _run(tmp_path, {"folders": ["photos"], "scenes": {"randomise": False}})
    _check_mount(perception, _robot(39.5))
    assert notes.getvalue() == ""
