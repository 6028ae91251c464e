"""swarm_mj: MuJoCo 3D-physics simulator for swarm robotics."""

__version__ = "0.1.0"
