"""Scenario kinds: the environment's side of an experiment (``base.Scenario``) and the studies'.

Each kind is registered by name as an entry point of the group ``swarm_mj.scenarios`` in
pyproject.toml, the way any other package registers its own (see ``swarm_mj.registry``).
"""
