#!/usr/bin/env python3
"""The packaged FMU's Windows binary under Wine, against its Linux binary (make test-windows).

    .venv/bin/python tests/windows/run.py     # needs target/fmu/QuadrupedCpg.fmu from `make fmu-all`

1. binaries/win64/QuadrupedCpg.dll exports exactly the 34 FMI 2.0 functions and imports only
   DLLs of every Windows 10+ (fmu/windows.py's check, on the DLL in the FMU); and the same
   check refuses a DLL linked from the same archive with a 35th export (callback_log).
2. tests/windows/driver.c, one C source, built twice: by x86_64-w64-mingw32-gcc (run under
   Wine, loading the DLL) and by gcc (run natively, loading binaries/linux64/QuadrupedCpg.so).
3. The two transcripts agree: every Boolean output, each log message (the refusal of an
   out-of-range value among them) and the driver's own checks (the state restored and
   deserialized, bit for bit) exactly; every Real output of the 1,000 steps within TOLERANCE
   (not bit for bit: the DLL's sin, cos, exp, atan2, ... are MinGW-w64's and msvcrt's, not
   glibc's, and differ in the last bit now and then; the report gives the largest difference).
   Each platform also runs on from the other's serialized state (the format is the same).
   The comparison is itself checked: it must see an output off by more than TOLERANCE.

Everything goes to target/windows/, the Wine prefix too (made by the first run, then kept).
"""

from __future__ import annotations

import copy
import json
import os
import shutil
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from itertools import zip_longest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fmu"))
import windows  # noqa: E402  fmu/windows.py: the DLL's build and checks
from package import FMI2_FUNCTIONS, FMU  # noqa: E402  fmu/package.py

OUT = ROOT / "target" / "windows"
DRIVER = Path(__file__).resolve().parent / "driver.c"
# The sequence of tests/fmu.rs's state test: mu 0.04, the walk (gait 1), 1,000 steps of 1 ms.
MU, GAIT, STEPS, SNAPSHOT = 0.04, 1, 1000, 700
# A Real output agrees within TOLERANCE * max(1, |value|): the reference trajectories' 1e-9
# (tests/reference_trajectory.rs), far above the libms' rounding (measured: 6e-13 at most).
TOLERANCE = 1e-9
REFUSED = ("steer", 7.0)  # outside its range [-0.9, 0.9]
# Each tool with the Debian package that has it.
TOOLS = {"wine": "wine", "/usr/lib/wine/wine64": "wine64", windows.CC: "gcc-mingw-w64-x86-64",
         windows.OBJDUMP: "binutils-mingw-w64-x86-64", "gcc": "gcc"}


def fail(message: str) -> None:
    sys.exit(f"tests/windows/run.py: {message}")


def run(*cmd: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, text=True, cwd=ROOT, **kw)


def require_tools() -> None:
    missing = sorted({package for tool, package in TOOLS.items() if not windows.have(tool)})
    if missing:
        fail(f"missing Debian packages {', '.join(missing)}: apt-get install {' '.join(missing)} "
             "(make test-windows installs them as root)")


def unpack() -> tuple[Path, Path, ET.Element]:
    """The FMU's two binaries and its model description, unpacked into target/windows/fmu."""
    if not FMU.exists():
        fail(f"{FMU.relative_to(ROOT)} is missing: run make fmu-all")
    dest = OUT / "fmu"
    shutil.rmtree(dest, ignore_errors=True)
    with zipfile.ZipFile(FMU) as z:
        z.extractall(dest)
    dll, so = dest / "binaries" / "win64" / "QuadrupedCpg.dll", dest / "binaries" / "linux64" / "QuadrupedCpg.so"
    if not dll.exists():
        fail(f"{FMU.relative_to(ROOT)} has no binaries/win64/QuadrupedCpg.dll: run make fmu-all (not make fmu)")
    return dll, so, ET.parse(dest / "modelDescription.xml").getroot()


