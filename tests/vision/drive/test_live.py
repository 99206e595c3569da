"""Live commands from a folder played as a camera (and the camera's error paths)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import typer
from PIL import Image
from typer.testing import CliRunner

from evorob.cli.vision_drive import live
from evorob.errors import ConfigError, DataError
from evorob.vision.drive.live import CameraFrames, FolderFrames, import_cv2, run_live
from evorob.vision.drive.navigate import CASES, Navigator
from evorob.vision.drive.perception import BaselinePerception
from evorob.vision.perception.baselines import BASELINES
from evorob.vision.world.camera import Camera

CAMERA = Camera(pitch_deg=39.5)


def _frames(folder, n=4, size=(320, 240), colour=False):
    rng = np.random.default_rng(1)
    folder.mkdir(exist_ok=True)
    for i in range(n):
        img = np.clip(90 + 10 * rng.standard_normal((size[1], size[0])), 0, 255)
        # A bright box coming closer frame by frame, then standing still.
        bottom = 120 + 30 * min(i, 3)
        img[bottom - 60 : bottom, size[0] // 3 : 2 * size[0] // 3] = 210
        img = img.astype(np.uint8)
        if colour:
            img = np.repeat(img[..., None], 3, axis=2)
        Image.fromarray(img).save(folder / f"frame_{i:03d}.png")
    return folder


def test_folder_frames_give_one_json_line_per_frame(tmp_path):
    source = FolderFrames(_frames(tmp_path / "f", n=5, colour=True), (320, 240), fps=0)
    lines: list[str] = []
    stats = run_live(
        source,
        BaselinePerception(BASELINES["seed"]),
        Navigator(CAMERA),
        lines.append,
        display=False,
    )
    assert stats.frames == 5 and stats.fps > 0 and stats.perception_ms > 0
    records = [json.loads(line) for line in lines]
    assert [r["frame"] for r in records] == [0, 1, 2, 3, 4]
    for r in records:
        assert r["case"] in CASES and len(r["rows"]) == 12
        assert r["speed"] >= 0 and isinstance(r["turn"], float)
    assert sum(stats.cases.values()) == 5
    # The box's bottom edge (row 209) in the lower fifth halts the robot once two
    # consecutive frames agree (the minimum filter): on the last frame, not before.
    assert records[3]["case"] != "near"
    assert records[4]["case"] == "near" and records[4]["speed"] == 0.0


def test_folder_frames_loop_and_max_frames(tmp_path):
    source = FolderFrames(_frames(tmp_path / "f", n=2), (320, 240), fps=0, loop=True)
    stats = run_live(
        source,
        BaselinePerception(BASELINES["horswill"]),
        Navigator(CAMERA),
        None,
        max_frames=5,
        display=False,
    )
    assert stats.frames == 5


def test_folder_frames_of_another_size_need_resize(tmp_path):
    folder = _frames(tmp_path / "f", n=1, size=(640, 480))
    with pytest.raises(DataError, match=r"frame_000\.png.*640 x 480.*--resize"):
        next(iter(FolderFrames(folder, (320, 240), fps=0)))
    image = next(iter(FolderFrames(folder, (320, 240), fps=0, resize=True)))
    assert image.shape == (240, 320) and image.dtype == np.uint8


def test_bad_folders_are_errors(tmp_path):
    with pytest.raises(DataError, match="not a folder"):
        FolderFrames(tmp_path / "missing", (320, 240))
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="no images"):
        FolderFrames(tmp_path / "empty", (320, 240))
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "x.png").write_bytes(b"not a png")
    with pytest.raises(DataError, match=r"x\.png: cannot read"):
        next(iter(FolderFrames(tmp_path / "bad", (320, 240))))


def test_frames_must_match_the_camera_model(tmp_path):
    source = FolderFrames(_frames(tmp_path / "f", n=1, size=(160, 120)), (160, 120), fps=0)
    with pytest.raises(DataError, match="160 x 120"):
        run_live(
            source, BaselinePerception(BASELINES["seed"]), Navigator(CAMERA), None, display=False
        )


def test_missing_opencv_names_the_camera_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)
    with pytest.raises(ConfigError, match=r"evorob\[camera\]"):
        import_cv2()
    with pytest.raises(ConfigError, match="camera"):
        CameraFrames(0, (320, 240))


def test_camera_that_does_not_open_is_an_error():
    pytest.importorskip("cv2")
    with pytest.raises(ConfigError, match="cannot open"):
        CameraFrames(97, (320, 240))


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command("live")(live)
    app.command("unused")(lambda: None)
    return app


def test_cli_live_prints_json_lines(tmp_path):
    folder = _frames(tmp_path / "f")
    result = CliRunner().invoke(
        _app(),
        ["live", "--program", "lorigo", "--frames", str(folder), "--fps", "0", "--no-display"],
    )
    assert result.exit_code == 0, result.output
    records = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    assert len(records) == 4
    assert "frames/s" in result.output


def test_cli_live_argument_errors(tmp_path):
    runner = CliRunner()
    for args, message in [
        (["live"], "exactly one"),
        (["live", "--camera", "0", "--frames", str(tmp_path)], "exactly one"),
        (["live", "--program", "truth", "--frames", str(tmp_path)], "truth"),
    ]:
        result = runner.invoke(_app(), args)
        assert isinstance(result.exception, ConfigError), result.output
        assert message in str(result.exception)


class _Receiver:
    """A mock motor driver: a UDP socket on 127.0.0.1 collecting command lines."""

    def __init__(self):
        import socket

        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)
        self.port = self.sock.getsockname()[1]

    def lines(self, n_max=1000, quiet=0.3):

        out = []
        self.sock.settimeout(quiet)
        try:
            while len(out) < n_max:
                out.append(self.sock.recv(256).decode("ascii"))
        except TimeoutError:
            pass
        return out

    def close(self):
        self.sock.close()


def test_command_lines_and_udp_address_parsing():
    from evorob.vision.drive.live import command_line, parse_udp

    assert command_line(3, 0.25, -0.1) == "DRIVE 3 0.2500 -0.1000\n"
    assert command_line(4, None) == "STOP 4\n"
    assert parse_udp("9000") == ("127.0.0.1", 9000)
    assert parse_udp(":9000") == ("127.0.0.1", 9000)
    assert parse_udp("10.0.0.2:7") == ("10.0.0.2", 7)
    with pytest.raises(ConfigError, match="--udp"):
        parse_udp("host:notaport")
    with pytest.raises(ConfigError, match=r"1\.\.65535"):
        parse_udp("0")


def test_udp_stream_sends_a_command_per_frame_and_stops_at_the_end(tmp_path):
    from evorob.vision.drive.live import CommandStream, UdpSink

    rx = _Receiver()
    try:
        folder = _frames(tmp_path / "f")
        nav = Navigator(CAMERA)
        perception = BaselinePerception(BASELINES["seed"])
        with CommandStream([UdpSink("127.0.0.1", rx.port)], watchdog_s=5.0) as stream:
            run_live(FolderFrames(folder, (320, 240), fps=0), perception, nav, None,
                     display=False, stream=stream)  # fmt: skip
        lines = rx.lines()
    finally:
        rx.close()
    assert [ln.split()[0] for ln in lines] == ["DRIVE"] * 4 + ["STOP"]
    assert [int(ln.split()[1]) for ln in lines] == list(range(5))  # sequence numbers
    v, w = (float(x) for x in lines[0].split()[2:])
    assert 0.0 <= v <= 0.3 and abs(w) <= 0.8


def test_watchdog_sends_stop_when_frames_stop(tmp_path):
    import time

    from evorob.vision.drive.live import CommandStream, UdpSink

    rx = _Receiver()
    frame = np.full((240, 320), 90, np.uint8)

    def stalling():
        # Two frames, then the camera hangs for longer than the watchdog's timeout.
        yield frame
        yield frame
        time.sleep(0.6)
        yield frame

    try:
        stream = CommandStream([UdpSink("127.0.0.1", rx.port)], watchdog_s=0.2).start()
        nav = Navigator(CAMERA)
        perception = BaselinePerception(BASELINES["seed"])
        run_live(stalling(), perception, nav, None, display=False, stream=stream)
        stream.close()
        lines = rx.lines()
    finally:
        rx.close()
    kinds = [ln.split()[0] for ln in lines]
    # A DRIVE per frame, the watchdog's STOP(s) during the stall between the second and the
    # third, and a final STOP. (On a loaded machine a slow frame may also earn a STOP
    # elsewhere: that is the watchdog working, so only the stall's STOP is required.)
    assert set(kinds) <= {"DRIVE", "STOP"}
    drives = [i for i, k in enumerate(kinds) if k == "DRIVE"]
    assert len(drives) == 3
    assert "STOP" in kinds[drives[1] + 1 : drives[2]]
    assert kinds[-1] == "STOP"


def test_serial_path_gets_the_same_lines_and_ours_runs_live(tmp_path):
    from evorob.vision.drive.freespace import FreeSpaceNavigator
    from evorob.vision.drive.live import CommandStream, LineSink

    folder = _frames(tmp_path / "f")
    out = tmp_path / "tty"
    nav = FreeSpaceNavigator(CAMERA)
    perception = BaselinePerception(BASELINES["seed"])
    with CommandStream([LineSink(out)], watchdog_s=0) as stream:
        stats = run_live(FolderFrames(folder, (320, 240), fps=0), perception, nav, None,
                         display=False, stream=stream)  # fmt: skip
    lines = out.read_text().splitlines()
    assert stats.frames == 4 and len(lines) == 5 and lines[-1] == "STOP 4"
    with pytest.raises(ConfigError, match="--serial"):
        LineSink(tmp_path / "no" / "such" / "dir")


def test_cli_live_streams_to_udp(tmp_path):
    rx = _Receiver()
    try:
        folder = _frames(tmp_path / "f")
        result = CliRunner().invoke(
            _app(),
            ["live", "--program", "seed", "--frames", str(folder), "--fps", "0", "--no-display",
             "--udp", f"127.0.0.1:{rx.port}", "--controller", "ours"],
        )  # fmt: skip
        lines = rx.lines()
    finally:
        rx.close()
    assert result.exit_code == 0, result.output
    assert len(lines) == 5 and lines[-1].startswith("STOP")
