"""The stability check of a test description before it runs (rths run, rths sil):
the SDOF loop that rths.stability models, built from the test's structure, actuator,
emulated specimen and compensator."""
from __future__ import annotations

import math


def stability_check(desc):
    """(verdict, text) of the pre-run check: the SDOF loop (rths.stability) when the test is
    that special case, else the whole configured loop (rths.stability_mdof, `rths check
    TEST.toml`); verdict None when neither models it (the text says why)."""
    v, txt = sdof_check(desc)
    if v is not None:
        return v, txt
    from .cli.characterize import mdof_check
    v2, txt2 = mdof_check(desc, margins=False)
    return v2, txt2 if v2 is not None else f"{txt}; {txt2}"


def sdof_check(desc):
    """(verdict, text): verdict True stable, False unstable, None not checked.  Only an
    SDOF the stability module models: one DOF, one actuator from the ground, linear
    numerical elements, an emulated MSD specimen (or none: then the estimate k_est is the
    specimen), a delay_lag emulated actuator with a pure delay or a first-order lag,
    compensator none/ff/mff, an integrator of rths.stability."""
    from . import stability as st
    why = None
    a = desc.actuators[0] if desc.actuators else None
    if desc.n != 1 or len(desc.actuators) != 1:
        why = f"{desc.n} DOFs, {len(desc.actuators)} actuators (the check models an SDOF with one actuator)"
    elif any(e["type"] != "linear" for e in desc.elements):
        why = "nonlinear numerical elements"
    elif a["dof_i"] >= 0 and a["dof_j"] >= 0:
        why = "actuator between two DOFs"
    if why is None:
        comp = a["compensator"].get("kind", "none")
        variant = a["compensator"].get("variant", "lagrange")
        comp_map = {"none": "none", "ff": "ff", "mff": "lagrange2" if variant == "lagrange" else "mff"}
        if comp not in comp_map:
            why = f"compensator {comp}"
        elif desc.integrator["kind"] not in ("cr", "kr-alpha", "mkr-alpha", "newmark-explicit"):
            why = f"integrator {desc.integrator['kind']}"
    k_exp = c_exp = 0.0
    delay, act = 0.0, "delay"
    if why is None:
        emu = desc.emulator or {}
        ea = (emu.get("actuator") or [{}])[0] if emu else None
        from .units import si
        if ea is None:
            k_exp = a["k_est"]
            c_exp = a["c_est"]
            why = None if a["k_est"] > 0 else "no emulator and no k_est: the specimen is unknown"
        else:
            model = ea.get("model", "delay_lag")
            spec = ea.get("specimen", {"model": "none"})
            if model != "delay_lag":
                why = f"emulated actuator model {model}"
            elif spec.get("model", "none") not in ("msd", "none") or spec.get("toggle_c0"):
                why = f"specimen {spec.get('model')}" + (" with a toggle damper" if spec.get("toggle_c0") else "")
            elif float(si(spec.get("m", 0), "kg")) != 0.0:
                why = "specimen mass"
            else:
                k_exp = si(spec.get("k", 0), "N/m")
                c_exp = si(spec.get("c", 0), "N*s/m")
                d = si(ea.get("delay", 0), "s")
                order = int(ea.get("order", 1))
                lag = si(ea.get("lag", "5 ms" if order == 1 else 0), "s")
                if order == 2:
                    why = "second-order actuator dynamics"
                elif order == 0 or lag == 0:
                    delay, act = d, "delay"
                elif d == 0 and order == 1:
                    delay, act = lag, "lag"
                else:
                    why = "delay and lag together"
    if why is not None:
        return None, f"stability: not checked ({why})"
    m = float(desc.M[0, 0])
    k_num = float(desc.K[0, 0]) + sum(e["params"][0] for e in desc.elements)
    c_num = sum(e["params"][1] for e in desc.elements)
    if desc.damping["kind"] == "rayleigh":
        k_tot = k_num + a["k_est"]
        c_num += 2 * desc.damping["zeta"] * math.sqrt(k_tot * m) if k_tot > 0 else 0.0
    elif desc.damping["kind"] == "matrix":   # the given damping (was dropped: c = 0)
        c_num += float(desc.damping["C"][0, 0])
    k, c = k_num + k_exp, c_num + c_exp
    sch = st.scheme_from_name(desc.integrator["kind"], desc.integrator["rho_inf"])
    cd = a["compensator"].get("delay")
    comp_delay = None
    if cd is not None:
        from .units import si
        comp_delay = si(cd, "s")
    L = st.Loop(sch, m, c, k, desc.dt, k_exp=k_exp, c_exp=c_exp, k_est=k_num + a["k_est"],
                c_est=c_num + a["c_est"], delay=delay, actuator=act,
                compensator=comp_map[comp], comp_delay=comp_delay)
    rho = st.spectral_radius(L)
    ok = st.is_stable(L)  # max|z| <= 1 + 1e-9: an undamped loop on the unit circle is stable
    return ok, (f"stability: SDOF m={m:.4g} kg k={k:.4g} N/m, {act} {1000 * delay:.2f} ms, "
                f"compensator {comp}: max|z| = {rho:.6f} -> {'STABLE' if ok else 'UNSTABLE'}")
