"""Import an existing OpenSees model: ``rths import-opensees model.py`` (openseespy) or
``model.tcl`` (a Tcl subset) -> the test file's FE model section ``[fe]`` (docs/fe.md).

openseespy scripts run unchanged against a *recording stand-in* of the
``openseespy.opensees`` module: every call is recorded with the line of the user's script
that made it.  Model and query commands are also forwarded to the real openseespy when it
is installed (so ``eigen``, ``nodeCoord``, ``getNodeTags`` ... return real values: a
script that computes its Rayleigh coefficients from ``eigen`` imports correctly); the
analysis commands that would run or write anything (``analyze``, ``recorder``,
``printModel``, ...) are recorded and not executed.  Tcl scripts are interpreted by a
small Tcl subset (set, expr, incr, for, foreach, if, puts, proc-free) producing the same
command records.

The records are translated into the FE description (tags kept, SI units as the script's
units are taken to be SI).  Every command is accounted for: translated, ignored with a
reason (analysis control, output) or unsupported (listed with its line; the import fails
unless ``partial=True``).  Nothing is dropped silently.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import re
import runpy
import sys
import types
from pathlib import Path

__all__ = ["Command", "ImportResult", "ImportFailed", "record_python", "record_tcl",
           "translate", "import_file", "to_toml"]


class ImportFailed(Exception):
    """The script could not be run or interpreted; the message names the line."""


@dataclasses.dataclass
class Command:
    name: str
    args: list
    line: int
    file: str = ""

    def where(self):
        return f"{Path(self.file).name}:{self.line}" if self.file else f"line {self.line}"


@dataclasses.dataclass
class Issue:
    line: int
    command: str
    reason: str
    file: str = ""

    def __str__(self):
        loc = f"{Path(self.file).name}:{self.line}" if self.file else f"line {self.line}"
        return f"{loc}: {self.command}: {self.reason}"


@dataclasses.dataclass
class ImportResult:
    fe: dict
    unsupported: list
    ignored: list
    notes: list
    analysis: dict
    commands: int

    @property
    def ok(self):
        return not self.unsupported


# ---------------------------------------------------------------------------------------
# recording stand-in of openseespy.opensees
# ---------------------------------------------------------------------------------------

# commands that would run an analysis or write output: recorded, never executed
_NOT_FORWARDED = {"analyze", "recorder", "record", "printModel", "printA", "printB",
                  "printGID", "database", "save", "restore", "logFile", "start", "stop",
                  "remove", "reset", "setTime", "loadConst", "wipeAnalysis", "exit",
                  "stripXML", "convertBinaryToText", "convertTextToBinary", "setMaxOpenFiles",
                  "partition", "domainChange", "setNodeDisp", "setNodeVel", "setNodeAccel",
                  "reactions", "sensitivityAlgorithm", "computeGradients"}


def _user_frame(ours):
    """(file, line) of the innermost frame that is neither this module nor Python's
    (frame walk: inspect.stack() reads source files and costs ~10 ms per call)."""
    fr = sys._getframe(2)
    while fr is not None:
        fn = fr.f_code.co_filename
        if not (fn == ours or fn.startswith(sys.prefix) or fn.startswith(sys.base_prefix)
                or fn.startswith("<")):
            return os.path.abspath(fn), fr.f_lineno
        fr = fr.f_back
    return "", 0


# `from openseespy.opensees import *` without openseespy installed: the usual commands
_STAR_NAMES = (
    "wipe model node fix fixX fixY mass equalDOF rigidDiaphragm rigidLink uniaxialMaterial "
    "nDMaterial section patch layer fiber geomTransf beamIntegration element rayleigh "
    "modalDamping timeSeries pattern load eleLoad sp constraints numberer system test "
    "algorithm integrator analysis analyze eigen loadConst setTime getTime recorder record "
    "remove reset wipeAnalysis nodeDisp nodeVel nodeAccel nodeCoord nodeReaction reactions "
    "nodeEigenvector nodeMass nodeResponse eleResponse eleForce basicDeformation basicForce "
    "sectionForce sectionDeformation getNodeTags getEleTags getLoadFactor setNodeAccel "
    "setNodeDisp setNodeVel printModel logFile start stop region domainChange "
    "testUniaxialMaterial setStrain getStrain getStress getTangent").split()


class _Recorder(types.ModuleType):
    def __init__(self, real, log):
        super().__init__("openseespy.opensees")
        self._real = real
        self._log = log
        self._ours = __file__
        # a star import takes __all__: every public command of the real module (or the list)
        names = [n for n in dir(real) if not n.startswith("_")] if real is not None else []
        self.__all__ = sorted(set(names) | set(_STAR_NAMES))

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        real, log, ours = self._real, self._log, self._ours

        def call(*args, **kwargs):
            f, ln = _user_frame(ours)
            log.append(Command(name, list(args) + [f"{k}={v}" for k, v in kwargs.items()], ln, f))
            if real is None or name in _NOT_FORWARDED:
                return _stub_value(name, args, log)
            try:
                return getattr(real, name)(*args, **kwargs)
            except Exception as e:  # noqa: BLE001 -- OpenSees' own error, reported with the line
                raise ImportFailed(f"{Path(f).name}:{ln}: {name}: OpenSees refused it: {e}") from None
        return call


def _stub_value(name, args, log):
    if name == "analyze":
        return 0
    if name in ("getNodeTags",):
        return [c.args[0] for c in log if c.name == "node"]
    if name in ("getEleTags",):
        return [c.args[1] for c in log if c.name == "element"]
    if name == "nodeCoord":
        for c in reversed(log):
            if c.name == "node" and c.args and c.args[0] == args[0]:
                xy = [float(v) for v in c.args[1:3]]
                return xy if len(args) < 2 else xy[int(args[1]) - 1]
    if name in ("eigen",):
        raise ImportFailed("eigen needs the real OpenSees: pip install openseespy")
    return 0


class _Stub(types.ModuleType):
    """Any other module a script imports for plots (opsvis, openseespy.postprocessing):
    calls are recorded as ignored."""

    def __init__(self, name, log):
        super().__init__(name)
        self._log = log
        self.__path__ = []

    def __getattr__(self, attr):
        if attr.startswith("__"):
            raise AttributeError(attr)
        log, ours = self._log, __file__
        name = self.__name__

        def call(*args, **kwargs):
            f, ln = _user_frame(ours)
            log.append(Command(f"{name}.{attr}", list(args), ln, f))
            return None
        return call


def record_python(path):
    """Run an openseespy script against the recording stand-in; returns the commands."""
    path = os.path.abspath(path)
    try:
        import openseespy.opensees as real  # noqa: F401
        real.wipe()
    except Exception:  # noqa: BLE001 -- openseespy is optional: queries then stub
        real = None
    log = []
    rec = _Recorder(real, log)
    pkg = types.ModuleType("openseespy")
    pkg.__path__ = []
    pkg.opensees = rec
    saved = {k: sys.modules.get(k) for k in ("openseespy", "openseespy.opensees", "opensees",
                                            "opsvis", "openseespy.postprocessing",
                                            "openseespy.postprocessing.Get_Rendering",
                                            "openseespy.postprocessing.ops_vis", "vfo")}
    sys.modules["openseespy"] = pkg
    sys.modules["openseespy.opensees"] = rec
    sys.modules["opensees"] = rec
    for k in ("opsvis", "openseespy.postprocessing", "openseespy.postprocessing.Get_Rendering",
              "openseespy.postprocessing.ops_vis", "vfo"):
        sys.modules[k] = _Stub(k, log)
    cwd, argv = os.getcwd(), sys.argv
    try:
        os.chdir(os.path.dirname(path))
        sys.argv = [path]
        with contextlib.redirect_stdout(io.StringIO()):
            runpy.run_path(path, run_name="__main__")
    except ImportFailed:
        raise
    except SystemExit:
        pass
    except Exception as e:  # noqa: BLE001 -- the user's script failed: say where
        tb = e.__traceback__
        ln = 0
        while tb is not None:
            if os.path.abspath(tb.tb_frame.f_code.co_filename) == path:
                ln = tb.tb_lineno
            tb = tb.tb_next
        raise ImportFailed(f"{Path(path).name}:{ln}: the script raised {type(e).__name__}: {e}") from None
    finally:
        os.chdir(cwd)
        sys.argv = argv
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
        if real is not None:
            with contextlib.suppress(Exception):
                real.wipe()
    return log


# ---------------------------------------------------------------------------------------
# Tcl subset
# ---------------------------------------------------------------------------------------

_EXPR_FUNCS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
               "asin": math.asin, "acos": math.acos, "atan": math.atan, "atan2": math.atan2,
               "exp": math.exp, "log": math.log, "log10": math.log10, "pow": math.pow,
               "abs": abs, "double": float, "int": int, "round": round, "floor": math.floor,
               "ceil": math.ceil, "fmod": math.fmod, "hypot": math.hypot}


class _Tcl:
    def __init__(self, path):
        self.path = os.path.abspath(path)
        self.vars = {"PI": math.pi}
        self.log = []
        self.unsupported = []

    # -- words ---------------------------------------------------------------------------
    def split_commands(self, text, line0=1):
        """[(line, [raw words])] of a script (braces group; ; and newlines separate)."""
        cmds, words, cur, depth, brk, i, line, start_line = [], [], "", 0, 0, 0, line0, line0
        in_quote = False
        while i < len(text):
            ch = text[i]
            if ch == "\\" and i + 1 < len(text) and text[i + 1] == "\n":
                i += 2
                line += 1
                if depth == 0 and brk == 0:
                    if cur:
                        words.append(cur)
                        cur = ""
                else:
                    cur += " "
                continue
            if depth == 0 and brk == 0 and not in_quote and ch == "#" and not words and not cur:
                while i < len(text) and text[i] != "\n":
                    i += 1
                continue
            if ch == "{" and not in_quote and brk == 0:
                depth += 1
                cur += ch
            elif ch == "}" and not in_quote and brk == 0:
                depth -= 1
                cur += ch
            elif ch == "[" and not in_quote and depth == 0:
                brk += 1
                cur += ch
            elif ch == "]" and not in_quote and depth == 0:
                brk -= 1
                cur += ch
            elif ch == '"' and depth == 0 and brk == 0:
                in_quote = not in_quote
                cur += ch
            elif ch in " \t\r" and depth == 0 and brk == 0 and not in_quote:
                if cur:
                    words.append(cur)
                    cur = ""
            elif ch in "\n;" and depth == 0 and brk == 0 and not in_quote:
                if cur:
                    words.append(cur)
                    cur = ""
                if words:
                    cmds.append((start_line, words))
                words = []
                if ch == "\n":
                    line += 1
                start_line = line
            else:
                if ch == "\n":
                    line += 1
                cur += ch
            i += 1
            if not words and not cur:
                start_line = line
        if cur:
            words.append(cur)
        if words:
            cmds.append((start_line, words))
        return cmds

    def subst(self, w, line):
        """A word's value: braces literal, $var and [cmd] substituted."""
        if w.startswith("{") and w.endswith("}"):
            return w[1:-1]
        if w.startswith('"') and w.endswith('"'):
            w = w[1:-1]
        out, i = "", 0
        while i < len(w):
            ch = w[i]
            if ch == "$":
                m = re.match(r"\$(\{[^}]*\}|[A-Za-z_][A-Za-z_0-9]*(\([^)]*\))?)", w[i:])
                if not m:
                    out += ch
                    i += 1
                    continue
                name = m.group(1).strip("{}")
                if "(" in name:  # array element name(index)
                    base, idx = name[:-1].split("(", 1)
                    name = f"{base}({self.subst(idx, line)})"
                if name not in self.vars:
                    raise ImportFailed(f"{Path(self.path).name}:{line}: variable {name} is not set")
                out += str(self.vars[name])
                i += len(m.group(0))
            elif ch == "[":
                depth, j = 1, i + 1
                while j < len(w) and depth:
                    depth += {"[": 1, "]": -1}.get(w[j], 0)
                    j += 1
                out += str(self.eval_script(w[i + 1:j - 1], line))
                i = j
            else:
                out += ch
                i += 1
        return out

    def expr(self, s, line):
        s = self.subst(s, line) if ("$" in s or "[" in s) else s
        py = re.sub(r"\*\*", "**", s)
        py = py.replace("&&", " and ").replace("||", " or ").replace("!=", "!=")
        py = re.sub(r"(?<![=!<>])!(?!=)", " not ", py)
        if re.search(r"[A-Za-z_]\w*\s*\(", py) is None and re.search(r"[A-Za-z_]", py.replace("e", "").replace("E", "")):
            pass
        try:
            v = eval(py, {"__builtins__": {}}, _EXPR_FUNCS)  # noqa: S307 -- restricted: math only
        except Exception as e:  # noqa: BLE001
            raise ImportFailed(f"{Path(self.path).name}:{line}: expr {s!r}: {e}") from None
        if isinstance(v, bool):
            return int(v)
        return v

    def eval_script(self, text, line):
        result = ""
        for ln, words in self.split_commands(text, line):
            result = self.run(ln, words)
        return result

    # -- commands ------------------------------------------------------------------------
    def run(self, line, words):
        name = words[0]
        if name == "set":
            var = self.subst(words[1], line)
            if len(words) == 2:
                return self.vars.get(var, "")
            self.vars[var] = self.subst(words[2], line)
            return self.vars[var]
        if name == "expr":
            return self.expr(" ".join(words[1:]), line)
        if name == "incr":
            var = words[1]
            by = float(self.subst(words[2], line)) if len(words) > 2 else 1
            v = float(self.vars.get(var, 0)) + by
            self.vars[var] = int(v) if v == int(v) else v
            return self.vars[var]
        if name == "puts":
            return ""
        if name == "for":
            self.eval_script(self.subst(words[1], line), line)
            n = 0
            while self.expr(self.subst(words[2], line) if not words[2].startswith("{") else words[2][1:-1], line):
                self.eval_script(words[4][1:-1] if words[4].startswith("{") else words[4], line)
                self.eval_script(self.subst(words[3], line), line)
                n += 1
                if n > 10_000_000:
                    raise ImportFailed(f"{Path(self.path).name}:{line}: for loop does not end")
            return ""
        if name == "foreach":
            var = words[1]
            items = self.subst(words[2], line).split()
            body = words[3][1:-1] if words[3].startswith("{") else words[3]
            for it in items:
                self.vars[var] = it
                self.eval_script(body, line)
            return ""
        if name == "if":
            k = 1
            while k < len(words):
                cond = words[k][1:-1] if words[k].startswith("{") else words[k]
                body = words[k + 1]
                if body == "then":
                    k += 1
                    body = words[k + 1]
                if self.expr(cond, line):
                    return self.eval_script(body[1:-1] if body.startswith("{") else body, line)
                k += 2
                if k < len(words) and words[k] == "elseif":
                    k += 1
                    continue
                if k < len(words) and words[k] == "else":
                    b = words[k + 1]
                    return self.eval_script(b[1:-1] if b.startswith("{") else b, line)
                break
            return ""
        if name in ("wipe", "model", "node", "fix", "mass", "equalDOF", "rigidDiaphragm",
                    "rigidLink", "uniaxialMaterial", "section", "patch", "layer", "fiber",
                    "geomTransf", "beamIntegration", "element", "timeSeries", "pattern", "load",
                    "rayleigh", "recorder", "constraints", "numberer", "system", "test",
                    "algorithm", "integrator", "analysis", "analyze", "loadConst", "setTime",
                    "wipeAnalysis", "eigen", "fixX", "fixY", "fixZ", "sp", "eleLoad",
                    "region", "nDMaterial", "printModel", "source", "file", "open", "close",
                    "proc", "return", "while", "array", "lappend", "list", "llength", "lindex",
                    "string", "format", "exit", "getTime", "nodeDisp", "reactions"):
            if name in ("pattern", "section") and len(words) >= 3 and words[-1].startswith("{"):
                args = [self.subst(w, line) for w in words[1:-1]]
                self.log.append(Command(name, _nums(args), line, self.path))
                self.eval_script(words[-1][1:-1], line)
                self.log.append(Command(f"end_{name}", [], line, self.path))
                return ""
            args = [self.subst(w, line) for w in words[1:]]
            self.log.append(Command(name, _nums(args), line, self.path))
            if name == "eigen":
                raise ImportFailed(f"{Path(self.path).name}:{line}: eigen in a Tcl script: compute the "
                                   "Rayleigh coefficients by hand (the Tcl import does not run OpenSees)")
            return 0 if name == "analyze" else ""
        self.log.append(Command(name, [self.subst(w, line) for w in words[1:]], line, self.path))
        return ""


