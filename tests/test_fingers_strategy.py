"""The fingers strategy over many grips: the carried error stays bounded (issue 19, part 3).

Each grip of the fingers strategy ends up to ``arm_deadband`` short of its target (the arm turns only
what exceeds the dead band). Carried as a deficit, that shortfall summed grip after grip (1.15° per
grip: 93.7° after 10⁵ frames); carried as a target, the next grip makes it up.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dextwist.pipeline.config import load_config, replace
from dextwist.pipeline.retargeter import Retargeter
from dextwist.synth import standard_suite


@pytest.fixture(scope="module")
def looped() -> Retargeter:
    cfg = replace(
        load_config("allegro_right"),
        {"solver.name": "casadi", "vector.solver": {"name": "casadi", "options": {}}},
    )
    return Retargeter(cfg)


def test_the_gap_to_the_operator_stays_within_the_dead_band_over_many_grips(looped):
    rt = looped
    recs = standard_suite("twist", n=4, seed=0)
    db = rt.config.twist.fingers.arm_deadband
    t_off, grips, gaps_at_end, was_active = 0.0, 0, [], False
    for _ in range(3):  # 12 recordings end to end, one stream: about 48 grips
        for rec in recs:
            inputs = rt.prepare(rec)
            ts = (rec.timestamps - rec.timestamps[0]).tolist()
            for j, t in enumerate(ts):
                r = rt.step_prepared(inputs, j, t_off + t)
                if was_active and not r.intent.active:
                    grips += 1
                    gaps_at_end.append(r.theta_robot - r.intent.theta_task)
                was_active = r.intent.active
            t_off += ts[-1] + 0.5
    gaps = np.abs(gaps_at_end)
    assert grips >= 40
    # with the deficit carried the gap grew by about the dead band per grip (here > 40 dead bands)
    assert gaps.max() <= db + math.radians(0.2), np.degrees(gaps).round(2)
    assert np.abs(np.diff(np.asarray(gaps_at_end)[-10:])).max() < math.radians(2.5)  # no trend
