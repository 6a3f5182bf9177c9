"""`rths spy`: lcm-spy (shipped in the lcm wheel) with the RTHS message types.

`make build` generates Java classes of firmware/msg/*.lcm (lcm-gen -j) and compiles them
against the lcm.jar of the same wheel into build/gen/java/rths_lcm.jar
(firmware/msg/java.mk; a JDK from Debian, openjdk-17-jdk-headless).  lcm-spy finds
message types on its CLASSPATH by fingerprint, so it decodes every RTHS channel by name
and field, unchanged; RTHS_CHANNELS (channel_table) names the columns of
RTHS_TELEM's data[n_samples][n_channels].
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from .. import _paths


def lcm_jar() -> Path | None:
    import lcm
    p = Path(lcm.__file__).resolve().parents[1] / "share" / "java" / "lcm.jar"
    return p if p.is_file() else None


def types_jar() -> Path | None:
    env = os.environ.get("RTHS_LCM_JAR")
    cands = ([Path(env)] if env else []) + [_paths.root() / "build" / "gen" / "java" / "rths_lcm.jar",
                                            Path.cwd() / "build" / "gen" / "java" / "rths_lcm.jar"]
    for c in cands:
        if c.is_file():
            return c
    return None


def classpath() -> str:
    j, lj = types_jar(), lcm_jar()
    if j is None:
        raise FileNotFoundError("build/gen/java/rths_lcm.jar not built (make build; needs javac: "
                                "Debian openjdk-17-jdk-headless, make setup)")
    if lj is None:
        raise FileNotFoundError("lcm.jar not found in the lcm wheel")
    return f"{j}:{lj}"


def run_spy(url: str, check: bool = False) -> int:
    try:
        cp = classpath()
    except FileNotFoundError as e:
        print(f"rths spy: {e}", file=sys.stderr)
        return 1
    if check:
        print(cp)
        return 0
    spy = Path(sys.executable).parent / "lcm-spy"
    exe = [str(spy)] if spy.exists() else [sys.executable, "-c", "from lcm import run_spy; run_spy()"]
    env = dict(os.environ)
    env["CLASSPATH"] = cp + (":" + env["CLASSPATH"] if env.get("CLASSPATH") else "")
    try:
        return subprocess.call(exe + ["--lcm-url", url], env=env)
    except KeyboardInterrupt:
        return 0