def _nums(args):
    out = []
    for a in args:
        try:
            f = float(a)
            out.append(int(f) if re.fullmatch(r"[-+]?\d+", a.strip()) else f)
        except (TypeError, ValueError):
            out.append(a)
    return out


def record_tcl(path):
    t = _Tcl(path)
    text = Path(path).read_text()
    cwd = os.getcwd()
    try:
        os.chdir(os.path.dirname(os.path.abspath(path)))
        t.eval_script(text, 1)
    finally:
        os.chdir(cwd)
    return t.log


# ---------------------------------------------------------------------------------------
# translation
# ---------------------------------------------------------------------------------------

MATERIALS = {"Elastic": 2, "ElasticPP": 4, "Steel01": 7, "Steel02": 11, "Concrete01": 4,
             "Hysteretic": 17, "BoucWen": 11, "SAWS": 10, "Viscous": 3}
_IGNORED = {
    "constraints": "analysis control (the FE model always eliminates constraints by transformation)",
    "numberer": "analysis control (equations are numbered by the fill-reducing ordering)",
    "system": "analysis control (the firmware factors its own sparse system)",
    "test": "analysis control", "algorithm": "analysis control (explicit integrators: Linear)",
    "analysis": "analysis control", "wipeAnalysis": "analysis control",
    "integrator": "analysis control: set the integrator in the test file ([integrator])",
    "analyze": "analysis run: the test file's run settings apply",
    "printModel": "output", "puts": "output", "record": "output", "logFile": "output",
    "setTime": "analysis time", "reactions": "output", "eigen": "query (its values were used)",
    "getTime": "query", "nodeDisp": "query", "nodeCoord": "query", "getNodeTags": "query",
    "getEleTags": "query", "nodeReaction": "query", "eleResponse": "query", "nodeVel": "query",
    "nodeAccel": "query", "getLoadFactor": "query", "start": "timer", "stop": "timer",
    "model": "", "wipe": "", "end_pattern": "", "end_section": "", "domainChange": "",
}