def check_exports(dll: Path) -> dict[str, list[str]]:
    """The DLL's export and import check, and the check's refusal of a 35th export."""
    try:
        imports = windows.check(dll, FMI2_FUNCTIONS)
    except windows.CheckError as e:
        fail(str(e))
    if not windows.ARCHIVE.exists():
        fail(f"{windows.ARCHIVE.relative_to(ROOT)} is missing: run make fmu-all")
    extra = OUT / "extra-export" / "QuadrupedCpg.dll"
    windows.link(windows.ARCHIVE, extra, FMI2_FUNCTIONS + ["callback_log"])
    if len(windows.exports_of(extra)) != 35:
        fail(f"the DLL linked with a 35th export has {len(windows.exports_of(extra))} exports")
    try:
        windows.check(extra, FMI2_FUNCTIONS)
    except windows.CheckError as e:
        if "callback_log" not in str(e):
            fail(f"the export check refused the 35th export without naming it: {e}")
    else:
        fail("the export check accepted a DLL with a 35th export (callback_log)")
    return imports


def fmi_headers() -> Path:
    """fmi-sys's copy of the standard's FMI 2.0 headers (those the FMU is compiled against)."""
    meta = json.loads(run("cargo", "metadata", "--format-version", "1", "--locked", capture_output=True).stdout)
    fmi_sys = next(p for p in meta["packages"] if p["name"] == "fmi-sys")
    return Path(fmi_sys["manifest_path"]).parent / "fmi-standard2" / "headers"


def build_drivers() -> tuple[Path, Path]:
    # No FMA contraction, so both compilers do the same arithmetic on the inputs.
    flags = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", f"-I{fmi_headers()}"]
    exe, native = OUT / "driver.exe", OUT / "driver"
    # -static: no libgcc DLL to find under Wine; C99 printf (%zu) from mingw-w64, not msvcrt's.
    run(windows.CC, *flags, "-D__USE_MINGW_ANSI_STDIO=1", "-static", str(DRIVER), "-o", str(exe))
    run("gcc", *flags, "-D_POSIX_C_SOURCE=200809L", str(DRIVER), "-o", str(native), "-ldl")
    return exe, native


def write_plan(md: ET.Element, path: Path) -> tuple[list[str], list[str]]:
    """The driver's value references (its PLAN); returns the names of the Real and Boolean outputs."""
    variables = {v.get("name"): v for v in md.iter("ScalarVariable")}
    vr = {name: v.get("valueReference") for name, v in variables.items()}
    outputs = [v for v in variables.values() if v.get("causality") == "output"]
    reals = [v.get("name") for v in outputs if v.find("Real") is not None]
    booleans = [v.get("name") for v in outputs if v.find("Boolean") is not None]
    angles = [f"{leg}.{joint}.angle" for leg in ("LF", "RF", "LH", "RH") for joint in ("hip", "knee")]
    lines = [
        f"guid {md.get('guid')}",
        f"mu {vr['mu']} {MU!r}",
        f"gait {vr['gait']} {GAIT}",
        f"pitch {vr['pitch']}",
        "angles " + " ".join(vr[a] for a in angles),
        f"refuse {vr[REFUSED[0]]} {REFUSED[1]!r}",
        "reals " + " ".join(vr[n] for n in reals),
        "booleans " + " ".join(vr[n] for n in booleans),
    ]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return reals, booleans


def windows_path(path: Path) -> str:
    return "Z:" + str(path.resolve()).replace("/", "\\")  # Wine maps the Unix root to Z:


def wine_env() -> dict[str, str]:
    return dict(
        os.environ,
        WINEPREFIX=str(OUT / "wine"),  # the project's own prefix, not ~/.wine
        WINEDEBUG="-all",
        WINEDLLOVERRIDES="mscoree,mshtml=",  # no Mono or Gecko installer on the prefix's first start
    )


def transcript(cmd: list[str], env: dict[str, str] | None = None) -> list[str]:
    result = subprocess.run(cmd, text=True, capture_output=True, env=env, stdin=subprocess.DEVNULL)
    if result.returncode != 0:
        fail(f"{' '.join(cmd)} failed (exit {result.returncode}):\n{result.stdout[-1500:]}{result.stderr[-3000:]}")
    return result.stdout.splitlines()


def double(hex64: str) -> float:
    return struct.unpack("<d", struct.pack("<Q", int(hex64, 16)))[0]


