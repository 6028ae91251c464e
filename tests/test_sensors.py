"""Senses against geometry: proximity, light, ground, camera, noise, seeds, no peeking."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import drive, make_world

from swarm_mj.config import validate
from swarm_mj.control import SENSE_NAMES, Command
from swarm_mj.sensors import proximity_mujoco
from swarm_mj.world import World

ROBOTS = ["footbot", "sbot"]


def _front_back(world):
    rt = world.groups[0].rtype
    ang = np.degrees(rt.proximity_angles)
    front = np.abs(ang) <= 10
    back = np.abs(np.abs(ang) - 180) <= 60
    return front, back


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("fidelity", ["full", "fast"])
def test_wall_in_front(robot, fidelity):
    probe = make_world(robot=robot)
    r = probe.groups[0].rtype.body_radius
    x = 2.0 - 0.05 - r  # 0.05 m between the body and the east wall
    world = make_world(robot=robot, fidelity=fidelity, size=(2.0, 2.0), poses=[[x, 1.0, 0.0]])
    obs = world.observe(world.groups[0])
    front, back = _front_back(world)
    rt = world.groups[0].rtype
    expected = 0.05 / np.cos(rt.proximity_angles[front])  # sensors on the hull, slanted at +-7.5 deg
    np.testing.assert_allclose(obs.proximity[0, front], expected, atol=0.002)
    np.testing.assert_allclose(obs.proximity[0, back], rt.proximity_range)
    # MuJoCo's own rangefinders agree
    np.testing.assert_allclose(_mujoco_rays(world, world.groups[0])[0], obs.proximity[0], atol=1e-3)


def _mujoco_rays(world, group):
    return proximity_mujoco(world, group)


@pytest.mark.parametrize("robot", ROBOTS)
def test_proximity_matches_mujoco_rays_in_a_crowd(robot):
    """numpy casts == MuJoCo rangefinders, robot against robot, object and wall, 20 robots."""
    data = {
        "arena": {"size": [1.2, 1.2], "sources": [{"pos": [0.6, 0.6], "count": 5, "object": f"{robot}_object"}]},
        "swarm": [{"robot": robot, "count": 20, "start_zone": "arena", "params": {"left": 0.1, "right": 0.13}}],
    }
    world = World(validate(data))
    world.run(5.0)
    g = world.groups[0]
    ours = world.observe(g).proximity
    theirs = _mujoco_rays(world, g)
    assert (ours < g.rtype.proximity_range).sum() > 20, "the crowd should see plenty"
    # A sensor pressed into another body (contact penetration) reads 0 here; MuJoCo's ray starts
    # inside that body and sees through it: those are only counted. Within 1 mm of touching (a
    # fraction of a contact's depth in this crowd) the bodies' small tilts decide which side of
    # the surface the sensor is on, so those are left out of the comparison too.
    pressed = ours == 0.0
    assert pressed.sum() < 0.1 * pressed.size
    touching = ours < 1e-3
    diff = np.abs(ours - theirs)[~touching]
    # grazing rays over bodies tilted by the crowd (our casts treat bodies as upright) may differ
    assert (diff > 2e-3).mean() < 0.01, np.sort(diff)[-10:]
    seen = (theirs < g.rtype.proximity_range)[~touching]
    assert seen.sum() > 20
    assert np.median(diff[seen]) < 5e-4
    assert np.percentile(diff[seen], 95) < 2e-3


def _light_world(robot, pose, light, walls=()):
    data = {
        "arena": {"size": [4.0, 4.0], "lights": [{"pos": light, "intensity": 1.0}], "walls": list(walls)},
        "swarm": [{"robot": robot, "count": 1, "start_poses": [pose]}],
    }
    return World(validate(data))


@pytest.mark.parametrize("robot", ROBOTS)
def test_light_falls_with_distance_and_angle_and_walls_block_it(robot):
    def facing(d, yaw=0.0, walls=()):
        w = _light_world(robot, [1.0, 2.0, yaw], [1.0 + d, 2.0, 0.3], walls)
        return w.observe(w.groups[0]).light[0]

    near, far = facing(0.5), facing(2.0)
    assert near.max() > 2 * far.max() > 0
    # the front sensors see most; turning away lowers the front reading
    front = np.argmax(np.cos(_light_world(robot, [1, 2, 0], [2, 2, 0.3]).groups[0].rtype.proximity_angles))
    assert facing(1.0)[front] > facing(1.0, yaw=np.radians(60))[front] > facing(1.0, yaw=np.radians(120))[front]
    assert facing(1.0, yaw=np.pi)[front] == 0.0
    wall = {"start": [1.5, 1.0], "end": [1.5, 3.0], "height": 0.5}
    assert facing(1.0, walls=[wall]).max() < 1e-3


def test_robot_occludes_light():
    data = {
        "arena": {"size": [4.0, 4.0], "lights": [{"pos": [3.5, 2.0, 0.15]}]},
        "swarm": [{"robot": "footbot", "count": 2, "start_poses": [[1.0, 2.0, 0.0], [1.5, 2.0, 0.0]]}],
    }
    world = World(validate(data))
    light = world.observe(world.groups[0]).light
    assert light[0].max() < 1e-3 < light[1].max()


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("zone,grey", [("interface", 0.0), ("harvest", 1.0), ("store", 0.75), ("nest", 0.5)])
def test_ground_reads_the_zone(robot, zone, grey):
    data = {"arena": {"preset": "brutschy2012-asymmetric"}, "swarm": [{"robot": robot, "count": 1, "start_zone": zone}]}
    world = World(validate(data))
    ground = world.observe(world.groups[0]).ground
    # the placement keeps the body, and so every ground sensor, inside the zone
    x = world.poses()[0, 0]
    rect, r = world.layout.zone(zone).rect, world.groups[0].rtype.body_radius
    assert rect[0] + r <= x <= rect[2] - r
    np.testing.assert_allclose(ground, grey, atol=1e-9)


def _blob_world(robot, dx, dy, walls=(), camera_range=None):
    sensors = {} if camera_range is None else {"camera_range": camera_range}
    data = {
        "arena": {"size": [4.0, 4.0], "walls": list(walls)},
        "swarm": [
            {
                "robot": robot,
                "count": 2,
                "start_poses": [[2.0, 2.0, 0.0], [2.0 + dx, 2.0 + dy, 1.0]],
                "sensors": sensors,
            }
        ],
    }
    world = World(validate(data))
    g = world.groups[0]
    world.actuate(g, Command(left=np.zeros(2), right=np.zeros(2), leds=np.array([[0, 0, 0], [1, 0, 0]])))
    return world, world.observe(g).blobs


@pytest.mark.parametrize("robot", ROBOTS)
def test_red_robot_to_the_left_is_one_blob(robot):
    world, blobs = _blob_world(robot, 0.0, 0.3)
    assert blobs.count[0] == 1
    assert blobs.distance[0, 0] == pytest.approx(0.3, abs=0.06)
    assert np.degrees(blobs.bearing[0, 0]) == pytest.approx(90, abs=5)
    np.testing.assert_allclose(blobs.colour[0, 0], [1, 0, 0])
    assert blobs.count[1] == 0  # robot 0's LEDs are off, and nothing sees itself


@pytest.mark.parametrize("robot", ROBOTS)
def test_blob_hidden_by_wall_and_beyond_range(robot):
    wall = {"start": [1.8, 2.15], "end": [2.2, 2.15], "height": 0.4}
    _, blobs = _blob_world(robot, 0.0, 0.3, walls=[wall])
    assert blobs.count[0] == 0
    _, blobs = _blob_world(robot, 0.0, 0.75)
    assert blobs.count[0] == 0
    world, blobs = _blob_world(robot, 0.0, 0.75, camera_range=1.2)  # Pini 2013 raises the range
    assert blobs.count[0] == 1
    world.groups[0].senses.camera_range = 0.5  # and it can change during a run
    assert world.observe(world.groups[0]).blobs.count[0] == 0


def test_objects_are_blobs_in_their_colour():
    data = {
        "arena": {"size": [3.0, 3.0], "sources": [{"pos": [1.5, 1.9], "count": 1}]},
        "swarm": [{"robot": "footbot", "count": 1, "start_poses": [[1.5, 1.5, 0.0]]}],
    }
    world = World(validate(data))
    blobs = world.observe(world.groups[0]).blobs
    assert blobs.count[0] == 1
    assert blobs.distance[0, 0] == pytest.approx(0.4, abs=1e-6)
    assert np.degrees(blobs.bearing[0, 0]) == pytest.approx(90, abs=1)
    np.testing.assert_allclose(blobs.colour[0, 0], world.objects.colour[0])


def test_noise_statistics():
    data = {
        "run": {"seed": 3},
        "arena": {
            "size": [2.0, 2.0],
            "lights": [{"pos": [1.6, 1.0, 0.3]}],
            "sources": [{"pos": [1.5, 1.2], "count": 1}],
        },
        "swarm": [
            {
                "robot": "footbot",
                "count": 1,
                "start_poses": [[2.0 - 0.085 - 0.05, 1.0, 0.0]],
                "sensors": {"noise": "pini2013"},
            }
        ],
    }
    world = World(validate(data))
    g = world.groups[0]
    clean = World(validate({**data, "swarm": [{**data["swarm"][0], "sensors": {}}]}))
    c = clean.observe(clean.groups[0])
    lit = int(np.argmax(c.light[0]))
    assert c.light[0, lit] > 0.05 and c.proximity[0, 0] < 0.06 and c.blobs.count[0] == 1
    samples = [world.observe(g) for _ in range(4000)]
    prox = np.array([o.proximity[0, 0] for o in samples]) / c.proximity[0, 0] - 1
    light = np.array([o.light[0, lit] for o in samples]) / c.light[0, lit] - 1
    cam = np.array([o.blobs.distance[0, 0] for o in samples]) - c.blobs.distance[0, 0]
    # uniform +-5 %: sd 0.05 / sqrt(3), bounded by 0.05; camera N(0, 0.02 m)
    for rel in (prox, light):
        assert rel.std() == pytest.approx(0.05 / np.sqrt(3), rel=0.06)
        assert np.abs(rel).max() <= 0.05 + 1e-12 and abs(rel.mean()) < 0.003
    assert cam.std() == pytest.approx(0.02, rel=0.06) and abs(cam.mean()) < 0.002
    rear = np.array([o.proximity[0, 12] for o in samples])
    assert np.all(rear == g.rtype.proximity_range)  # "nothing seen" is exact


def test_same_seed_same_readings():
    def readings(seed):
        data = {
            "run": {"seed": seed},
            "arena": {"preset": "pini2013"},
            "swarm": [
                {
                    "robot": "footbot",
                    "count": 10,
                    "start_zone": "arena",
                    "sensors": {"noise": "pini2013"},
                    "params": {"left": 0.1, "right": 0.12},
                }
            ],
        }
        world = World(validate(data))
        world.run(3.0)
        o = world.observe(world.groups[0])
        return np.concatenate([o.proximity.ravel(), o.light.ravel(), o.ground.ravel()])

    a, b, c = readings(1), readings(1), readings(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_controller_cannot_reach_world_state():
    """Walk everything reachable from an observation: no model, data, world, spec or scenario;
    and writing into its arrays changes nothing in the world."""
    world = make_world(poses=[[1.0, 2.5, 0.0], [1.5, 2.5, 0.0]])
    obs = world.observe(world.groups[0])
    forbidden = (mujoco.MjModel, mujoco.MjData, mujoco.MjSpec, World)
    seen, stack = set(), [obs]
    while stack:
        item = stack.pop()
        if id(item) in seen:
            continue
        seen.add(id(item))
        assert not isinstance(item, forbidden), f"observation reaches {type(item).__name__}"
        if isinstance(item, np.ndarray):
            assert (
                item.base is None
                or not isinstance(item.base, np.ndarray)
                or not np.shares_memory(item, world.data.qpos)
            )
            continue
        for value in getattr(item, "__dict__", {}).values():
            stack.append(value)
    before = world.poses().copy()
    for arr in (obs.odometry, obs.proximity, obs.light, obs.ground, obs.blobs.distance, obs.holding):
        arr[...] = 0
    np.testing.assert_array_equal(world.poses(), before)
    assert world.observe(world.groups[0]).proximity.max() > 0
    # odometry and the gripper's result are the actuators' own state: an observation holds copies
    drive(world, 0.1, 0.1, 1.0)
    odometry = world.groups[0].actuators.odometry.copy()
    assert odometry[:, 0].min() > 0.05
    obs2 = world.observe(world.groups[0])
    obs2.odometry[...] = 99.0
    obs2.grip_result[...] = 99
    np.testing.assert_array_equal(world.groups[0].actuators.odometry, odometry)
    assert np.all(world.groups[0].actuators.grip_result != 99)


def _walkers(reads=None):
    data = {
        "run": {"seed": 5},
        "arena": {"preset": "pini2013"},
        "swarm": [
            {
                "robot": "footbot",
                "count": 12,
                "start_zone": "arena",
                "fidelity": "fast",
                "controller": "random_walk",
                "sensors": {"noise": "pini2013"},
            }
        ],
    }
    world = World(validate(data))
    if reads is not None:
        world.groups[0].senses.reads = frozenset(reads)
    return world


def test_senses_a_controller_does_not_read_are_not_cast_but_draw_their_noise():
    """random_walk reads proximity only: light, ground and camera read nan / no blobs, and the run
    is bit for bit the run with every sense cast (the unread senses' noise streams move on as if drawn)."""
    lean, full = _walkers(), _walkers(reads=SENSE_NAMES)
    assert lean.groups[0].senses.reads == {"proximity"}
    for w in (lean, full):
        w.run(20.0)
    np.testing.assert_array_equal(lean.data.qpos, full.data.qpos)
    a, b = lean.groups[0].last_obs, full.groups[0].last_obs
    np.testing.assert_array_equal(a.proximity, b.proximity)
    assert np.isnan(a.light).all() and np.isnan(a.ground).all() and not a.blobs.valid.any()
    assert np.isfinite(b.light).all() and np.isfinite(b.ground).all()
    # the noise drawn for what is not read is what keeps the streams together
    skipped = _walkers(reads=("proximity",))
    skipped.groups[0].senses._unread = lambda sense, shape: np.full(shape, np.nan)
    skipped.run(20.0)
    assert not np.array_equal(skipped.data.qpos, lean.data.qpos)


def test_a_controller_declaring_an_unknown_sense_is_refused():
    from swarm_mj.control import Controller
    from swarm_mj.registry import PluginError, _check_schema

    class Sniffer(Controller):
        SENSES = ("proximity", "smell")

    with pytest.raises(PluginError, match=r"SENSES must be None \(all\) or a tuple of proximity, light, ground"):
        _check_schema(Sniffer, "plugin x: controller sniffer")


def test_compiled_noise_draws_the_numbers_numpy_draws():
    """The kernels make U(-a, a) and N(0, sd) from ``Generator.random`` and ``standard_normal``
    draws: bit for bit what ``Generator.uniform`` and ``normal`` give (so runs stay those of
    earlier versions, seed for seed)."""
    from swarm_mj.sensors import _blob_noise, _noisy

    a, sd = 0.05, 0.02
    values = np.random.default_rng(0).uniform(0.0, 0.3, (20, 24))
    expected = np.clip(values * (1.0 + np.random.default_rng(7).uniform(-a, a, values.shape)), 0.0, 0.3)
    got = _noisy(values.copy(), np.random.default_rng(7).random(values.shape), a, 0.0, 0.3, np.inf, 0.3)
    assert np.array_equal(got, expected)
    # the camera: the blobs seen, row by row, get N(0, sd) then the relative noise
    idx = np.array([[0, 2, -1], [1, -1, -1]])
    dist = np.array([[0.3, 0.5, np.inf], [0.01, np.inf, np.inf]])
    r = np.random.default_rng(3)
    seen = dist[idx >= 0]
    seen = seen + r.normal(0.0, sd, seen.shape)
    seen = np.maximum(seen * (1.0 + r.uniform(-a, a, seen.shape)), 0.0)
    r = np.random.default_rng(3)
    z, u = r.standard_normal(3), r.random(3)
    _blob_noise(dist, idx, z, sd, u, a)
    assert np.array_equal(dist[idx >= 0], seen) and np.isinf(dist[idx < 0]).all()


def test_compiled_poses_wrap_as_numpy_does():
    """The fast level's yaw and the odometry estimates, compiled, equal numpy's formulas to the last
    bits: the compiled code calls the C library's atan2, sin and cos, where numpy may use vector
    code of its own (on an AVX-512 CPU it rounds some values one bit apart), so the angles are
    compared within a few ulp, and the copied coordinates exactly."""
    from swarm_mj import odometry
    from swarm_mj.fidelity import LEVELS

    ulps = 4 * np.finfo(float).eps  # the seeds' values are far from +-pi, where a wrap could flip

    rng = np.random.default_rng(1)
    qpos = rng.uniform(-50.0, 50.0, 300)
    adr = np.arange(0, 300, 3)
    expected = qpos[adr[:, None] + np.arange(3)]
    expected[:, 2] = np.angle(np.exp(1j * expected[:, 2]))
    got = LEVELS["fast"].read_poses(qpos, adr)
    assert np.array_equal(got[:, :2], expected[:, :2])
    np.testing.assert_allclose(got[:, 2], expected[:, 2], rtol=0, atol=ulps * np.pi)
    o, e = rng.uniform(-5, 5, (50, 3)), rng.uniform(-5, 5, (50, 3))
    c, s = np.cos(o[:, 2]), np.sin(o[:, 2])
    yaw = o[:, 2] + e[:, 2]
    want = np.column_stack(
        [o[:, 0] + c * e[:, 0] - s * e[:, 1], o[:, 1] + s * e[:, 0] + c * e[:, 1], np.arctan2(np.sin(yaw), np.cos(yaw))]
    )
    world = odometry.in_world(o, e)
    np.testing.assert_allclose(world[:, :2], want[:, :2], rtol=0, atol=ulps * 20)  # |x|, |y| <= 5 + 5 sqrt(2)
    np.testing.assert_allclose(world[:, 2], want[:, 2], rtol=0, atol=ulps * np.pi)
