"""The physics model without what only renders, and the scene that renders it: the same joints,
posed from the physics, showing the LED rings, zones and lights."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest
from conftest import ROBOT_FIDELITY, make_world

from swarm_mj.render import FRAME_MARGIN, FrameRenderer


@pytest.mark.parametrize("robot,fidelity", ROBOT_FIDELITY)
def test_the_physics_model_keeps_only_what_collides_and_the_scene_has_everything(robot, fidelity):
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.0, 2.5, 0.0], [2.0, 2.5, 1.0]])
    m, s = world.model, world.scene.model
    names = [n for g in world.groups for n in g.names]
    robot_geoms = [i for i in range(m.ngeom) if m.geom(i).name.startswith(tuple(f"{n}/" for n in names))]
    assert robot_geoms and all(m.geom_contype[i] or m.geom_conaffinity[i] for i in robot_geoms)
    assert [m.site(i).name.split("/")[-1] for i in range(m.nsite) if m.site(i).name.startswith(names[0])] == ["gripper"]
    assert m.nsensor == 0 and s.nsensor == 2 * world.groups[0].rtype.n_proximity
    assert s.ngeom > m.ngeom and s.nsite > m.nsite and (s.nq, s.njnt) == (m.nq, m.njnt)
    # the rendering shells (bodies left empty) are not in the physics model
    assert [m.body(i).name for i in range(m.nbody) if m.body(i).name.endswith("/shell")] == []
    assert s.nbody == m.nbody + len(names)


def test_the_scene_follows_the_physics():
    world = make_world(robot="footbot", fidelity="full", params={"left": 0.1, "right": 0.15})
    world.run(2.0)
    world.scene.sync()
    mujoco.mj_kinematics(world.model, world.data)  # mj_step leaves xpos at the step's start
    s = world.scene
    same = [(s.model.body(world.model.body(i).name).id, i) for i in range(world.model.nbody)]
    scene_ids, ids = map(list, zip(*same, strict=True))
    np.testing.assert_array_equal(s.data.xpos[scene_ids], world.data.xpos[ids])
    np.testing.assert_array_equal(s.data.xquat[scene_ids], world.data.xquat[ids])
    shell = s.model.body(f"{world.groups[0].names[0]}/shell").id  # moves with its robot
    np.testing.assert_array_equal(s.data.xpos[shell], world.data.xpos[world.groups[0].body_ids[0]])


def test_a_followed_robot_is_tracked_by_its_body_in_the_scene():
    """The scene's body ids are not the physics model's (no shells there): the tracking camera
    looks the robot up in the scene."""
    world = make_world(robot="footbot", fidelity="fast", poses=[[1.0, 2.5, 0.0], [2.0, 2.5, 1.0]])
    follow = world.groups[0].names[1]
    frames = FrameRenderer(world, size=(160, 120), follow=follow)
    try:
        assert world.scene.model.body(frames.camera.trackbodyid).name == f"{follow}/footbot"
    finally:
        frames.close()


def _red_pixels(frame: np.ndarray) -> int:
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    return int(((r > 150) & (g < 80) & (b < 80)).sum())


def test_a_render_shows_the_rings_the_actuators_lit():
    """LED colours live in the actuators' state; the scene puts them on the rendered rings."""
    world = make_world(robot="footbot", fidelity="fast", size=(1.0, 1.0), poses=[[0.5, 0.5, 0.0]])
    frames = FrameRenderer(world, size=(160, 120))
    try:
        dark = _red_pixels(frames.render())
        world.groups[0].actuators.set_leds(np.array([1.0, 0.0, 0.0]))
        lit = _red_pixels(frames.render())
        world.groups[0].actuators.set_leds(np.zeros(3))
        off = _red_pixels(frames.render())
    finally:
        frames.close()
    assert dark == 0 and off == 0
    assert lit > 20, lit


