"""What drives write: trajectory plots, camera videos, comparison tables, the CLI."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import typer
from PIL import Image
from typer.testing import CliRunner

from evorob.cli.vision_drive import compare, drive
from evorob.errors import ConfigError
from evorob.vision.drive.compare import compare as run_compare
from evorob.vision.drive.compare import summarise
from evorob.vision.drive.loop import DriveConfig
from evorob.vision.drive.loop import drive as run_drive
from evorob.vision.drive.perception import GroundTruth
from evorob.vision.drive.plots import plot_trajectory
from evorob.vision.drive.video import CameraVideo
from evorob.vision.drive.world import add_box, straight_world

CONFIG = DriveConfig.from_preset("smoke")


@pytest.fixture(scope="module")
def boxed():
    return add_box(straight_world(CONFIG.robot.camera, length=6.0), 2.0, 0.0)


def test_trajectory_plot_and_gif_video(tmp_path, boxed):
    video = CameraVideo(tmp_path / "camera.gif", CONFIG.navigation, every=2)
    config = CONFIG.replace({"minutes": 2 / 60})
    result = run_drive(boxed, GroundTruth(), config, np.random.default_rng(0), frame_hook=video)
    video.close()
    with Image.open(tmp_path / "camera.gif") as gif:
        assert gif.size == (320, 240)
        assert gif.n_frames == 10  # 20 periods, one frame in two
    plot_trajectory(result, tmp_path / "trajectory.png")
    with Image.open(tmp_path / "trajectory.png") as png:
        assert png.size[0] > 300
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_mp4_video(tmp_path, boxed):
    pytest.importorskip("imageio_ffmpeg")
    video = CameraVideo(tmp_path / "camera.mp4", CONFIG.navigation)
    run_drive(
        boxed,
        GroundTruth(),
        CONFIG.replace({"minutes": 1 / 60}),
        np.random.default_rng(0),
        frame_hook=video,
    )
    video.close()
    import imageio.v2 as iio

    # (list() would ask the reader's length, which is infinite for FFMPEG.)
    frames = [f for f in iio.get_reader(tmp_path / "camera.mp4", format="FFMPEG")]
    assert len(frames) == 10 and frames[0].shape == (240, 320, 3)


def test_video_suffix_is_checked(tmp_path):
    with pytest.raises(ConfigError, match=r"\.mp4 or \.gif"):
        CameraVideo(tmp_path / "camera.avi", CONFIG.navigation)


def test_compare_records_failures_and_summarises(tmp_path):
    config = CONFIG.replace({"minutes": 2 / 60})
    rows, summary = run_compare(
        ["truth", "no-such-perception"], [0], config, tmp_path, trajectories=False
    )
    assert rows[0]["perception"] == "truth" and not rows[0]["error"]
    assert "no-such-perception" in rows[1]["error"]
    with open(tmp_path / "drives.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [r["perception"] for r in table] == ["truth", "no-such-perception"]
    assert (tmp_path / "summary.md").read_text().startswith("| controller | perception |")
    assert (tmp_path / "comparison.png").exists()
    assert (tmp_path / "summary.csv").exists()
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["summary"][0]["perception"] == "truth"
    assert summary[0]["worlds"] == 1 and summary[1]["failed"] == 1


def _row(world, seed, distance, collisions, perception="p", controller="ours", **kw):
    row = {"controller": controller, "perception": perception, "world": world, "seed": seed,
           "distance_m": distance, "collisions": collisions, "halts": 0, "halted_s": 6.0,
           "time_s": 60.0, "progress_m": 8.0, "route_m": 16.0, "reached": 0,
           "time_to_goal_s": "", "perception_ms": 1.0}  # fmt: skip
    row.update(kw)
    return row


def test_summary_mean_distance_between_collisions_is_total_over_total():
    rows = [_row(0, 0, 4.0, 1), _row(0, 1, 4.0, 0), _row(1, 0, 8.0, 2), _row(1, 1, 8.0, 1)]
    (s,) = summarise(rows)
    assert s["mdbc_m"] == pytest.approx(24.0 / 4)
    assert s["worlds"] == 2 and s["seeds"] == 2 and s["drives"] == 4
    assert s["halted_share"] == pytest.approx(0.1)
    assert s["progress"] == pytest.approx(0.5)
    assert s["collision_free_worlds"] == 0  # each world collided in some seed
    # Collisions per 100 m: per world the mean over its seeds, then the mean over worlds.
    assert s["collisions_per_100m"] == pytest.approx(((25 + 0) / 2 + (25 + 12.5) / 2) / 2)
    # Intervals over worlds follow evorob.stats: none below 3 worlds.
    assert math.isnan(s["collisions_per_100m_lo"])
    (s3,) = summarise([*rows, _row(2, 0, 10.0, 0), _row(2, 1, 10.0, 0)])
    assert s3["collisions_per_100m_lo"] < s3["collisions_per_100m"] < s3["collisions_per_100m_hi"]


def test_t_interval_and_paired_verdicts():
    from evorob.vision.drive.compare import paired, t_interval

    mean, lo, _hi = t_interval([1.0, 2.0, 3.0])
    assert mean == 2.0 and lo == pytest.approx(2 - 4.303 * (1 / 3**0.5), abs=1e-3)
    assert math.isnan(t_interval([1.0])[1])
    worse = [_row(w, 0, 10.0, 3 + w % 2, perception="bad") for w in range(5)]
    good = [_row(w, 0, 10.0, 0, perception="good") for w in range(5)]
    assert paired(worse + good, "good", "bad", "ours")["verdict"] == "good better"
    same = [_row(w, 0, 10.0, w % 2, perception="same") for w in range(5)]
    other = [_row(w, 0, 10.0, (w + 1) % 2, perception="other") for w in range(5)]
    assert paired(same + other, "same", "other", "ours")["verdict"] == "tie"


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command("drive")(drive)
    app.command("compare")(compare)
    return app


def test_cli_drive_writes_plot_video_metrics(tmp_path):
    result = CliRunner().invoke(
        _app(),
        ["drive", "--program", "truth", "--world", "2", "--minutes", "0.05", "--video", "gif",
         "--preset", "smoke", "--out", str(tmp_path)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    folder = tmp_path / "ours-truth-world2"
    for name in ("trajectory.png", "camera.gif", "metrics.json", "trace.csv", "drive.toml"):
        assert (folder / name).is_file(), name
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["time_s"] == pytest.approx(3.0) and metrics["world"] == 2
    assert len((folder / "trace.csv").read_text().splitlines()) == 31


def test_cli_rejects_bad_arguments(tmp_path):
    runner = CliRunner()
    for args, message in [
        (["drive", "--program", "nope", "--out", str(tmp_path)], "nope"),
        (["drive", "--minutes", "-1", "--out", str(tmp_path)], "minutes"),
        (["drive", "--video", "avi", "--preset", "smoke", "--out", str(tmp_path)], "video"),
        (["compare", "--worlds", "0", "--out", str(tmp_path)], "worlds"),
    ]:
        result = runner.invoke(_app(), args)
        assert isinstance(result.exception, ConfigError), (args, result.output)
        assert message in str(result.exception)


def test_compare_in_worker_processes_equals_in_process(tmp_path):
    config = CONFIG.replace({"minutes": 2 / 60})
    here, _ = run_compare(["truth", "seed"], [1], config, tmp_path / "a", trajectories=False)
    there, _ = run_compare(
        ["truth", "seed"], [1], config, tmp_path / "b", workers=2, trajectories=False
    )
    keys = ("perception", "world", "distance_m", "collisions", "halts", "progress_m", "error")
    assert [{k: r[k] for k in keys} for r in there] == [{k: r[k] for k in keys} for r in here]


def test_compare_resumes_a_stopped_study_and_refuses_another(tmp_path, monkeypatch):
    import evorob.vision.drive.compare as cmp

    config = CONFIG.replace({"minutes": 2 / 60})
    first, _ = run_compare(["truth"], [0, 1], config, tmp_path, seeds=[0, 1], trajectories=False)
    # Stopped after three drives: drives.csv lost its last row.
    with open(tmp_path / "drives.csv") as fh:
        lines = fh.read().splitlines(keepends=True)
    (tmp_path / "drives.csv").write_text("".join(lines[:-1]))
    ran = []
    real = cmp.drive_one
    monkeypatch.setattr(cmp, "drive_one", lambda *a, **k: ran.append(a[1:4]) or real(*a, **k))
    again, _ = run_compare(["truth"], [0, 1], config, tmp_path, seeds=[0, 1], trajectories=False)
    assert ran == [(1, config, 1)]  # only the missing drive ran
    keys = ("perception", "world", "seed", "distance_m", "collisions", "progress_m")
    assert [{k: r[k] for k in keys} for r in again] == [{k: r[k] for k in keys} for r in first]
    # Another study in the same folder is refused (nothing overwritten), unless fresh.
    other = config.replace({"minutes": 1 / 60})
    with pytest.raises(ConfigError, match=r"study\.json.*config"):
        run_compare(["truth"], [0, 1], other, tmp_path, seeds=[0, 1], trajectories=False)
    assert len((tmp_path / "drives.csv").read_text().splitlines()) == 5
    ran.clear()
    run_compare(["truth"], [0], other, tmp_path, seeds=[0], trajectories=False, fresh=True)
    assert ran == [(0, other, 0)]