def _s(x):
    return str(x).strip().lstrip("-").lower()


class _Translator:
    def __init__(self):
        self.reset()

    def reset(self):
        self.nodes, self.fix, self.mass = {}, {}, {}
        self.equal = []
        self.mats, self.secs, self.transf, self.integ = {}, {}, {}, {}
        self.elems = []
        self.series, self.patterns, self.excite = {}, [], []
        self.rayleigh = None
        self.recorders = []
        self.cur_sec = None
        self.cur_pat = None
        self.time = 0.0
        self.static_incr = None
        self.analysis = {}
        self.set_accel = False
        self.unsupported, self.ignored, self.notes = [], [], []
        self.ndm_ok = False

    def bad(self, c, reason):
        self.unsupported.append(Issue(c.line, c.name, reason, c.file))

    def ign(self, c, reason):
        self.ignored.append(Issue(c.line, c.name, reason, c.file))

    def run(self, cmds):
        for c in cmds:
            h = getattr(self, "c_" + c.name.replace(".", "_"), None)
            try:
                if h is not None:
                    h(c)
                elif "." in c.name:
                    self.ign(c, "plotting / post-processing module")
                elif c.name in _IGNORED:
                    if _IGNORED[c.name]:
                        self.ign(c, _IGNORED[c.name])
                else:
                    self.bad(c, "command not supported by the FE model")
            except (IndexError, ValueError, TypeError, KeyError) as e:
                self.bad(c, f"arguments not understood ({type(e).__name__}: {e})")

    # -- model ---------------------------------------------------------------------------
    def c_wipe(self, c):
        self.reset()

    def c_model(self, c):
        a = [_s(x) for x in c.args]
        ndm = a[a.index("ndm") + 1] if "ndm" in a else None
        ndf = a[a.index("ndf") + 1] if "ndf" in a else None
        if a[0] != "basic" or str(ndm) != "2" or str(ndf) != "3":
            self.bad(c, "only 2D frames: model basic -ndm 2 -ndf 3")
        else:
            self.ndm_ok = True

    def c_node(self, c):
        tag = int(c.args[0])
        self.nodes[tag] = [float(c.args[1]), float(c.args[2])]
        rest = c.args[3:]
        if rest:
            if _s(rest[0]) == "mass":
                self.mass[tag] = [float(v) for v in rest[1:4]]
            else:
                self.bad(c, f"node option {rest[0]} not supported")

    def c_fix(self, c):
        self.fix[int(c.args[0])] = [int(v) for v in c.args[1:4]]

    def c_mass(self, c):
        self.mass[int(c.args[0])] = [float(v) for v in c.args[1:4]]

    def c_equalDOF(self, c):
        self.equal.append([int(c.args[0]), int(c.args[1]), [int(v) for v in c.args[2:]]])

    def c_rigidDiaphragm(self, c):
        self.bad(c, "rigidDiaphragm needs a 3D model in OpenSees; in 2D tie the floor with "
                    "equalDOF rNode cNode 1 (or the test file's rigid_diaphragm)")

    def c_uniaxialMaterial(self, c):
        name, tag, params = str(c.args[0]), int(c.args[1]), c.args[2:]
        if name not in MATERIALS:
            return self.bad(c, f"uniaxialMaterial {name} not supported (supported: {', '.join(MATERIALS)})")
        if any(isinstance(p, str) for p in params):
            return self.bad(c, f"uniaxialMaterial {name}: option {next(p for p in params if isinstance(p, str))} not supported")
        p = [float(v) for v in params]
        if name == "Elastic" and len(p) > 2:
            return self.bad(c, "Elastic: Eneg not supported")
        self.mats[tag] = {"tag": tag, "type": name, "params": p}

    def c_section(self, c):
        kind, tag = str(c.args[0]), int(c.args[1])
        if kind != "Fiber":
            self.cur_sec = None
            return self.bad(c, f"section {kind} not supported (Fiber only)")
        opts = [_s(x) for x in c.args[2:] if isinstance(x, str)]
        s = {"tag": tag, "type": "Fiber", "patches": [], "layers": [], "fibers": []}
        if "nocentroid" in opts:
            s["no_centroid"] = True
        if "gj" in opts:
            self.notes.append(Issue(c.line, "section", "-GJ ignored (2D)", c.file))
        self.secs[tag] = s
        self.cur_sec = s

    def c_patch(self, c):
        if self.cur_sec is None:
            return self.bad(c, "patch outside a Fiber section")
        kind = str(c.args[0])
        if kind not in ("rect", "quad"):
            return self.bad(c, f"patch {kind} not supported (rect, quad)")
        n = 4 if kind == "rect" else 8
        self.cur_sec["patches"].append({"kind": kind, "material": int(c.args[1]),
                                        "divisions": [int(c.args[2]), int(c.args[3])],
                                        "coords": [float(v) for v in c.args[4:4 + n]]})

    def c_layer(self, c):
        if self.cur_sec is None:
            return self.bad(c, "layer outside a Fiber section")
        if str(c.args[0]) != "straight":
            return self.bad(c, f"layer {c.args[0]} not supported (straight)")
        self.cur_sec["layers"].append({"kind": "straight", "material": int(c.args[1]),
                                       "bars": int(c.args[2]), "area": float(c.args[3]),
                                       "coords": [float(v) for v in c.args[4:8]]})

    def c_fiber(self, c):
        if self.cur_sec is None:
            return self.bad(c, "fiber outside a Fiber section")
        self.cur_sec["fibers"].append([float(c.args[0]), float(c.args[1]), float(c.args[2]),
                                       int(c.args[3])])

    def c_end_section(self, c):
        self.cur_sec = None

    def c_geomTransf(self, c):
        kind, tag = str(c.args[0]), int(c.args[1])
        if kind not in ("Linear", "PDelta", "Corotational"):
            return self.bad(c, f"geomTransf {kind} not supported")
        if len(c.args) > 2:
            return self.bad(c, f"geomTransf option {c.args[2]} not supported")
        self.transf[tag] = kind

    def c_beamIntegration(self, c):
        kind, tag = str(c.args[0]), int(c.args[1])
        if kind not in ("Legendre", "Lobatto"):
            return self.bad(c, f"beamIntegration {kind} not supported (Legendre, Lobatto)")
        self.integ[tag] = (kind, int(c.args[2]), int(c.args[3]))

    def _lumped(self, c, i, j, rho):
        (xi, yi), (xj, yj) = self.nodes[i], self.nodes[j]
        half = 0.5 * rho * math.hypot(xj - xi, yj - yi)
        for n in (i, j):
            m = self.mass.setdefault(n, [0.0, 0.0, 0.0])
            m[0] += half
            m[1] += half
        self.notes.append(Issue(c.line, "element", f"-mass {rho} lumped at the nodes", c.file))

    def c_element(self, c):
        t, tag = str(c.args[0]), int(c.args[1])
        a = c.args[2:]
        i, j = int(a[0]), int(a[1])
        for n in (i, j):
            if n not in self.nodes:
                return self.bad(c, f"node {n} is not defined")
        e = {"tag": tag, "nodes": [i, j]}
        if t == "elasticBeamColumn":
            if len(a) >= 6 and not isinstance(a[5], str) and isinstance(a[2], (int, float)):
                A, E, Iz, tr = float(a[2]), float(a[3]), float(a[4]), int(a[5])
                opts = a[6:]
            else:
                return self.bad(c, "elasticBeamColumn with a section tag not supported (A E Iz transfTag)")
            e.update(type=t, A=A, E=E, Iz=Iz, transf=self.transf.get(tr, tr))
        elif t in ("dispBeamColumn", "forceBeamColumn", "nonlinearBeamColumn"):
            if len(a) >= 4 and all(not isinstance(x, str) for x in a[2:4]) and \
                    int(a[3]) in self.integ and (len(a) == 4 or isinstance(a[4], str)):
                tr, it = int(a[2]), int(a[3])
                kind, sec, npts = self.integ[it]
                opts = a[4:]
            else:  # old syntax: numIntgrPts secTag transfTag <-integration type>
                npts, sec, tr = int(a[2]), int(a[3]), int(a[4])
                opts = a[5:]
                kind = "Legendre" if t == "dispBeamColumn" else "Lobatto"
                if "-integration" in [str(o) for o in opts]:
                    k = [str(o) for o in opts].index("-integration")
                    kind = str(opts[k + 1])
                    opts = opts[:k] + opts[k + 2:]
            if sec not in self.secs:
                return self.bad(c, f"section {sec} is not a Fiber section of this model")
            e.update(type="forceBeamColumn" if t == "nonlinearBeamColumn" else t,
                     transf=self.transf.get(tr, tr), section=sec, integration=kind, points=npts)
            if e["type"] == "forceBeamColumn":
                e.update(iterations=10, tolerance=1e-12)  # OpenSees' defaults
        elif t in ("zeroLength", "twoNodeLink"):
            opts = list(a[2:])
            mats, dirs = [], []
            k = 0
            while k < len(opts):
                o = _s(opts[k]) if isinstance(opts[k], str) else None
                if o == "mat":
                    k += 1
                    while k < len(opts) and not isinstance(opts[k], str):
                        mats.append(int(opts[k]))
                        k += 1
                elif o == "dir":
                    k += 1
                    while k < len(opts) and not isinstance(opts[k], str):
                        dirs.append(int(opts[k]))
                        k += 1
                elif o == "orient":
                    v = [float(x) for x in opts[k + 1:k + 7]]
                    if len(v) != 6 or v[2] != 0.0 or v[5] != 0.0:
                        return self.bad(c, "-orient: 2D vectors (x3 = yp3 = 0) expected")
                    e["orient"] = [v[0], v[1], v[3], v[4]]
                    k += 7
                elif o == "dorayleigh":
                    e["do_rayleigh"] = bool(int(opts[k + 1]))
                    k += 2
                elif o == "sheardist" and t == "twoNodeLink":
                    e["shear_dist"] = float(opts[k + 1])
                    k += 2
                else:
                    return self.bad(c, f"{t} option {opts[k]} not supported")
            if not mats or len(mats) != len(dirs):
                return self.bad(c, "-mat and -dir must list the same number of entries")
            if t == "zeroLength":  # 2D (ndf 3): OpenSees reads -dir 6 as the rotation, = 3
                dirs = [3 if d == 6 else d for d in dirs]
            if any(d not in (1, 2, 3) for d in dirs):
                return self.bad(c, f"-dir {' '.join(map(str, dirs))}: 2D directions are 1 (x), 2 (y), "
                                   "3 (rz; zeroLength also 6)")
            e.update(type=t, materials=mats, dirs=dirs)
            opts = []
        elif t in ("truss", "Truss", "corotTruss", "CorotTruss"):
            A, mat = float(a[2]), int(a[3])
            e.update(type="truss", A=A, material=mat)
            if t.lower().startswith("corot"):
                e["corotational"] = True
            opts = list(a[4:])
            k = 0
            while k < len(opts):
                o = _s(opts[k])
                if o == "dorayleigh":
                    e["do_rayleigh"] = bool(int(opts[k + 1]))
                    k += 2
                elif o == "rho":
                    self._lumped(c, i, j, float(opts[k + 1]))
                    k += 2
                else:
                    return self.bad(c, f"truss option {opts[k]} not supported")
            opts = []
        else:
            return self.bad(c, f"element {t} not supported (elasticBeamColumn, dispBeamColumn, "
                               "forceBeamColumn, zeroLength, truss, corotTruss, twoNodeLink)")
        # beam options
        k = 0
        opts = list(opts)
        while k < len(opts):
            o = _s(opts[k]) if isinstance(opts[k], str) else str(opts[k])
            if o == "mass":
                self._lumped(c, i, j, float(opts[k + 1]))
                k += 2
            elif o == "iter" and e.get("type") == "forceBeamColumn":
                e["iterations"] = int(opts[k + 1])
                e["tolerance"] = float(opts[k + 2]) if k + 2 < len(opts) and not isinstance(opts[k + 2], str) else 1e-12
                k += 3 if k + 2 < len(opts) and not isinstance(opts[k + 2], str) else 2
            else:
                return self.bad(c, f"{t} option {opts[k]} not supported (e.g. -cMass, -release)")
        if isinstance(e.get("transf"), int):
            return self.bad(c, f"geomTransf {e['transf']} is not defined")
        self.elems.append(e)

    # -- damping, loads ------------------------------------------------------------------
    def c_rayleigh(self, c):
        am, bk, bk0, bkc = (float(v) for v in c.args[:4])
        if bk != 0.0 or bkc != 0.0:
            return self.bad(c, "rayleigh with the current or committed stiffness (betaK, betaKcomm) "
                               "is not supported: the FE model uses the initial stiffness "
                               "(rayleigh alphaM 0 betaKinit 0); the two differ by ~2.5 % once "
                               "hinges yield")
        self.rayleigh = {"alpha_m": am, "beta_k_init": bk0}

    def c_timeSeries(self, c):
        kind, tag = str(c.args[0]), int(c.args[1])
        a = list(c.args[2:])
        s = {"tag": tag, "type": kind}
        opts = {}
        k = 0
        if kind == "Trig" or kind == "Sine":
            s["type"] = "Trig"
            s["start"], s["end"], s["period"] = float(a[0]), float(a[1]), float(a[2])
            k = 3
        while k < len(a):
            o = _s(a[k]) if isinstance(a[k], str) else None
            if o == "values":
                vals = []
                k += 1
                while k < len(a) and not isinstance(a[k], str):
                    vals.append(float(a[k]))
                    k += 1
                opts["values"] = vals
            elif o == "filepath":
                opts["values"] = _read_values(a[k + 1], c)
                self.notes.append(Issue(c.line, "timeSeries", f"values read from {a[k + 1]}", c.file))
                k += 2
            elif o in ("dt", "factor", "starttime", "shift", "tstart"):
                opts[o] = float(a[k + 1])
                k += 2
            elif o == "values" or (isinstance(a[k], list)):
                opts["values"] = [float(v) for v in a[k]]
                k += 1
            elif o in ("prependzero",):
                opts["prepend"] = True
                k += 1
            elif isinstance(a[k], (list, tuple)):
                k += 1
            else:
                return self.bad(c, f"timeSeries {kind} option {a[k]} not supported "
                                   "(Path: -dt -values/-filePath -factor -startTime)")
        s["factor"] = opts.get("factor", 1.0)
        if kind == "Path":
            if "dt" not in opts or "values" not in opts:
                return self.bad(c, "Path series: -dt and -values (or -filePath) needed (-time not supported)")
            vals = opts["values"]
            if opts.get("prepend"):
                vals = [0.0] + vals
            s.update(dt=opts["dt"], values=vals, start_time=opts.get("starttime", 0.0))
        elif kind in ("Trig", "Sine"):
            s["shift"] = opts.get("shift", 0.0)
        elif kind not in ("Constant", "Linear"):
            return self.bad(c, f"timeSeries {kind} not supported (Constant, Linear, Path, Trig)")
        self.series[tag] = s

    def c_pattern(self, c):
        kind = str(c.args[0])
        if kind == "Plain":
            tag = int(c.args[1])
            ts = c.args[2]
            if isinstance(ts, str) and ts not in ("Linear", "Constant"):
                self.cur_pat = None
                return self.bad(c, f"pattern Plain with series {ts} not supported")
            if isinstance(ts, str):  # Tcl: pattern Plain 1 Linear {...}
                stag = 900000 + tag
                self.series[stag] = {"tag": stag, "type": ts, "factor": 1.0}
                ts = stag
            self.cur_pat = {"tag": tag, "series": int(ts), "loads": []}
            self.patterns.append(self.cur_pat)
        elif kind == "UniformExcitation":
            tag, d = int(c.args[1]), int(c.args[2])
            a = [_s(x) if isinstance(x, str) else x for x in c.args[3:]]
            if "accel" not in a:
                return self.bad(c, "UniformExcitation needs -accel tsTag (-disp/-vel not supported)")
            ts = int(c.args[3 + a.index("accel") + 1])
            fac = float(c.args[3 + a.index("fact") + 1]) if "fact" in a else 1.0
            self.excite.append({"tag": tag, "direction": d, "series": ts, "factor": fac})
            self.cur_pat = None
        else:
            self.cur_pat = None
            self.bad(c, f"pattern {kind} not supported (Plain, UniformExcitation)")

    def c_end_pattern(self, c):
        self.cur_pat = None

    def c_load(self, c):
        if self.cur_pat is None:
            return self.bad(c, "load outside a Plain pattern")
        if int(c.args[0]) not in self.nodes:
            return self.bad(c, f"node {c.args[0]} is not defined")
        self.cur_pat["loads"].append([int(c.args[0])] + [float(v) for v in c.args[1:4]])

    def c_integrator(self, c):
        kind = str(c.args[0])
        if kind == "LoadControl":
            self.static_incr = float(c.args[1])
        else:
            self.static_incr = None
            self.analysis["integrator"] = [kind] + [x for x in c.args[1:]]
        self.ign(c, _IGNORED["integrator"])

    def c_analyze(self, c):
        n = int(c.args[0])
        if len(c.args) > 1:
            self.analysis.setdefault("transient", []).append({"steps": n, "dt": float(c.args[1])})
        elif self.static_incr is not None:
            self.time += n * self.static_incr
            self.notes.append(Issue(c.line, "analyze", f"static analysis ({n} x {self.static_incr}) "
                                    "not run: loads are applied in the dynamic run from t = 0, "
                                    "the frame starts at rest and undeformed", c.file))
        self.ign(c, _IGNORED["analyze"])

    def c_loadConst(self, c):
        # the patterns defined so far stay at their current value: constant series
        for p in self.patterns:
            s = self.series.get(p["series"])
            if s is None:
                continue
            val = _series_value(s, self.time)
            ns = 800000 + p["tag"]
            self.series[ns] = {"tag": ns, "type": "Constant", "factor": val}
            p["series"] = ns
        a = [_s(x) if isinstance(x, str) else x for x in c.args]
        if "time" in a:
            self.time = float(c.args[a.index("time") + 1])
        self.notes.append(Issue(c.line, "loadConst", "the patterns so far are held constant "
                                f"(their value at t = {self.time:g})", c.file))

    def c_recorder(self, c):
        kind = str(c.args[0])
        a = list(c.args[1:])
        low = [_s(x) if isinstance(x, str) else None for x in a]

        def after(flag):
            if flag not in low:
                return []
            k = low.index(flag) + 1
            out = []
            while k < len(a) and not isinstance(a[k], str):
                out.append(int(a[k]))
                k += 1
            return out
        stem = "rec"
        for f in ("file", "xml", "binary"):
            if f in low:
                stem = Path(str(a[low.index(f) + 1])).stem
        if kind == "Node":
            nodes, dofs = after("node"), after("dof")
            resp = next((x for x in reversed(low) if x in ("disp", "vel", "accel", "reaction")), None)
            if not nodes or not dofs or resp is None:
                return self.bad(c, "recorder Node: -node ... -dof ... disp|vel|accel|reaction")
            kk = {"disp": "node_disp", "vel": "node_vel", "accel": "node_accel", "reaction": "reaction"}[resp]
            for n in nodes:
                for d in dofs:
                    self.recorders.append({"channel": f"{stem}_n{n}_d{d}", "kind": kk, "node": n, "dof": d})
            if "timeseries" in low:
                self.notes.append(Issue(c.line, "recorder", "-timeSeries (absolute response) "
                                        "ignored: relative response recorded", c.file))
        elif kind == "Element":
            eles = after("ele")
            if not eles:
                return self.bad(c, "recorder Element: -ele tags needed (-eleRange not supported)")
            tail = [x for x in low[low.index("ele") + 1 + len(eles):] if x is not None]
            tail = [x for x in tail if x not in ("time", "file", "dt", "precision")]
            if tail[:1] in (["force"], ["globalforce"]):
                comps, kk = range(1, 7), "element_force"
            elif tail[:1] in (["deformation"], ["basicdeformation"]):
                comps, kk = range(1, 2), "element_deformation"
            elif tail[:1] in (["basicforce"], ["basicforces"]):
                comps, kk = range(1, 2), "element_basic_force"
            elif tail[:1] == ["section"]:
                k = low.index("section")
                sec = int(a[k + 1])
                what = _s(a[k + 2])
                comps = range(1, 3)
                kk = {"force": "section_force", "deformation": "section_deformation"}.get(what)
                if kk is None:
                    return self.bad(c, f"recorder Element section {what} not supported")
                for e in eles:
                    for cc in comps:
                        self.recorders.append({"channel": f"{stem}_e{e}_s{sec}_{cc}", "kind": kk,
                                               "element": e, "section": sec, "component": cc})
                return
            else:
                return self.bad(c, f"recorder Element response {tail[:1]} not supported")
            for e in eles:
                for cc in comps:
                    self.recorders.append({"channel": f"{stem}_e{e}_{cc}", "kind": kk,
                                           "element": e, "component": cc})
        else:
            self.bad(c, f"recorder {kind} not supported (Node, Element)")

    def c_setNodeAccel(self, c):
        self.set_accel = True
        self.ign(c, "the FE model starts from equilibrium (a0 = M^-1 F0)")

    def c_constraints(self, c):
        if str(c.args[0]) != "Transformation" and self.equal:
            self.notes.append(Issue(c.line, "constraints", f"{c.args[0]} in the script: the FE model "
                                    "eliminates constraints by transformation (OpenSees with Plain "
                                    "differs by ~9e-6)", c.file))
        self.ign(c, _IGNORED["constraints"])

    # -- result --------------------------------------------------------------------------
    def result(self, n_cmds):
        if not self.ndm_ok and self.nodes:
            self.unsupported.insert(0, Issue(0, "model", "no 'model basic -ndm 2 -ndf 3' command"))
        fe = {"nodes": [[t, *xy] for t, xy in self.nodes.items()]}
        if self.fix:
            fe["fix"] = [[t, *v] for t, v in self.fix.items()]
        if self.mass:
            fe["mass"] = [[t, *v] for t, v in self.mass.items()]
        if self.equal:
            fe["equal_dof"] = self.equal
        used_mats = set()
        for e in self.elems:
            used_mats.update(e.get("materials", []))
            if "material" in e:
                used_mats.add(e["material"])
        for s in self.secs.values():
            for p in s["patches"] + s["layers"]:
                used_mats.add(p["material"])
            for f in s["fibers"]:
                used_mats.add(f[3])
        for m in sorted(used_mats):
            if m not in self.mats:
                self.unsupported.append(Issue(0, "uniaxialMaterial", f"material {m} is used but "
                                              "not defined (or not supported)"))
        fe["materials"] = [self.mats[t] for t in sorted(self.mats)]
        if self.secs:
            fe["sections"] = []
            for s in self.secs.values():
                s2 = {k: v for k, v in s.items() if v or k in ("tag", "type")}
                fe["sections"].append(s2)
        fe["elements"] = self.elems
        if self.rayleigh:
            fe["damping"] = self.rayleigh
        used_ts = {p["series"] for p in self.patterns} | {x["series"] for x in self.excite}
        fe["time_series"] = [s for t, s in sorted(self.series.items()) if t in used_ts]
        for t in used_ts:
            if t not in self.series:
                self.unsupported.append(Issue(0, "timeSeries", f"series {t} is used but not defined"))
        if self.excite:
            fe["excitation"] = self.excite
        if self.patterns:
            fe["patterns"] = [p for p in self.patterns if p["loads"]]
        if self.recorders:
            fe["recorders"] = self.recorders
        integ = self.analysis.get("integrator") or [""]
        if str(integ[0]) == "KRAlphaExplicit" and not self.set_accel:
            fe["solver"] = {"start": "zero_accel", "weighting": "displacement"}
            self.notes.append(Issue(0, "integrator", "KRAlphaExplicit without setNodeAccel starts "
                                    "from zero acceleration: fe.solver.start = \"zero_accel\" "
                                    "reproduces it (\"equilibrium\" is the physical start)"))
        return ImportResult(fe, self.unsupported, self.ignored, self.notes, self.analysis, n_cmds)


