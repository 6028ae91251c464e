"""swarm_mj: MuJoCo 3D-physics simulator for swarm robotics."""

import os

# Headless rendering on Mesa (EGL) unless the user chose a backend; must precede `import mujoco`.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
