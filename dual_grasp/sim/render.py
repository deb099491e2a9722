"""Offscreen video of a simulated run: qpos snapshots recorded during the run, rendered afterwards.

Recording (:class:`QposFrames`) only copies ``qpos`` every 1/fps s of sim time, so it costs the
500 Hz loop nothing measurable; :func:`render_video` replays the snapshots through MuJoCo's
offscreen renderer after the run and writes an MP4 (H.264 through imageio-ffmpeg, whose wheel
ships the ffmpeg binary) or an animated GIF (pillow), chosen by the file suffix.

The OpenGL back-end is ``MUJOCO_GL`` (default ``egl``: headless, Mesa llvmpipe here; ``osmesa``
also works where libOSMesa is installed). The context is created from that variable at render
time, so it does not matter whether ``mujoco`` was imported before.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path as FsPath

import mujoco
import numpy as np

from dual_grasp.errors import ConfigError

FORMATS = (".mp4", ".gif")


@dataclass(frozen=True)
class Camera:
    """A fixed free camera: looks at ``lookat`` (m, F_0) from ``distance`` m, angles in degrees."""

    lookat: tuple[float, float, float] = (0.30, 0.0, 0.50)
    distance: float = 2.5
    azimuth: float = 200.0  # from +x, about z: the camera stands in front of the robots, slightly to the right
    elevation: float = -22.0


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_video` wrote."""

    file: FsPath
    frames: int
    fps: float
    width: int
    height: int
    render_s_per_frame: float  # wall s per frame: kinematics, render and pixel read-back
    total_s: float  # wall s including encoding
    size_bytes: int


class QposFrames:
    """``qpos`` snapshots at every 1/fps s of sim time (0, 1/fps, 2/fps, ...), taken from ``MjData``.

    Parameters
    ----------
    fps : frames per second of sim time.
    """

    def __init__(self, fps: float = 25.0) -> None:
        if not fps > 0:
            raise ConfigError("fps", f"must be > 0, got {fps}")
        self.fps = float(fps)
        self.model: mujoco.MjModel | None = None
        self.qpos: list[np.ndarray] = []
        self._next = 0.0

    def sample(self, data: mujoco.MjData) -> None:
        """Keep a copy of ``data.qpos`` when sim time has reached the next frame time (else nothing)."""
        if data.time + 1e-9 < self._next:
            return
        self.model = data.model
        self.qpos.append(data.qpos.copy())
        self._next = (math.floor(data.time * self.fps + 1e-6) + 1) / self.fps


def _gl_context(width: int, height: int) -> object:
    """An offscreen OpenGL context of the ``MUJOCO_GL`` back-end (default ``egl``), made current."""
    backend = os.environ.setdefault("MUJOCO_GL", "egl").strip().lower()
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
        ctx = GLContext(width, height)
    except Exception as exc:  # noqa: BLE001 - every back-end fails differently (ImportError, RuntimeError, ...)
        raise ConfigError("MUJOCO_GL", f"no offscreen OpenGL with MUJOCO_GL={backend} ({exc}); try egl or "
                                       "osmesa (apt libosmesa6)") from None
    ctx.make_current()
    return ctx


def _writer(file: FsPath, fps: float) -> tuple[Callable[[np.ndarray], None], Callable[[], None]]:
    """(append(rgb), close()) for the file's format."""
    if file.suffix == ".mp4":
        import imageio.v2 as imageio

        w = imageio.get_writer(file, fps=fps, codec="libx264", quality=7, macro_block_size=2,
                               ffmpeg_log_level="error")
        return w.append_data, w.close
    from PIL import Image

    frames: list[Image.Image] = []

    def close() -> None:
        frames[0].save(file, save_all=True, append_images=frames[1:], duration=round(1000.0 / fps), loop=0,
                       optimize=False)

    return lambda rgb: frames.append(Image.fromarray(rgb).quantize(colors=128)), close


def render_video(
    mjcf_or_model: str | mujoco.MjModel,
    qpos_frames: np.ndarray | list[np.ndarray],
    fps: float,
    file: str | os.PathLike[str],
    width: int = 480,
    height: int = 360,
    camera: Camera | None = None,
) -> VideoInfo:
    """Render ``qpos`` snapshots of a model from a fixed camera into an MP4 or GIF.

    Parameters
    ----------
    mjcf_or_model : MJCF text or a compiled model (its offscreen buffer is enlarged if needed).
    qpos_frames : (n, nq) joint positions, one row per frame.
    fps : playback frame rate (the sim-time rate the snapshots were taken at gives real speed).
    file : output, ``.mp4`` or ``.gif``; its directory is created.
    width, height : pixels (even numbers for MP4).
    camera : the view (default :class:`Camera`: both arms and the box).

    Returns
    -------
    VideoInfo.

    Raises
    ------
    ConfigError
        Unknown suffix, no frames, qpos of the wrong size, or no offscreen OpenGL.
    """
    out = FsPath(file)
    if out.suffix not in FORMATS:
        raise ConfigError("video file", f"{out.name}: suffix must be one of {', '.join(FORMATS)}")
    model = mujoco.MjModel.from_xml_string(mjcf_or_model) if isinstance(mjcf_or_model, str) else mjcf_or_model
    qpos = np.asarray(qpos_frames, dtype=float)
    if qpos.ndim != 2 or qpos.shape[0] == 0 or qpos.shape[1] != model.nq:
        raise ConfigError("qpos_frames", f"need (n >= 1, nq = {model.nq}) rows, got shape {qpos.shape}")
    if width < 2 or height < 2 or width % 2 or height % 2:
        raise ConfigError("video size", f"width and height must be even and >= 2, got {width}×{height}")
    cam = camera or Camera()
    t0 = time.perf_counter()
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    gl = _gl_context(width, height)
    ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
    try:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, ctx)
        data = mujoco.MjData(model)
        scn = mujoco.MjvScene(model, maxgeom=2000)
        scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0  # shadows cost ~10× the rest of a frame on llvmpipe
        opt = mujoco.MjvOption()
        mv = mujoco.MjvCamera()
        mv.type = mujoco.mjtCamera.mjCAMERA_FREE
        mv.lookat[:], mv.distance, mv.azimuth, mv.elevation = cam.lookat, cam.distance, cam.azimuth, cam.elevation
        rect = mujoco.MjrRect(0, 0, width, height)
        rgb = np.empty((height, width, 3), dtype=np.uint8)
        out.parent.mkdir(parents=True, exist_ok=True)
        append, close = _writer(out, fps)
        t_render = 0.0
        for q in qpos:
            t1 = time.perf_counter()
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            mujoco.mjv_updateScene(model, data, opt, None, mv, mujoco.mjtCatBit.mjCAT_ALL, scn)
            mujoco.mjr_render(rect, scn, ctx)
            mujoco.mjr_readPixels(rgb, None, rect, ctx)
            frame = np.flipud(rgb).copy()  # OpenGL rows start at the bottom
            t_render += time.perf_counter() - t1
            append(frame)
        close()
    finally:
        ctx.free()
        gl.free()
    return VideoInfo(file=out, frames=len(qpos), fps=float(fps), width=width, height=height,
                     render_s_per_frame=t_render / len(qpos), total_s=time.perf_counter() - t0,
                     size_bytes=out.stat().st_size)