def test_the_orthographic_overhead_camera_frames_the_whole_floor():
    """``--video-ortho``: a robot's lit ring near the end of a 10 x 1 m arena appears where the
    orthographic projection puts it (the frame: the arena's longer fit plus 3 % each side)."""
    world = make_world(robot="footbot", fidelity="fast", size=(10.0, 1.0), poses=[[0.5, 0.5, 0.0]])
    world.groups[0].actuators.set_leds(np.array([1.0, 0.0, 0.0]))
    width, height = 320, 64
    frames = FrameRenderer(world, size=(width, height), ortho=True)
    try:
        frame = frames.render()
    finally:
        frames.close()
    red = np.argwhere(
        (frame[..., 0].astype(int) > 150) & (frame[..., 1].astype(int) < 80) & (frame[..., 2].astype(int) < 80)
    )
    assert len(red) > 3, "the lit ring is not in the frame"
    seen = width * FRAME_MARGIN * max(1.0, 10.0 / (width / height)) * (width / height) / width  # metres across
    expected_column = width / 2 + (0.5 - 5.0) / seen * width
    assert abs(red[:, 1].mean() - expected_column) < 4, (red[:, 1].mean(), expected_column)


def test_each_robot_spec_is_a_fresh_copy():
    """robot_spec hands out copies of a spec built once: changing one changes no other robot."""
    from swarm_mj.fidelity import LEVELS
    from swarm_mj.robots import robot_spec

    a, b = (robot_spec("footbot", LEVELS["fast"], physics_only=True) for _ in range(2))
    assert a is not b
    a.geoms[0].size[0] = 9.0
    assert b.geoms[0].size[0] != 9.0
    assert robot_spec("footbot", LEVELS["fast"], physics_only=True).geoms[0].size[0] != 9.0
    world, again = make_world(), make_world()  # two builds in one process compile the same model
    assert world.model.nbody == again.model.nbody
    np.testing.assert_array_equal(world.model.geom_size, again.model.geom_size)


def test_the_step_skips_only_the_stages_the_model_gives_nothing_to_compute():
    from swarm_mj.builder import _idle_stages

    bits = mujoco.mjtDisableBit
    idle = (
        bits.mjDSBL_SPRING | bits.mjDSBL_DAMPER | bits.mjDSBL_FRICTIONLOSS | bits.mjDSBL_LIMIT | bits.mjDSBL_CLAMPCTRL
    )
    for fidelity in ("fast", "full"):
        assert make_world(fidelity=fidelity).model.opt.disableflags & idle == idle
    xml = """<mujoco><worldbody><body {body}><joint name="j" type="hinge" {joint}/>
      <geom size="0.1"/></body></worldbody><actuator><motor joint="j" {motor}/></actuator></mujoco>"""

    def skipped(body="", joint="", motor="") -> set[str]:
        flags = _idle_stages(mujoco.MjModel.from_xml_string(xml.format(body=body, joint=joint, motor=motor)))
        return {
            n
            for n in ("SPRING", "DAMPER", "FRICTIONLOSS", "LIMIT", "CLAMPCTRL")
            if flags & getattr(bits, f"mjDSBL_{n}")
        }

    assert skipped() == {"SPRING", "DAMPER", "FRICTIONLOSS", "LIMIT", "CLAMPCTRL"}
    assert skipped(joint='stiffness="1"') == {"DAMPER", "FRICTIONLOSS", "LIMIT", "CLAMPCTRL"}
    assert skipped(joint='damping="1"') == {"SPRING", "FRICTIONLOSS", "LIMIT", "CLAMPCTRL"}
    assert skipped(joint='frictionloss="1"') == {"SPRING", "DAMPER", "LIMIT", "CLAMPCTRL"}
    assert skipped(joint='range="-1 1"') == {"SPRING", "DAMPER", "FRICTIONLOSS", "CLAMPCTRL"}
    assert skipped(motor='ctrlrange="-1 1"') == {"SPRING", "DAMPER", "FRICTIONLOSS", "LIMIT"}
    # gravity compensation is a passive force: springs and dampers stay on to keep it
    assert skipped(body='gravcomp="1"') == {"FRICTIONLOSS", "LIMIT", "CLAMPCTRL"}
