"""Off-screen video of rollouts: frames at video rate, the truck in view, the comparison, PNG frames, errors.

On a CPU these render through Mesa's llvmpipe (MUJOCO_GL=egl, chosen in conftest before mujoco is imported).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from mjsusp.app import gl
from mjsusp.app.render import VideoSpec, ffmpeg_mediapy, layout, make_film, render_png, render_video
from mjsusp.rollout import RunSpec

SPEC = RunSpec(mode="linear", controller="passive", cargo=9000.0, road="rough", speed=20.0, duration=2.0)
SMALL = VideoSpec(width=160, height=120, fps=30.0)
TRUCK_SHARE = 0.02  # of a picture's pixels, at least, showing the truck's geoms
RUN = ("render", "--cargo", "9000", "--road", "rough", "--duration", "1")


@pytest.fixture(scope="module")
def video(tmp_path_factory) -> np.ndarray:
    path = tmp_path_factory.mktemp("render") / "truck.mp4"
    assert render_video(SPEC, path, SMALL, progress=False) == path
    return ffmpeg_mediapy().read_video(path)


@pytest.mark.slow
def test_video_has_a_frame_every_thirtieth_of_a_second(video):
    assert video.shape == (60, 120, 160, 3)
    assert video.metadata.fps == pytest.approx(30.0)


def test_video_is_not_blank_and_moves(video):
    assert min(float(frame.std()) for frame in video) > 20.0
    first, last = video[0].astype(int), video[-1].astype(int)
    assert np.abs(first - last).mean() > 2.0


@pytest.mark.parametrize("camera", ["chase", "side"])
def test_truck_is_in_view(camera):
    with make_film(SPEC, VideoSpec(camera=camera, width=160, height=120), times=[0.0, 1.9]) as film:
        for k in range(len(film)):
            segments = film.segmentation(k)
            assert segments.shape == (120, 160)
            assert np.isin(segments, film.view.truck_geoms).mean() > TRUCK_SHARE, (camera, k)


def test_wheels_turn_with_the_distance_travelled():
    with make_film(SPEC, SMALL, times=[0.0, 1.0]) as film:
        view, footage = film.view, film.footage[0]
        for axle in ("front", "rear"):
            spin = view.model.joint(f"spin_{axle}").qposadr[0]
            radius = getattr(footage.run.truck_model.truck, axle).wheel_radius
            view.pose(footage.poses[1])
            assert view.data.qpos[spin] == pytest.approx(footage.poses[1][0] / radius)
            assert footage.poses[1][0] == pytest.approx(20.0, rel=0.01)  # x after 1 s at 20 m/s


def test_compare_stacks_two_trucks_under_their_controllers():
    with make_film(
        SPEC, VideoSpec(camera="side", width=160, height=120), compare="ride_quality_half", times=[1.5]
    ) as film:
        assert [footage.label for footage in film.footage] == ["passive", "ride_quality_half"]
        segments = film.segmentation(0)
        for row, height in film.layout.panels:
            assert np.isin(segments[row : row + height], film.view.truck_geoms).mean() > TRUCK_SHARE
        assert film.frame(0).shape == (120, 160, 3)
        passive, active = (footage.poses[0] for footage in film.footage)
        assert not np.allclose(passive, active)  # the same road, another controller: another motion
        assert passive[0] == pytest.approx(active[0])  # side by side along the road


def test_frames_follow_fps_slowdown_and_start():
    times = VideoSpec(fps=30.0, slowdown=4.0, start=0.5).frame_times(2.0)
    assert times.size == 180
    np.testing.assert_allclose(np.diff(times), 1.0 / 120.0)
    assert times[0] == 0.5
    with pytest.raises(ValueError, match="start"):
        VideoSpec(start=3.0).frame_times(2.0)


def test_layout_puts_the_strip_under_stacked_panels():
    stacked = layout(VideoSpec(width=640, height=480, strip=True), runs=2)
    assert stacked.strip == 144
    assert stacked.panels == ((0, 168), (168, 168))
    assert layout(VideoSpec(width=160, height=120), runs=1).panels == ((0, 120),)


def test_png_frame_with_strip(tmp_path):
    path = render_png(
        SPEC, tmp_path / "frame.png", 1.0, VideoSpec(width=200, height=150, strip=True), compare="ride_quality_half"
    )
    image = ffmpeg_mediapy().read_image(path)
    assert image.shape == (150, 200, 3)
    strip = image[-layout(VideoSpec(height=150, strip=True), 2).strip :]
    assert strip.std() > 10.0  # curves and axes, not a blank band


def test_bad_values_are_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="cameras: chase, side"):
        make_film(SPEC, VideoSpec(camera="top", width=160, height=120))
    with pytest.raises(ValueError, match="even"):
        render_video(SPEC, tmp_path / "odd.mp4", VideoSpec(width=161, height=120))
    with pytest.raises(ValueError, match=r"\.mp4"):
        render_video(SPEC, tmp_path / "video.avi", SMALL)
    with pytest.raises(ValueError, match="width"):
        VideoSpec(width=8).check()
    assert not list(tmp_path.iterdir())


def test_cli_bad_camera_and_unwritable_output_exit_2(cli, tmp_path):
    bad_camera = cli(*RUN, "--controller", "passive", "--camera", "top", "--out", str(tmp_path / "x.mp4"))
    assert bad_camera.returncode == 2
    assert bad_camera.stderr.strip().splitlines() == ["mjsusp: unknown camera 'top' (cameras: chase, side)"]
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    unwritable = cli(*RUN, "--controller", "passive", "--out", str(blocker / "x.mp4"))
    assert unwritable.returncode == 2
    assert len(unwritable.stderr.strip().splitlines()) == 1 and "not writable" in unwritable.stderr
    assert "Traceback" not in bad_camera.stderr + unwritable.stderr


def test_cli_frame_writes_a_png_of_the_given_size(cli, tmp_path):
    out = tmp_path / "frame.png"
    result = cli(
        *RUN,
        "--controller",
        "ride_quality_half",
        "--frame",
        "0.5",
        "--width",
        "96",
        "--height",
        "64",
        "--camera",
        "side",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    assert f"wrote {out}" in result.stdout
    assert ffmpeg_mediapy().read_image(out).shape == (64, 96, 3)


@pytest.mark.skipif(gl.works("osmesa"), reason="OSMesa works here: no error to see")
def test_cli_names_the_library_when_the_backend_does_not_load(tmp_path):
    env = dict(os.environ, MUJOCO_GL="osmesa")
    result = subprocess.run(
        [sys.executable, "-m", "mjsusp.app.cli", *RUN, "--controller", "passive", "--out", str(tmp_path / "x.mp4")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "libosmesa6" in lines[0], result.stderr


def test_no_backend_leaves_mujoco_gl_unset_and_names_the_packages(monkeypatch):
    monkeypatch.delitem(sys.modules, "mujoco")  # as before mujoco's import (restored afterwards)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(gl, "works", lambda backend: False)
    assert gl.choose_backend() == ""
    assert "MUJOCO_GL" not in os.environ
    message = str(gl.backend_error("", RuntimeError("no display")))
    assert "\n" not in message and "libegl1" in message and "libosmesa6" in message
    monkeypatch.setattr(gl, "works", lambda backend: backend == "osmesa")
    assert gl.choose_backend() == "osmesa" and os.environ["MUJOCO_GL"] == "osmesa"
