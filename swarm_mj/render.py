"""Headless rendering: MuJoCo's renderer under EGL, the arena's overhead camera (or one following a
robot), MP4 through mediapy with imageio-ffmpeg's ffmpeg.

Shadows, reflections, skybox and multisampling are off by default: on a CPU (Mesa llvmpipe)
they cost several times the frame time (see CHANGELOG.md).
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio_ffmpeg  # noqa: E402
import mediapy  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from swarm_mj.arena import OVERHEAD_CAMERA  # noqa: E402
from swarm_mj.world import World  # noqa: E402

#: Playback rate of written videos; frames are taken at their own rate per simulated second,
#: so a capture rate below this is a time-lapse.
PLAYBACK_FPS = 30


#: The overhead view's frame around the arena: 1.06 = 3 % on each side of the longer fit.
FRAME_MARGIN = 1.06


class FrameRenderer:
    """Renders the world from above (or following robot ``follow``) at ``size`` = (width, height);
    ``ortho``: the overhead camera orthographic (no perspective: in a long arena with high walls a
    perspective camera sees the floor near the ends only between the walls' sides)."""

    def __init__(
        self,
        world: World,
        size: tuple[int, int] = (640, 480),
        follow: str | None = None,
        fancy: bool = False,
        ortho: bool = False,
    ):
        self.world = world
        self.scene = world.scene
        model = self.scene.model
        width, height = size
        vis = model.vis
        vis.global_.offwidth = max(vis.global_.offwidth, width)
        vis.global_.offheight = max(vis.global_.offheight, height)
        if not fancy:
            vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(model, height, width)
        self.fancy = fancy
        if follow is None:
            # the arena's own camera, raised or lowered so that the arena fills this frame's aspect
            self.camera: mujoco.MjvCamera | str = OVERHEAD_CAMERA
            cam = model.camera(OVERHEAD_CAMERA)
            w, h = world.layout.size
            if ortho:  # fovy is then the frame's height in metres
                model.cam_projection[cam.id] = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
                cam.fovy[0] = FRAME_MARGIN * max(h, w / (width / height))
            else:
                half = np.tan(np.radians(cam.fovy[0] / 2))
                cam.pos[2] = FRAME_MARGIN * max(h / 2, w / 2 / (width / height)) / half
        else:
            names = [n for g in world.groups for n in g.names]
            if follow not in names:
                raise ValueError(f"--video-follow {follow!r}: no such robot (robots: {names[0]} ... {names[-1]})")
            g = next(g for g in world.groups if follow in g.names)
            self.camera = mujoco.MjvCamera()
            self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            self.camera.trackbodyid = model.body(f"{follow}/{g.rtype.root}").id  # the scene's ids, not the physics'
            self.camera.distance, self.camera.elevation, self.camera.azimuth = 1.2, -55.0, 90.0

    def render(self) -> np.ndarray:
        """(height, width, 3) uint8 frame of the world now."""
        r = self.renderer
        self.scene.sync()
        r.update_scene(self.scene.data, camera=self.camera)
        if not self.fancy:
            for flag in (
                mujoco.mjtRndFlag.mjRND_SHADOW,
                mujoco.mjtRndFlag.mjRND_REFLECTION,
                mujoco.mjtRndFlag.mjRND_SKYBOX,
            ):
                r.scene.flags[flag] = 0
        return r.render()

    def close(self) -> None:
        self.renderer.close()


class VideoWriter:
    """Takes frames at ``fps`` per simulated second inside [start, end) and writes an MP4.

    ``capture`` is called once per control tick; it renders every frame whose time has come.
    """

    def __init__(
        self,
        world: World,
        path: Path,
        fps: float,
        size: tuple[int, int] = (640, 480),
        window: tuple[float, float] | None = None,
        follow: str | None = None,
        ortho: bool = False,
    ):
        self.frames = FrameRenderer(world, size, follow, ortho=ortho)
        self.fps = fps
        self.start, self.end = window if window is not None else (0.0, np.inf)
        self.times: list[float] = []
        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
        width, height = size
        self.path = path
        self._writer = mediapy.VideoWriter(path, shape=(height, width), fps=PLAYBACK_FPS, codec="h264")
        self._writer.__enter__()
        self._k = 0

    def _due(self) -> float:
        return self.start + self._k / self.fps

    def capture(self, t: float) -> None:
        """Render the frames due by simulated time ``t`` (s)."""
        while self._due() <= t + 1e-9 and self._due() < self.end - 1e-9:
            self._writer.add_image(self.frames.render())
            self.times.append(self._due())
            self._k += 1

    def close(self) -> None:
        self._writer.__exit__(None, None, None)
        self.frames.close()
