"""Robot behaviour: shared behaviours (``behaviours``) and one module per method and its baselines.

Installed as ``swarm_mj.controllers``. Each controller is registered by name as an entry point
of the group ``swarm_mj.controllers`` in pyproject.toml, the way any other package registers its
own (see ``swarm_mj.registry``).
"""
