"""PyBullet validation (design §6): does the simulated cap really turn?

- :mod:`dextwist.sim.config` — every physical parameter, with documented defaults;
- :mod:`dextwist.sim.scene` — a robot hand carried by a fixed constraint, joints under position control;
- :mod:`dextwist.sim.objects` — bottle cap, key in a lock, knob, placed at the robot tripod;
- :mod:`dextwist.sim.contacts` — fingertip contacts: force, slip;
- :mod:`dextwist.sim.episode` — a Recording through a Retargeter with physics between frames;
- :mod:`dextwist.sim.evaluation` — Table II (object angle against the operator's intent);
- :mod:`dextwist.sim.plot` — turning-angle figures;
- :mod:`dextwist.sim.scripted` — scripted grips (no retargeter) for checking the physics.

PyBullet is an optional dependency (``pip install dextwist[sim]``); importing this package does not
import it, the scene does.
"""

from dextwist.sim.config import HandSimConfig, ObjectConfig, SimConfig, object_defaults, sim_config

__all__ = ["HandSimConfig", "ObjectConfig", "SimConfig", "object_defaults", "sim_config"]
