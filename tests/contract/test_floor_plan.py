"""The floor plan (docs/architecture.md) checked on the sources and the binaries:

  * the pure algorithm libraries (la, model, integrator, control, safety) include
    nothing -- directly or through another header -- from exec, link, hal (the loop and
    the backends), posix or target: they know no configuration format, no I/O, no wire;
  * no hil part (hil/emu, hil/sil, hil/rt) includes another part's private header:
    only public headers (firmware/include, hil/include) and its own folder's;
  * rths-emu (the emulated lab as a process) links no LCM and no link layer: `nm` of
    the binary has no lcm_*, rths_lcm_*, rths_link_*, rths_auth_* or libsodium symbol.

The include checks use the compiler's own dependency list (gcc -MM: every non-system
header, transitively), so an include through another header is caught too.  Each check
is a function of the tree root; the tests of the tests run them on a temporary copy with
a deliberately bad include and require that they fail.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PURE = ("la", "model", "integrator", "control", "safety")
# folders whose headers the pure libraries must not reach
FORBIDDEN_DIRS = ("firmware/src/exec", "firmware/src/link", "firmware/src/hal", "firmware/src/posix",
                  "firmware/target", "build/gen")
# public headers (firmware/include/rths/NAME) of exec, link, hal and posix: by name, so
# a header another engineer adds to one of those modules is covered without a list edit
FORBIDDEN_HEADER = re.compile(
    r"^(exec|config_|telemetry|link|hal|loop|posix|target)[a-z0-9_]*\.h$")
HIL_PARTS = ("emu", "sil", "rt")
NM_FORBIDDEN = re.compile(r"^(lcm_|_lcm|rths_lcm_|rths_link_|rths_auth_|crypto_|sodium_|randombytes_)")


def deps(root: Path, src: Path, inc: list[str]) -> list[Path]:
    """Non-system headers src includes (transitively), resolved against root."""
    cxx = src.suffix == ".cpp"
    cmd = (["g++", "-std=c++17", "-isystem", "/usr/include/eigen3", "-DEIGEN_NO_MALLOC"]
           if cxx else ["gcc", "-std=c11", "-D_POSIX_C_SOURCE=200809L"])
    cmd += [f"-I{root / i}" for i in inc] + ["-MM", str(src)]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=root)
    if r.returncode != 0:
        raise AssertionError(f"{src}: the dependency scan failed:\n{r.stderr}")
    words = r.stdout.replace("\\\n", " ").split()[1:]  # after "obj.o:"
    return [(root / w).resolve() for w in words if not w.endswith((".c", ".cpp"))]


def pure_sources(root: Path) -> list[Path]:
    out = []
    for m in PURE:
        d = root / "firmware" / "src" / m
        out += sorted(d.glob("*.c")) + sorted(d.glob("*.cpp")) + sorted(d.glob("*/*.c")) + \
            sorted(d.glob("*/*.cpp"))
    return out


def pure_violations(root: Path) -> list[str]:
    """'source: header' for every forbidden header a pure library reaches."""
    root = root.resolve()
    bad = []
    dirs = [(root / d).resolve() for d in FORBIDDEN_DIRS]
    pub = (root / "firmware" / "include" / "rths").resolve()
    for src in pure_sources(root):
        for h in deps(root, src, ["firmware/include"]):
            if any(h.is_relative_to(d) for d in dirs) or \
                    (h.parent == pub and FORBIDDEN_HEADER.match(h.name)):
                bad.append(f"{src.relative_to(root)}: {h.relative_to(root)}")
    return bad


def hil_violations(root: Path) -> list[str]:
    """'source: header' for every header of another hil part a hil source reaches."""
    root = root.resolve()
    public = [(root / "firmware" / "include").resolve(), (root / "hil" / "include").resolve()]
    bad = []
    for part in HIL_PARTS:
        own = (root / "hil" / part).resolve()
        for src in sorted(own.glob("*.c")):
            for h in deps(root, src, ["firmware/include", "hil/include"]):
                if not (h.is_relative_to(own) or any(h.is_relative_to(p) for p in public)):
                    bad.append(f"{src.relative_to(root)}: {h.relative_to(root)}")
    return bad


def nm_violations(binary: Path) -> list[str]:
    out = subprocess.run(["nm", str(binary)], capture_output=True, text=True, check=True).stdout
    syms = {ln.split()[-1].split("@")[0] for ln in out.splitlines() if ln.strip()}
    return sorted(s for s in syms if NM_FORBIDDEN.match(s))


# ---- the checks on this tree -----------------------------------------------------------

def test_pure_libraries_include_no_exec_link_hal_target():
    srcs = pure_sources(ROOT)
    assert len(srcs) >= 10, srcs          # the scan sees the libraries at all
    bad = pure_violations(ROOT)
    assert not bad, "pure libraries reach exec/link/hal/posix/target headers:\n" + "\n".join(bad)


def test_hil_parts_include_no_private_header_of_another_part():
    bad = hil_violations(ROOT)
    assert not bad, "hil files include another part's private header:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", ["rths-emu"])
def test_rths_emu_links_no_lcm_or_link_layer(name):
    b = ROOT / "build" / "bin" / name
    if not b.exists():
        pytest.skip(f"{b} not built (make build)")
    bad = nm_violations(b)
    assert not bad, f"{name} contains LCM / link symbols: {bad[:20]}"
    # and the lab it runs is there (the check is not vacuous)
    assert "rths_lab_step" in subprocess.run(["nm", str(b)], capture_output=True, text=True).stdout


def test_the_target_still_has_them():
    """The nm pattern matches what rths-target links (LCM, link layer, libsodium calls)."""
    b = ROOT / "build" / "bin" / "rths-target"
    if not b.exists():
        pytest.skip(f"{b} not built (make build)")
    bad = nm_violations(b)
    assert any(s.startswith("lcm_") for s in bad) and any(s.startswith("rths_link_") for s in bad)


# ---- tests of the tests: a deliberately bad include makes them fail --------------------

@pytest.fixture
def tree(tmp_path):
    """A copy of the sources the checks read."""
    for d in ("firmware/include", "firmware/src", "hil"):
        shutil.copytree(ROOT / d, tmp_path / d, ignore=shutil.ignore_patterns("*.o", "*.d"))
    return tmp_path


def _prepend(p: Path, line: str) -> None:
    p.write_text(line + "\n" + p.read_text())


def test_copy_is_clean(tree):
    assert pure_violations(tree) == [] and hil_violations(tree) == []


@pytest.mark.parametrize("module,header", [("safety/safety.c", "rths/exec.h"),
                                           ("control/ats.c", "rths/hal.h"),
                                           ("la/la_kernels.c", "rths/loop.h"),
                                           ("integrator/integrator.c", "rths/link.h"),
                                           ("model/model.c", "rths/telemetry.h")])
def test_direct_bad_include_fails(tree, module, header):
    _prepend(tree / "firmware" / "src" / module, f'#include "{header}"')
    bad = pure_violations(tree)
    assert any(b.startswith(f"firmware/src/{module}:") and b.endswith(header) for b in bad), bad


def test_bad_include_through_a_header_fails(tree):
    # safety.h pulls in the hal: every safety source reaches it through its own header
    _prepend(tree / "firmware" / "include" / "rths" / "safety.h", '#include "rths/hal_shm.h"')
    bad = pure_violations(tree)
    assert any(b.startswith("firmware/src/safety/safety.c:") and b.endswith("rths/hal_shm.h")
               for b in bad), bad


def test_private_source_header_fails(tree):
    # a relative include of exec's (or the target's) own folder
    (tree / "firmware" / "src" / "exec" / "exec_private.h").write_text("#define X 1\n")
    _prepend(tree / "firmware" / "src" / "control" / "mr.c", '#include "../exec/exec_private.h"')
    bad = pure_violations(tree)
    assert any("firmware/src/exec/exec_private.h" in b for b in bad), bad


def test_hil_private_header_of_another_part_fails(tree):
    _prepend(tree / "hil" / "rt" / "rths_emu_main.c", '#include "../sil/sil_internal.h"')
    bad = hil_violations(tree)
    assert bad == ["hil/rt/rths_emu_main.c: hil/sil/sil_internal.h"], bad


def test_nm_pattern_catches_link_symbols(tmp_path):
    """An object that defines a link-layer and an LCM symbol is reported by name."""
    src = tmp_path / "x.c"
    src.write_text("int rths_link_decode_chunk(void) { return 0; }\nint lcm_publish(void) { return 1; }\n"
                   "int rths_lab_ok(void) { return 2; }\n")
    obj = tmp_path / "x.o"
    subprocess.run(["gcc", "-c", str(src), "-o", str(obj)], check=True)
    assert nm_violations(obj) == ["lcm_publish", "rths_link_decode_chunk"]