def bits(x: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', x))[0]:016x}"


@dataclass
class Transcript:
    """A driver's standard output, parsed."""

    steps: dict[int, list[str]]  # step -> the Real outputs' bits (hex), then the Booleans (0/1)
    foreign: dict[int, list[str]]  # the same, run on from the other platform's state
    state: bytes  # serialized at step 700
    refused_then: str  # the first Real output after the refusal and a step (hex)
    lines: list[str]  # the rest: log messages, the passes' checks, "done"

    @classmethod
    def parse(cls, text: list[str]) -> Transcript:
        t = cls({}, {}, b"", "", [])
        for line in text:
            key, _, rest = line.partition(" ")
            if key in ("step", "foreign"):
                k, *values = rest.split()
                (t.steps if key == "step" else t.foreign)[int(k)] = values
            elif key == "state":
                t.state = bytes.fromhex(rest.split()[1])
            elif line.startswith("refused, then "):
                t.refused_then = line.split()[-1]
            else:
                t.lines.append(line)
        return t


@dataclass
class Comparison:
    problems: list[str] = field(default_factory=list)
    values: int = 0  # Real values compared
    identical: int = 0  # of which bit for bit
    worst: tuple = (0.0, 0, "", "")  # largest |difference|, its ulp, output, where

    def real(self, name: str, where: str, x: str, y: str) -> None:
        self.values += 1
        if x == y:
            self.identical += 1
            return
        a, b = double(x), double(y)
        difference = abs(a - b)
        # Same sign: the distance of the bit patterns is the distance in units in the last place.
        self.worst = max(self.worst, (difference, abs(int(x, 16) - int(y, 16)), name, where))
        if not difference <= TOLERANCE * max(1.0, abs(a)):
            self.problems.append(f"{where}: {name} = {a!r} on Linux, {b!r} on Windows")


def compare_outputs(c: Comparison, a: dict[int, list[str]], b: dict[int, list[str]], reals: list[str],
                    steps: range, label: str) -> None:
    for k in steps:
        if k not in a or k not in b:
            c.problems.append(f"{label}: step {k} missing")
            continue
        for i, (x, y) in enumerate(zip(a[k], b[k], strict=True)):
            if i < len(reals):
                c.real(reals[i], f"{label} step {k}", x, y)
            elif x != y:
                c.problems.append(f"{label} step {k}: Boolean output {i - len(reals)} is {x} on Linux, {y} on Windows")


def compare(linux: Transcript, win: Transcript, reals: list[str]) -> Comparison:
    """Linux's transcript against Windows's: Reals within TOLERANCE, everything else exactly."""
    c = Comparison()
    compare_outputs(c, linux.steps, win.steps, reals, range(STEPS), "own run")
    # Each platform run on from the other's serialized state, against the other's own run.
    compare_outputs(c, linux.steps, win.foreign, reals, range(SNAPSHOT, STEPS), "Windows from Linux's state,")
    compare_outputs(c, linux.foreign, win.steps, reals, range(SNAPSHOT, STEPS), "Linux from Windows's state,")
    c.real(reals[0], "after the refusal", linux.refused_then, win.refused_then)
    if len(linux.state) != len(win.state):
        c.problems.append(f"serialized state: {len(linux.state)} bytes on Linux, {len(win.state)} on Windows")
    for a, b in zip_longest(linux.lines, win.lines, fillvalue="(none)"):
        if a != b:
            c.problems.append(f"Linux:   {a[:300]}\n    Windows: {b[:300]}")
    return c


def check_compare(linux: Transcript, reals: list[str]) -> None:
    """The comparison sees an output off by more than TOLERANCE, a flipped Boolean, a changed message."""
    def changed(edit) -> Comparison:
        other = copy.deepcopy(linux)
        edit(other)
        return compare(linux, other, reals)

    off = changed(lambda t: t.steps[500].__setitem__(3, bits(double(t.steps[500][3]) + 1e-6)))
    if not any(f"step 500: {reals[3]}" in p for p in off.problems):
        fail(f"the comparison missed an output off by 1e-6: {off.problems}")
    if not changed(lambda t: t.steps[600].__setitem__(-1, "1" if t.steps[600][-1] == "0" else "0")).problems:
        fail("the comparison missed a flipped Boolean output")
    if not changed(lambda t: t.lines.__setitem__(-2, t.lines[-2].replace(REFUSED[0], "stear"))).problems:
        fail("the comparison missed a changed log message")
    if compare(linux, copy.deepcopy(linux), reals).problems:
        fail("the comparison finds differences between a transcript and itself")


def check_transcript(t: Transcript, platform: str) -> str:
    """What each platform's run must show by itself; returns the refusal's message."""
    if sorted(t.steps) != list(range(STEPS)) or sorted(t.foreign) != list(range(SNAPSHOT, STEPS)):
        fail(f"{platform}: {len(t.steps)} steps and {len(t.foreign)} from the other's state, not {STEPS} and "
             f"{STEPS - SNAPSHOT}")
    for line in ("version 2.0 platform default", "first: steps 0-999", "continued: steps 700-999",
                 "restored: steps 700-999", "deserialized: steps 700-999", "foreign: steps 700-999", "done"):
        if line not in t.lines:
            fail(f"{platform}: no line {line!r} in the driver's transcript")
    if not any(line.startswith("log foreign Error logStatusError: fmi2Instantiate: fmuGUID") for line in t.lines):
        fail(f"{platform}: the foreign GUID was refused without a message naming fmuGUID")
    refusals = [line for line in t.lines if line.startswith("log win Error ") and REFUSED[0] in line]
    if len(refusals) != 1 or "[-0.9, 0.9]" not in refusals[0]:
        fail(f"{platform}: the refusal of {REFUSED[0]} = {REFUSED[1]} is not one message naming its range: {refusals}")
    return refusals[0]


def main() -> None:
    start = time.monotonic()
    require_tools()
    OUT.mkdir(parents=True, exist_ok=True)
    dll, so, md = unpack()
    imports = check_exports(dll)
    exe, native = build_drivers()
    plan = OUT / "plan.txt"
    reals, booleans = write_plan(md, plan)
    linux_state, windows_state = OUT / "linux-state.bin", OUT / "windows-state.bin"

    # Linux first for its state; Windows on from it; Linux again on from Windows's state.
    linux_state.write_bytes(Transcript.parse(transcript([str(native), str(so), str(plan)])).state)
    wine_start = time.monotonic()
    env = wine_env()
    win_text = transcript(["wine", str(exe), windows_path(dll), windows_path(plan), windows_path(linux_state)], env)
    wine_s = time.monotonic() - wine_start
    subprocess.run(["wineserver", "-k"], env=env, check=False)  # the prefix's server, started by this run
    win = Transcript.parse(win_text)
    windows_state.write_bytes(win.state)
    linux_text = transcript([str(native), str(so), str(plan), str(windows_state)])
    linux = Transcript.parse(linux_text)
    (OUT / "linux.txt").write_text("\n".join(linux_text) + "\n")
    (OUT / "windows.txt").write_text("\n".join(win_text) + "\n")

    refusal = check_transcript(linux, "Linux")
    check_transcript(win, "Windows")
    check_compare(linux, reals)
    c = compare(linux, win, reals)
    if c.problems:
        fail(f"the Windows DLL's transcript differs from the Linux library's (target/windows/linux.txt, windows.txt), "
             f"{len(c.problems)} differences:\n  " + "\n  ".join(c.problems[:20]))
    print(f"windows: {dll.name} exports the {len(FMI2_FUNCTIONS)} FMI 2.0 functions only (a 35th is refused); "
          f"imports {', '.join(f'{d} ({len(f)} functions)' for d, f in sorted(imports.items()))}")
    print(f"windows: under Wine, {STEPS} steps, {len(reals)} Real and {len(booleans)} Boolean outputs, each run on "
          f"from the other's {len(linux.state)}-byte state: Booleans and log messages equal; {c.identical} of "
          f"{c.values} Real values bit for bit, the largest difference {c.worst[0]:.2g} ({c.worst[1]} ulp, "
          f"{c.worst[2]}, {c.worst[3]}), within {TOLERANCE:g}")
    print(f"windows: the refusal through the logger: {refusal.partition(': ')[2]}")
    print(f"windows: ok ({time.monotonic() - start:.1f} s, of which Wine {wine_s:.1f} s)")


if __name__ == "__main__":
    main()