def _series_value(s, t):
    f = s.get("factor", 1.0)
    if s["type"] == "Constant":
        return f
    if s["type"] == "Linear":
        return f * t
    if s["type"] == "Path":
        x = (t - s.get("start_time", 0.0)) / s["dt"]
        k = int(math.floor(x))
        v = s["values"]
        if x < 0 or k + 1 >= len(v):
            return 0.0
        return f * (v[k] + (v[k + 1] - v[k]) * (x - k))
    return 0.0


def _read_values(fname, c):
    p = Path(str(fname))
    if not p.is_absolute() and c.file:
        p = Path(c.file).parent / p
    try:
        return [float(x) for x in p.read_text().split()]
    except (OSError, ValueError) as e:
        raise ImportFailed(f"{c.where()}: timeSeries -filePath {fname}: {e}") from None


def translate(cmds):
    t = _Translator()
    t.run(cmds)
    return t.result(len(cmds))


def import_file(path):
    """Record (openseespy .py or Tcl .tcl) and translate."""
    p = Path(path)
    if not p.exists():
        raise ImportFailed(f"{path}: no such file")
    if p.suffix == ".py":
        cmds = record_python(p)
    elif p.suffix == ".tcl":
        cmds = record_tcl(p)
    else:
        raise ImportFailed(f"{path}: expected a .py (openseespy) or .tcl script")
    return translate(cmds)


