"""`rths characterize --target`: the derived open-loop / tuning tests run on rths-target
(real actuator) through the target client, returning the same channel dict as the SIL."""
from __future__ import annotations

import numpy as np


def runner_for(args):
    """A runner(raw, source, ground) -> (data, desc) that uploads, arms, starts and gathers
    each derived test on the target at args.lcm_url (cli.py's run sequence)."""
    from . import testdesc
    from .cli import _gather, _target, expected_running

    def run(raw, source=None, ground=None):
        desc = testdesc.parse(raw, source)
        if ground is not None:
            desc.ground = ground
        blob = testdesc.compile_blob(desc)
        t = _target(args)
        try:
            t.upload(blob)
            t.load()
            t.start_recording()
            try:
                t.arm_and_start()
                st = _gather(t, desc, expected_running(desc), quiet=True)
            finally:
                rec = t.stop_recording()
        finally:
            t.close()
        data = {name: np.asarray(rec.column(name)) for name in rec.channels}
        data["final_state"] = st.state_name
        data["rate_hz"] = desc.rate_hz
        return data, desc
    return run
