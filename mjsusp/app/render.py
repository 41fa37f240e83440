"""Off-screen video of rollouts: the truck on its road, filmed by the model's cameras at video rate.

Importing this module chooses MuJoCo's OpenGL backend (:func:`mjsusp.app.gl.choose_backend`: ``MUJOCO_GL=egl``
where EGL works, on the GPU of a GPU machine or through Mesa's llvmpipe on a CPU, else ``osmesa``) before it
imports mujoco. Where mujoco was imported earlier, set ``MUJOCO_GL`` before that import.

How a video is made
-------------------
1. The run, and with ``compare`` a second run under another controller (same road, cargo, speed, mode and
   vehicle), is simulated by :func:`mjsusp.sim.rollout.run_steps`. A recorder keeps the truck's pose, the joint
   positions ``x, z_cg, theta, susp_defl_f, susp_defl_r`` of the trace (the ``*_pos`` joint sensors), at the
   physics step nearest each frame's time, and the trace at the run's log rate for the strip.
2. Each frame sets those joints on a display copy of the model, the wheels' spin angles kinematically
   (distance / wheel radius: nothing drives the spin joints), runs ``mj_forward`` and renders through
   ``mujoco.Renderer``.

Timing: frames at ``fps`` whatever the physics step; with ``slowdown`` s, video time T shows simulated time
``start + T/s`` (frame k: ``start + k/(fps·s)``).

Cameras: the model's ``chase`` and ``side`` follow the truck along the road (MJCF ``trackcom``); here they keep
the road's mean level over ``LEVEL_SPAN`` instead of following the body's heave, so heave and pitch show
against the frame. A picture lower than the frame (a panel, or above the strip) is a wide crop: its vertical
field of view is the camera's scaled by √(picture height / frame height) in tangent, between keeping the
horizontal field (which would crop a tall load) and keeping the vertical one (which would shrink the truck).

Comparison: stacked panels, the run above and the compare run below, each labelled with its controller. (A
second truck on a parallel lane would hide behind the first in the side view.)

Strip (``strip``): the frame's lower part plots the heave acceleration of the CG and the active forces of the
run(s) over the video's window, drawn once with matplotlib (Agg); each frame fades what is still to come and
marks the present.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import os
import tempfile
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjsusp.app.gl import GLBackendError, backend_error, choose_backend
from mjsusp.core import defaults
from mjsusp.core.errors import InputError, shown
from mjsusp.core.signals import termination_deferred, terminations_exit

BACKEND = choose_backend()  # before mujoco is imported (here, or by mjsusp.model.mjcf and mjsusp.sim.rollout below)

try:
    import mujoco  # noqa: E402
except (ImportError, AttributeError, OSError) as _error:  # e.g. MUJOCO_GL=osmesa without libOSMesa
    raise backend_error(BACKEND, _error) from None

from mjsusp.model.mjcf import AXLES, TruckModel, axle_parameters, joint_address  # noqa: E402
from mjsusp.sim.rollout import (  # noqa: E402
    TRACE_COLUMNS,
    Chunk,
    PreparedRun,
    RunSpec,
    TraceRecorder,
    output_file,
    prepare,
    run_recorded,
)

__all__ = [
    "BACKEND",
    "Film",
    "Footage",
    "GLBackendError",
    "TruckView",
    "VideoSpec",
    "ffmpeg_mediapy",
    "make_film",
    "render_png",
    "render_video",
]

POSE_COLUMNS = ("x", "z_cg", "theta", "susp_defl_f", "susp_defl_r")  # trace columns that pose the truck
LEVEL_SPAN = 20.0  # m of road around the CG whose mean height the cameras keep
LEVEL_POINTS = 41
MIN_SIZE, MAX_SIZE = 16, 4096  # px, frame width and height
STRIP_SHARE = 0.3  # of the frame's height, the strip's
LABEL_SHARE = 1 / 22  # label font size / frame height
LABEL_MIN = 8  # px, smallest label font
RUN_COLOURS = ((31, 119, 180), (214, 39, 40))  # the run's and the compare run's labels and curves
FADE = 0.75  # the strip's future: this share of white
VIDEO_SUFFIX, IMAGE_SUFFIX = ".mp4", ".png"
MAX_FPS = defaults.MAX_FPS  # frames per second of video (the reasons beside the values in mjsusp.core.defaults)
MAX_FRAMES = defaults.MAX_FRAMES  # frames of a video


@dataclass(frozen=True)
class VideoSpec:
    """How to film a run.

    Attributes
    ----------
    camera : str
        A camera of the model: ``chase`` (behind and above) or ``side`` (the pitch in view).
    width, height : int
        Frame size, px (even for a video: H.264 with 4:2:0 chroma).
    fps : float
        Frames per second of video, Hz.
    slowdown : float
        Video seconds per simulated second (1: real time; 4: a quarter of real speed).
    start : float
        Simulated time of the first frame, s.
    strip : bool
        Plot heave acceleration and actuator forces under the picture.
    """

    camera: str = "chase"
    width: int = 640
    height: int = 480
    fps: float = 30.0
    slowdown: float = 1.0
    start: float = 0.0
    strip: bool = False

    def check(self) -> None:
        """Raise ValueError naming the first bad value."""
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not MIN_SIZE <= value <= MAX_SIZE:
                raise InputError(f"{name} must be a whole number of pixels, {MIN_SIZE} to {MAX_SIZE}, got {value!r}")
        for name in ("fps", "slowdown"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive number, got {value!r}")
        if self.fps > MAX_FPS:
            raise InputError(f"fps {shown(self.fps)} is too high (at most {MAX_FPS:g} frames per second of video)")
        if not (isinstance(self.start, (int, float)) and math.isfinite(self.start) and self.start >= 0):
            raise InputError(f"start must be a number of seconds >= 0, got {self.start!r}")

    def frame_times(self, duration: float) -> np.ndarray:
        """Simulated time of each frame, s: ``start + k/(fps·slowdown)`` below ``duration``."""
        rate = self.fps * self.slowdown
        frames = (duration - self.start) * rate + 1e-9
        if not (math.isfinite(frames) and frames < MAX_FRAMES + 1):
            raise InputError(
                f"a video of {shown(duration - self.start)} s at fps {self.fps:g} and slowdown {self.slowdown:g} has "
                f"{math.floor(frames) if math.isfinite(frames) else frames:,} frames, at most {MAX_FRAMES:,}"
            )
        count = math.floor(frames)
        if count < 1:
            raise InputError(f"start {self.start:g} s leaves no frame of a {duration:g} s run")
        return self.start + np.arange(count) / rate


# ------------------------------------------------------------------------------------------------ recording


class PoseRecorder:
    """The truck's pose (``POSE_COLUMNS``) at the given physics steps (sorted), from a run's chunks."""

    def __init__(self, steps: np.ndarray) -> None:
        self._steps = np.asarray(steps, dtype=int)
        self._next = 0
        self._rows: list[np.ndarray] = []

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        end = np.searchsorted(self._steps, chunk.start + chunk.size)  # snapshots start … start + size − 1
        if end > self._next:
            rows = self._steps[self._next : end] - chunk.start
            self._rows.append(np.column_stack([chunk.columns[name][rows] for name in POSE_COLUMNS]))
            self._next = int(end)

    def poses(self) -> np.ndarray:
        """(steps, len(POSE_COLUMNS))."""
        return np.vstack(self._rows) if self._rows else np.empty((0, len(POSE_COLUMNS)))


@dataclass(frozen=True, eq=False)
class Footage:
    """One run as a video shows it.

    Attributes
    ----------
    run : PreparedRun
    times : numpy.ndarray
        Simulated time of each frame, s.
    poses : numpy.ndarray
        (frames, 5): ``POSE_COLUMNS`` at the physics step nearest each frame (m, m, rad, m, m).
    trace : numpy.ndarray
        The run's trace at its log rate (``TRACE_COLUMNS``).
    """

    run: PreparedRun
    times: np.ndarray
    poses: np.ndarray
    trace: np.ndarray

    @property
    def label(self) -> str:
        """The controller's name."""
        return self.run.design.name

    def column(self, name: str) -> np.ndarray:
        """A trace column by name."""
        return self.trace[:, TRACE_COLUMNS.index(name)]