# ---------------------------------------------------------------------------------------
# TOML
# ---------------------------------------------------------------------------------------

def _val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if ("." in r or "e" in r or "n" in r) else r + ".0"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(res: ImportResult, source=""):
    """The [fe] section as TOML text (SI units; tags as in the script)."""
    fe = res.fe
    out = ["# FE model imported by `rths import-opensees`" + (f" from {source}" if source else ""),
           "# units: SI (m, N, kg, s); tags and OpenSees parameter order kept (docs/fe.md)"]
    for n in res.notes:
        out.append(f"# note: {n}")
    out.append("[fe]")
    if "solver" in fe:
        out.append("solver = " + _val(fe["solver"]))
    for key in ("nodes", "fix", "mass", "equal_dof"):
        if key in fe:
            out.append(f"{key} = [")
            out += [f"  {_val(r)}," for r in fe[key]]
            out.append("]")
    if "damping" in fe:
        out.append("damping = " + _val(fe["damping"]))
    for key in ("materials", "sections", "elements", "time_series", "excitation", "patterns",
                "recorders"):
        for item in fe.get(key, []):
            out.append(f"[[fe.{key}]]")
            for k, v in item.items():
                if isinstance(v, list) and len(v) > 8 and all(isinstance(x, (int, float)) for x in v):
                    out.append(f"{k} = [")
                    for i in range(0, len(v), 8):
                        out.append("  " + ", ".join(_val(x) for x in v[i:i + 8]) + ",")
                    out.append("]")
                elif isinstance(v, list) and v and all(isinstance(x, (list, dict)) for x in v):
                    out.append(f"{k} = [")
                    out += [f"  {_val(x)}," for x in v]
                    out.append("]")
                else:
                    out.append(f"{k} = {_val(v)}")
    return "\n".join(out) + "\n"
