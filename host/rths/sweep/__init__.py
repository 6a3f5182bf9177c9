"""Parameter sweeps of SIL runs on Dask (`rths sweep SWEEP.toml`).

A sweep file names a base test description and axes whose values override keys of it;
every combination (grid) or every random draw (random) is one *case*, run as a lockstep
SIL test through the C API (rths.sil.run_blob) in Dask worker processes.  The key
figures of each case go into one Parquet table, written as cases finish.

Sweep file (TOML; paths relative to the sweep file; "gm:NAME" = the shared ground-motion
folder, rths.groundmotion.find_ground_motion_dir):

    [sweep]
    name = "delay-vs-period"          # default: file stem
    base = "sweep_base_sdof.toml"     # the test description every case starts from
    mode = "grid"                     # grid (cartesian product, first axis outermost) | random
    n = 100                           # random: number of cases
    seed = 1                          # random: generator seed
    out = "delay.results"             # default: <sweep stem>.results beside the sweep file

    [set]                             # constant overrides applied to every case
    "test.duration" = "3 s"

    [[axis]]                          # generic: any dotted key path(s) of the test TOML
    name = "rho"                      # column name (default: the kind, or the last key)
    key = "integrator.rho_inf"        # or keys = [...] (all set to the same value)
    values = [1.0, 0.9, 0.8]          # grid values (strings with units, numbers, tables)
    # random mode: values = [...] is a uniform choice; or one of
    # uniform = [lo, hi], loguniform = [lo, hi], normal = [mean, sd] (units allowed)
    # grid: linspace = [lo, hi, n] is a shorthand for n equally spaced values

    [[axis]]
    kind = "delay"                    # emulator.actuator[A-1].delay  (actuator = A, default 1)
    values = ["0 ms", "5 ms", "10 ms"]

Axis kinds (shorthands for key paths; actuator = 1-based, default 1):
    ground_motion   files = [...] or folder = "..." (+ pattern = "*.AT2"): ground_motion.file
    pga             ground_motion.pga (removes ground_motion.scale); "0.3 g" = gravity units
    scale           ground_motion.scale (removes ground_motion.pga)
    delay           emulator.actuator[A-1].delay (s)
    amplitude_error emulator.actuator[A-1].gain = 1 + e (e dimensionless, "5 %" allowed)
    est_m           factor on every structure.mass entry
    est_c           factor on structure.damping.zeta or .matrix, and every actuator c_est
    est_k           factor on every actuator k_est
    period          natural period T of an SDOF: k = 4 pi^2 m / T^2 into
                    emulator.actuator[A-1].specimen.k and actuator[A-1].k_est; with
                    zeta = Z also structure.damping.matrix = [[2 Z sqrt(k m)]]
    integrator      integrator.kind;  rho_inf: integrator.rho_inf
    compensator     actuator[A-1].compensator: a kind string or a whole table
                    ({kind = "ff", delay = "4 ms"})

The base's ground_motion.file may be "gm:NAME"; a relative one that does not exist is
looked up by name in the shared folder (so the examples run from any checkout).

Overrides are dotted key paths into the parsed TOML dict ("emulator.actuator[0].delay"),
applied before rths.testdesc.parse; a missing key is created, an index out of range or a
path through a non-table is an error naming the path.  Every case is validated (parsed and
compiled) before anything runs, so a bad value stops the sweep with the case and key named
(sweeps of more than VALIDATE_ALL cases: the first ones and one case per axis value).

Case id: the first 16 hex digits of the SHA-256 of the case's override list (canonical
JSON) - stable across runs, machines and axis order of the file's other cases.

Results folder (out):
    sweep.json          the sweep: base file + SHA-256, the cases (id, params, overrides)
    parts/*.parquet     one part file per batch of finished cases (atomic rename): the table
    results.parquet     the whole table, written (atomically) when the sweep completes
    rms_vs_delay.png    RMS error vs delay per natural period (when both vary)
    drift_cdf.png       CDF of peak inter-story drift per hazard level (pga or scale axis)

Columns: case_id, case_index, one per axis (numbers in SI: s, m/s^2, 1; strings as given),
then the key figures (FIGURES below).  Resume: rerunning the sweep skips every case id
found in parts/ (rows whose final_state is ERROR, a Python exception, are retried).
"""
# The package by job: rths.overrides (the key-path language), .spec (sweep files and
# cases), .figures (key figures of one case), .execute (Dask execution, results table),
# .plots (summary plots).  The names below are the public API.
from ..overrides import OverrideError, apply_overrides, case_id, get_path, parse_path  # noqa: F401
from .execute import (SweepResult, batch_size, batch_sizes, local_cluster, read_results, run_case, run_cases,  # noqa: F401
                      run_serial, run_sweep, schema)
from .plan import Plan, build as build_plan  # noqa: F401
from .figures import FIGURES, N_MON, RUNNING, key_figures  # noqa: F401
from .plots import summary_plots  # noqa: F401
from .spec import (AXIS_KINDS, STRING_KINDS, VALIDATE_ALL, Axis, Case, Sweep,  # noqa: F401
                   SweepError, _params_str, _validation_set, case_blob, load_sweep,
                   sweep_from_dict)
