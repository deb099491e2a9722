"""Offscreen video (``dual-grasp demo --video``): qpos snapshots every 1/fps s of sim time, rendered
to a valid MP4 / GIF with one frame per snapshot (MuJoCo offscreen, MUJOCO_GL=egl by default)."""

from __future__ import annotations

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from conftest import offscreen_gl_missing
from PIL import Image

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.errors import ConfigError
from dual_grasp.model.kinematics import UR10E_DH
from dual_grasp.model.scene import load_scene
from dual_grasp.sim.mjcf import build_mjcf
from dual_grasp.sim.render import QposFrames, _gl_context, render_video

R0 = np.array([0.6, 0.0, 0.4])
BOX_RGB = np.array([0.8, 0.6, 0.3]) * 255  # the box's rgba in the MJCF


@pytest.fixture(scope="module")
def offscreen():
    """Skip only without the GL library itself; where it is installed a context must come up."""
    if (missing := offscreen_gl_missing()) is not None:
        pytest.skip(missing)
    _gl_context(8, 8).free()


@pytest.fixture(scope="module")
def scene_qpos():
    """MJCF of the shipped scene holding the box at R0, and 5 identical qpos frames (a static scene)."""
    scene = load_scene()
    plan = hold_plan(scene, R0, np.zeros(3), 30.0, duration=0.1)
    box = np.eye(4)
    box[:3, 3] = R0
    xml = build_mjcf(scene, UR10E_DH, box, plan.samples.q_left[0], plan.samples.q_right[0])
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    return xml, np.tile(data.qpos, (5, 1))


def _box_pixels(rgb: np.ndarray) -> int:
    return int(np.sum(np.all(np.abs(rgb.astype(float) - BOX_RGB) < 60, axis=2)))


def test_qpos_frames_sample_every_frame_period_of_sim_time():
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><option timestep="0.002"/><worldbody><body><freejoint/><geom size="0.1"/></body>'
        "</worldbody></mujoco>")
    data = mujoco.MjData(model)
    frames = QposFrames(fps=25.0)
    times = []
    for _ in range(101):  # t = 0 ... 0.2 s at 2 ms
        n = len(frames.qpos)
        frames.sample(data)
        if len(frames.qpos) > n:
            times.append(data.time)
        mujoco.mj_step(model, data)
    assert np.allclose(times, np.arange(6) * 0.04)
    assert frames.model is not None and frames.qpos[0].shape == (model.nq,)
    assert frames.qpos[-1][2] < frames.qpos[0][2]  # copies, not views: the body fell between them


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_static_scene_renders_to_a_valid_file_with_one_frame_per_snapshot(offscreen, scene_qpos, tmp_path,
                                                                          suffix):
    xml, qpos = scene_qpos
    f = tmp_path / "sub" / f"run{suffix}"
    info = render_video(xml, qpos, 25.0, f, width=160, height=120)
    assert f.is_file() and info.size_bytes == f.stat().st_size and 0 < info.size_bytes < 200_000
    assert info.frames == 5 and info.render_s_per_frame > 0
    if suffix == ".mp4":
        assert f.read_bytes()[4:8] == b"ftyp"  # ISO base media file
        reader = imageio.get_reader(f)
        assert reader.count_frames() == 5
        assert reader.get_meta_data()["fps"] == pytest.approx(25.0)
        frame = reader.get_data(0)
        reader.close()
    else:
        img = Image.open(f)
        assert img.format == "GIF"
        frame = np.asarray(img.convert("RGB"))
        durations = []  # pillow stores identical consecutive frames once, with their durations summed
        for k in range(img.n_frames):
            img.seek(k)
            durations.append(img.info["duration"])
        assert sum(durations) == 5 * 40
    assert frame.shape == (120, 160, 3)
    assert _box_pixels(frame) > 20  # the box is in view


def test_bad_inputs_are_config_errors(scene_qpos, tmp_path):
    xml, qpos = scene_qpos
    with pytest.raises(ConfigError, match="suffix"):
        render_video(xml, qpos, 25.0, tmp_path / "run.avi")
    with pytest.raises(ConfigError, match="nq"):
        render_video(xml, qpos[:, :-1], 25.0, tmp_path / "run.mp4")
    with pytest.raises(ConfigError, match="even"):
        render_video(xml, qpos, 25.0, tmp_path / "run.mp4", width=161)


def test_demo_video_with_processes_is_a_one_line_error(tmp_path, capsys):
    from dual_grasp.cli import main

    assert main(["demo", "--processes", "--video", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "dual-grasp demo: error: --video: is supported in one process only; drop --processes", err