def shoot(run: PreparedRun, times: np.ndarray, progress: bool | None = None) -> Footage:
    """Simulate ``run`` and keep its pose at ``times`` (s, sorted, within the run) and its trace."""
    steps = np.rint(np.asarray(times, dtype=float) / run.spec.dt).astype(int)
    if steps.size == 0 or steps[0] < 0 or steps[-1] > run.spec.nstep or np.any(np.diff(steps) < 0):
        raise InputError(f"frame times must be sorted and within the run's 0 … {run.spec.duration:g} s")
    poses, trace = PoseRecorder(steps), TraceRecorder()
    run_recorded(run, (poses, trace), progress)
    return Footage(run, np.asarray(times, dtype=float), poses.poses(), trace.trace())


# ---------------------------------------------------------------------------------------------- the picture


class TruckView:
    """A display copy of a truck model, posed from footage and rendered by its cameras.

    Parameters
    ----------
    truck_model : TruckModel
        The run's model (it is copied: the display changes field of view and buffer size).
    width, height : int
        The frame's size, px: the cameras' field of view (``fovy``) applies to the whole frame.
    """

    def __init__(self, truck_model: TruckModel, width: int, height: int) -> None:
        model = copy.deepcopy(truck_model.model)
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        self.model = model
        self.data = mujoco.MjData(model)
        self.width, self.frame_height = width, height
        self.cameras = tuple(model.camera(i).name for i in range(model.ncam))
        chassis = model.body("chassis").id
        self.truck_geoms = np.flatnonzero(model.body_rootid[model.geom_bodyid] == chassis)
        self._truck_model = truck_model
        self._joints = np.array(
            [
                getattr(truck_model, name).qpos
                for name in ("drive", "heave", "pitch", "suspension_front", "suspension_rear")
            ]
        )
        self._spin = [
            (joint_address(model, f"spin_{axle}").qpos, axle_parameters(truck_model.truck, axle).wheel_radius)
            for axle in AXLES
        ]
        mujoco.mj_forward(model, self.data)
        self._rest_height = self.data.cam_xpos[:, 2].copy()  # at qpos = 0, over z = 0
        self._fovy = model.cam_fovy.copy()
        self._renderers: dict[int, mujoco.Renderer] = {}

    def camera_id(self, name: str) -> int:
        """The camera's id; ValueError listing the cameras for an unknown name."""
        if name not in self.cameras:
            raise InputError(f"unknown camera {name!r} (cameras: {', '.join(sorted(self.cameras))})")
        return self.cameras.index(name)

    def pose(self, pose: np.ndarray) -> None:
        """Set the truck to ``pose`` (a row of ``Footage.poses``) and the cameras to the road's level."""
        qpos = self.data.qpos
        qpos[:] = self.model.qpos0
        qpos[self._joints] = pose
        for address, radius in self._spin:
            qpos[address] = pose[0] / radius  # rolling without slip: angle = distance / radius, about +y
        mujoco.mj_forward(self.model, self.data)
        self.data.cam_xpos[:, 2] = self._rest_height + self.road_level(pose[0])

    def road_level(self, drive: float) -> float:
        """Mean road height over ``LEVEL_SPAN`` around the CG after ``drive`` m, m."""
        x = self._truck_model.x_start + drive + np.linspace(-0.5 * LEVEL_SPAN, 0.5 * LEVEL_SPAN, LEVEL_POINTS)
        return float(np.mean(self._truck_model.road_height(x)))

    def open(self, height: int) -> mujoco.Renderer:
        """The renderer of ``height`` × width pictures (made once; GLBackendError if no backend works)."""
        renderer = self._renderers.get(height)
        if renderer is None:
            try:
                with warnings.catch_warnings():  # GLFW warns on stderr before it fails without a display
                    warnings.simplefilter("ignore")
                    renderer = mujoco.Renderer(self.model, height=height, width=self.width)
            except Exception as error:  # a missing library shows as ImportError, OSError, RuntimeError, ...
                raise backend_error(BACKEND, error) from None
            self._renderers[height] = renderer
        return renderer

    def render(self, camera: int, height: int, segmentation: bool = False) -> np.ndarray:
        """The posed truck through ``camera``, ``height`` × width px, a wide crop of the full frame's view.

        Returns RGB (uint8), or with ``segmentation`` the geom id of each pixel (int32, −1: no geom).
        """
        renderer = self.open(height)
        half = 0.5 * math.radians(self._fovy[camera])
        self.model.cam_fovy[camera] = math.degrees(
            2.0 * math.atan(math.tan(half) * math.sqrt(height / self.frame_height))
        )
        if segmentation:
            renderer.enable_segmentation_rendering()
        try:
            renderer.update_scene(self.data, camera=camera)
            image = renderer.render()
        finally:
            renderer.disable_segmentation_rendering()
            self.model.cam_fovy[camera] = self._fovy[camera]
        if segmentation:
            return np.where(image[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), image[..., 0], -1).astype(np.int32)
        return image

    def close(self) -> None:
        """Free the renderers' OpenGL contexts."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()


# ------------------------------------------------------------------------------------------------- the film


@dataclass(frozen=True)
class Layout:
    """Where the panels (row, height, px) and the strip (height, px; 0: none) lie in a frame."""

    panels: tuple[tuple[int, int], ...]
    strip: int


def layout(video: VideoSpec, runs: int) -> Layout:
    """Panels stacked from the top, one a run; the strip (if any) at the bottom."""
    strip = 2 * round(0.5 * STRIP_SHARE * video.height) if video.strip else 0
    picture = video.height - strip
    heights = [picture // runs + (1 if i < picture % runs else 0) for i in range(runs)]
    rows = np.concatenate([[0], np.cumsum(heights)[:-1]]).astype(int)
    return Layout(tuple(zip(rows.tolist(), heights)), strip)


class Film:
    """Recorded runs ready to render, frame by frame.

    Parameters
    ----------
    footage : sequence of Footage
        The run and, with a comparison, the compare run (same frame times).
    view : TruckView
        The display model of the first run (the runs share truck and road).
    video : VideoSpec
    """

    def __init__(self, footage: Sequence[Footage], view: TruckView, video: VideoSpec) -> None:
        self.footage = list(footage)
        self.view = view
        self.video = video
        self.camera = view.camera_id(video.camera)
        self.layout = layout(video, len(self.footage))
        self.times = self.footage[0].times
        self._strip = Strip(self.footage, video, self.layout.strip) if self.layout.strip else None
        self._font = _label_font(video.height)

    def __len__(self) -> int:
        return len(self.times)

    def __enter__(self) -> Film:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def frame(self, k: int) -> np.ndarray:
        """Frame ``k``: (height, width, 3) uint8."""
        canvas = self._compose(k, segmentation=False)
        if self._strip is not None:
            canvas[-self.layout.strip :] = self._strip.draw(float(self.times[k]))
        self._draw_labels(canvas, k)
        return canvas

    def segmentation(self, k: int) -> np.ndarray:
        """Frame ``k`` as geom ids: (height, width) int32, −1 where no geom is (the strip too); no labels."""
        return self._compose(k, segmentation=True)

    def frames(self) -> Iterator[np.ndarray]:
        """Every frame in order."""
        for k in range(len(self)):
            yield self.frame(k)

    def close(self) -> None:
        self.view.close()

    def _compose(self, k: int, segmentation: bool) -> np.ndarray:
        shape = (self.video.height, self.video.width) + (() if segmentation else (3,))
        canvas = np.full(shape, -1 if segmentation else 255, dtype=np.int32 if segmentation else np.uint8)
        for footage, (row, height) in zip(self.footage, self.layout.panels):
            self.view.pose(footage.poses[k])
            canvas[row : row + height] = self.view.render(self.camera, height, segmentation)
        return canvas

    def _draw_labels(self, canvas: np.ndarray, k: int) -> None:
        """Each panel's controller (top left) and the simulated time (top right of the first panel)."""
        from PIL import Image, ImageDraw

        image = Image.fromarray(canvas)
        draw = ImageDraw.Draw(image)
        margin = max(2, self._font.size // 3)
        stroke = max(1, self._font.size // 10)
        for index, (footage, (row, _)) in enumerate(zip(self.footage, self.layout.panels)):
            draw.text(
                (margin, row + margin),
                footage.label,
                font=self._font,
                fill=(255, 255, 255),
                stroke_width=stroke,
                stroke_fill=RUN_COLOURS[index % len(RUN_COLOURS)],
            )
        clock = f"t = {self.times[k]:.2f} s" + (
            f"  (1/{self.video.slowdown:g} speed)" if self.video.slowdown != 1 else ""
        )
        draw.text(
            (self.video.width - margin, margin),
            clock,
            font=self._font,
            fill=(255, 255, 255),
            anchor="ra",
            stroke_width=stroke,
            stroke_fill=(0, 0, 0),
        )
        canvas[:] = np.asarray(image)


def _label_font(height: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=max(LABEL_MIN, round(height * LABEL_SHARE)))


class Strip:
    """Live time series under the picture: heave acceleration and actuator forces over the video's window."""

    def __init__(self, footage: Sequence[Footage], video: VideoSpec, height: int) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100.0
        figure = Figure(figsize=(video.width / dpi, height / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(figure)
        font = max(4.0, 0.075 * height * 72.0 / dpi)  # pt
        figure.subplots_adjust(left=0.07, right=0.99, bottom=0.2, top=0.84, wspace=0.16)
        heave, force = figure.subplots(1, 2, sharex=True)
        window = (float(video.start), float(footage[0].run.spec.duration))
        for index, item in enumerate(footage):
            t = item.column("t")
            keep = (t >= window[0]) & (t <= window[1])
            colour = np.array(RUN_COLOURS[index % len(RUN_COLOURS)]) / 255.0
            heave.plot(t[keep], item.column("zddot_cg")[keep], color=colour, linewidth=0.8, label=item.label)
            force.plot(t[keep], item.column("act_force_f")[keep] / 1e3, color=colour, linewidth=0.8)
            force.plot(t[keep], item.column("act_force_r")[keep] / 1e3, color=colour, linewidth=0.8, linestyle="--")
        for axes, title in ((heave, "heave acceleration, m/s²"), (force, "actuator force, kN (front —, rear --)")):
            axes.set_xlim(*window)
            axes.set_title(title, fontsize=font, loc="left", pad=2)
            axes.tick_params(labelsize=font, length=2, pad=1)
            axes.grid(alpha=0.3, linewidth=0.5)
        force.set_xlabel("t, s", fontsize=font, labelpad=0)
        canvas.draw()
        self._image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
        self._boxes = [self._box(axes, height) for axes in (heave, force)]

    @staticmethod
    def _box(axes, height: int) -> tuple[int, int, int, int, Callable[[float], float]]:
        """An axes' pixel rows and columns (top, bottom, left, right) and its time → column map."""
        extent = axes.get_window_extent()
        transform = axes.transData.transform
        return (
            int(round(height - extent.y1)),
            int(round(height - extent.y0)),
            int(round(extent.x0)),
            int(round(extent.x1)),
            lambda t: float(transform((t, 0.0))[0]),
        )

    def draw(self, t: float) -> np.ndarray:
        """The strip at simulated time ``t``: the future faded, a cursor at ``t``."""
        image = self._image.copy()
        for top, bottom, left, right, column_of in self._boxes:
            column = int(np.clip(round(column_of(t)), left, right))
            future = image[top:bottom, column + 1 : right]
            future[:] = (future * (1.0 - FADE) + 255.0 * FADE).astype(np.uint8)
            image[top:bottom, column] = (60, 60, 60)
        return image


# ------------------------------------------------------------------------------------------------ top level


def make_film(
    spec: RunSpec,
    video: VideoSpec = VideoSpec(),
    compare: str | None = None,
    times: Sequence[float] | None = None,
    progress: bool | None = None,
) -> Film:
    """Simulate ``spec`` (and the ``compare`` controller on the same road) and return the film to render.

    The camera and the OpenGL backend are checked before the simulation (ValueError, GLBackendError).

    Parameters
    ----------
    times : sequence of float, optional
        Simulated times of the frames, s (default: :meth:`VideoSpec.frame_times`).
    progress : bool or None
        The simulation's progress bar (None: for long runs only).
    """
    video.check()
    frame_times = video.frame_times(spec.duration) if times is None else np.asarray(times, dtype=float)
    runs = [prepare(spec, visuals=True)]
    if compare is not None:
        runs.append(prepare(dataclasses.replace(spec, controller=compare), visuals=True))
    view = TruckView(runs[0].truck_model, video.width, video.height)
    try:
        view.camera_id(video.camera)
        for _, height in layout(video, len(runs)).panels:
            view.open(height)
        footage = [shoot(run, frame_times, progress) for run in runs]
        return Film(footage, view, video)
    except BaseException:
        view.close()
        raise


def render_video(
    spec: RunSpec,
    out: str | Path,
    video: VideoSpec = VideoSpec(),
    compare: str | None = None,
    progress: bool | None = None,
) -> Path:
    """Write the MP4 video of ``spec`` (H.264 through mediapy and imageio-ffmpeg's ffmpeg) to ``out``.

    Returns the path. ValueError for a bad spec, camera or output path (checked before anything is simulated),
    GLBackendError when no OpenGL backend works.
    """
    video.check()
    if video.width % 2 or video.height % 2:
        raise InputError(f"a video's width and height must be even (H.264), got {video.width}x{video.height}")
    path = _check_output(out, VIDEO_SUFFIX)
    spec.check()
    video.frame_times(spec.duration)  # the frame count, before anything runs
    mediapy = ffmpeg_mediapy()
    with make_film(spec, video, compare, progress=progress) as film, _frame_progress(len(film), progress) as bar:
        with _replaced_atomically(path) as temporary:
            writer = mediapy.VideoWriter(temporary, shape=(video.height, video.width), fps=video.fps)
            try:
                with termination_deferred():  # a signal inside it would leave ffmpeg writing to the temporary file
                    writer.__enter__()
                for frame in film.frames():
                    writer.add_image(frame)
                    bar.update(1)
            except BaseException:
                # ffmpeg got the same Ctrl-C and failed: its error must not hide the interruption (or the error)
                with contextlib.suppress(Exception):
                    writer.close()
                raise
            writer.close()
    return path


def render_png(
    spec: RunSpec,
    out: str | Path,
    t: float,
    video: VideoSpec = VideoSpec(),
    compare: str | None = None,
    progress: bool | None = None,
) -> Path:
    """Write the frame at simulated time ``t`` (s, within the run) as a PNG to ``out``; returns the path."""
    video.check()
    if not (isinstance(t, (int, float)) and 0.0 <= t <= spec.duration):
        raise InputError(f"frame time must be within the run's 0 … {spec.duration:g} s, got {t!r}")
    path = _check_output(out, IMAGE_SUFFIX)
    with make_film(spec, video, compare, times=[float(t)], progress=progress) as film:
        frame = film.frame(0)
    with _replaced_atomically(path) as temporary:
        ffmpeg_mediapy().write_image(temporary, frame)
    return path


def ffmpeg_mediapy():
    """mediapy set to the ffmpeg of imageio-ffmpeg (< 0.8: ffmpeg 7, whose output ``mediapy.read_video`` reads)."""
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    return mediapy


def _frame_progress(total: int, progress: bool | None):
    from mjsusp.core import progress as progress_lines

    return progress_lines.bar(total, "render", unit="frame", enabled=progress)


def _check_output(out: str | Path, suffix: str) -> Path:
    """The output path, its folder made and tried with a file, so that a render is not lost at its end."""
    path = output_file(out, "--out")  # absent or a regular file: never a folder or a device
    if path.suffix.lower() != suffix:
        raise InputError(f"--out {out} must end in {suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path.parent):
            pass
    except OSError as error:
        raise InputError(f"--out {out} is not writable ({error.strerror or error})") from None
    return path


@contextlib.contextmanager
def _replaced_atomically(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) that replaces ``path`` when the block succeeds.

    On any exception (KeyboardInterrupt included) the temporary file is removed, and so it is on SIGTERM and
    SIGHUP, which end the block through SystemExit (:func:`mjsusp.core.signals.terminations_exit`). (Nothing can on
    SIGKILL.)
    """
    with terminations_exit():
        temporary = None
        try:
            with termination_deferred():  # a signal between making the file and naming it would leave it behind
                handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
                os.close(handle)
                temporary = Path(name)
            yield temporary
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 would hide the video from other users
            os.replace(temporary, path)
        finally:
            if temporary is not None:
                temporary.unlink(missing_ok=True)
