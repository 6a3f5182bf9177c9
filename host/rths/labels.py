"""Labels shared by the monitor page, the run files and the report: where an actuator
acts and what a story drift is, numbered as in the TOML (DOFs from 1, 0 = the ground)."""
from __future__ import annotations


def actuator_location(dof_i: int, dof_j: int) -> str:
    """The actuator's place from its 0-based DOF pair (-1 = the ground): 'DOF 1 (to the
    ground)', 'DOF 2 - DOF 1'."""
    i, j = int(dof_i), int(dof_j)
    if i >= 0 and j >= 0:
        return f"DOF {i + 1} - DOF {j + 1}"
    if i >= 0 or j >= 0:
        return f"DOF {max(i, j) + 1} (to the ground)"
    return "unconnected"


def drift_series(monitor: list) -> list:
    """[(label, k, k_below or None)] for the monitored DOFs (0-based, file order): the story
    drift of DOF d is u_d - u_(d-1) when DOF d-1 is monitored too, u_d when d is the first
    DOF (story 1), else the DOF's displacement itself (labelled so)."""
    out = []
    for k, dof in enumerate(monitor):
        below = monitor.index(dof - 1) if dof - 1 in monitor else None
        if dof == 0:
            out.append(("story 1 (DOF 1)", k, None))
        elif below is not None:
            out.append((f"story {dof + 1} (DOF {dof + 1} - DOF {dof})", k, below))
        else:
            out.append((f"DOF {dof + 1} (displacement)", k, None))
    return out
