#!/usr/bin/env python3
"""Builds target/fmu/QuadrupedCpg.fmu (FMI 2.0 co-simulation), deterministically.

    python fmu/package.py            # what `make fmu` runs: binaries/linux64
    python fmu/package.py --win64    # what `make fmu-all` runs: binaries/linux64 and binaries/win64

0. Checks that modelDescription.xml is the one generated from the variable
   table (a unit test of src/fmi2/model_description.rs), and that
   docs/variables.md is the page fmu/reference.py renders from it.
1. `cargo rustc --release --lib --crate-type staticlib`, then links
   binaries/linux64/QuadrupedCpg.so from that archive with
   src/fmi2/exports.map as the only version script (see its comment for why
   the cdylib that cargo links is not used), RPATH $ORIGIN.
2. Checks the binary: it exports exactly the FMI 2.0 common and co-simulation
   functions, and needs nothing beyond libc, libm, libgcc_s and the loader.
   With --win64, also binaries/win64/QuadrupedCpg.dll, built and checked by
   fmu/windows.py (the same exports; only DLLs of every Windows 10+).
3. Writes documentation/index.html (variable tables from modelDescription.xml
   by fmu/reference.py, the same as docs/variables.md;
   conventions, an fmpy example) and documentation/licenses/.
4. Zips modelDescription.xml (the committed one, as it is), binaries/ and
   documentation/ with sorted entries and fixed timestamps, so the same sources
   give the same bytes.
"""

from __future__ import annotations

import argparse
import html
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import reference  # fmu/reference.py, beside this script: the variable tables (also docs/variables.md)
import windows  # fmu/windows.py: binaries/win64

ROOT = Path(__file__).resolve().parent.parent
MODEL_IDENTIFIER = "QuadrupedCpg"
OUT_DIR = ROOT / "target" / "fmu"
FMU = OUT_DIR / f"{MODEL_IDENTIFIER}.fmu"
STAGE = OUT_DIR / "stage"

# FMI 2.0 standard, fmi2Functions.h: the common and co-simulation functions.
FMI2_FUNCTIONS = sorted(
    """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
    fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
    fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
    fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
    fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
    fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
    fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus""".split()
)
ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2"}
# What rustc links a std staticlib against (`--print native-static-libs`); --as-needed drops the unused.
NATIVE_LIBS = ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"]
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def run(*cmd: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, cwd=ROOT, text=True, **kw)


def fail(message: str) -> None:
    sys.exit(f"fmu/package.py: {message}")


def build_binary(dest: Path) -> None:
    run("cargo", "rustc", "--quiet", "--release", "--lib", "--crate-type", "staticlib")
    archive = ROOT / "target" / "release" / "libquadruped_cpg.a"
    dest.parent.mkdir(parents=True, exist_ok=True)
    # -u pulls each FMI function (and what it needs) out of the archive.
    undefined = [f"-Wl,-u,{name}" for name in FMI2_FUNCTIONS]
    run(
        os.environ.get("CC", "cc"), "-shared", "-o", str(dest), *undefined, str(archive),
        f"-Wl,--version-script={ROOT / 'src' / 'fmi2' / 'exports.map'}",
        "-Wl,--gc-sections", "-Wl,-O1", "-Wl,-z,relro,-z,now", "-Wl,-z,noexecstack", "-Wl,--strip-debug",
        "-Wl,-rpath,$ORIGIN", "-Wl,--disable-new-dtags", "-Wl,--as-needed", *NATIVE_LIBS,
    )


def check_binary(so: Path) -> None:
    nm = run("nm", "-D", "--defined-only", str(so), capture_output=True).stdout
    exported = sorted(line.split()[-1] for line in nm.splitlines() if line.strip())
    if exported != FMI2_FUNCTIONS:
        missing = sorted(set(FMI2_FUNCTIONS) - set(exported))
        stray = sorted(set(exported) - set(FMI2_FUNCTIONS))
        fail(f"{so.name} exports the wrong symbols: missing {missing}, stray {stray}")
    dynamic = run("readelf", "-d", str(so), capture_output=True).stdout
    needed = {line.split("[")[1].rstrip("]") for line in dynamic.splitlines() if "(NEEDED)" in line}
    if not needed <= ALLOWED_NEEDED:
        fail(f"{so.name} needs {sorted(needed - ALLOWED_NEEDED)} beyond {sorted(ALLOWED_NEEDED)}")
    if "$ORIGIN" not in dynamic:
        fail(f"{so.name} has no RPATH $ORIGIN")


# The Rust target of each platform folder.
RUST_TARGETS = {"linux64": "x86_64-unknown-linux-gnu", "win64": windows.TARGET}


def third_party(platforms: list[str]) -> str:
    rows = set()
    for platform in platforms:
        tree = run(
            "cargo", "tree", "--quiet", "-e", "normal", "--prefix", "none", "-f", "{p}|{l}",
            "--target", RUST_TARGETS[platform], capture_output=True,
        ).stdout
        for line in tree.splitlines():
            package, _, licence = line.replace(" (*)", "").partition("|")
            if licence and "proc-macro" not in package and not package.startswith("quadruped-cpg "):
                rows.add(f"{package} | {licence}")
    binaries = " and ".join(f"binaries/{p}/" for p in platforms)
    lines = [
        f"Rust crates linked into the binaries in {binaries} (name version | license),",
        "besides the Rust standard library (MIT OR Apache-2.0). Their texts: LICENSE-MIT,",
        "LICENSE-APACHE here, and each crate's own repository. The FMI 2.0 headers",
        "(BSD-2-Clause, Modelica Association) are used at compile time only.",
    ]
    if "win64" in platforms:
        lines += [
            "binaries/win64/QuadrupedCpg.dll also holds, linked statically, parts of the GCC runtime",
            "(libgcc, libgcc_eh: GPL-3.0 with the GCC Runtime Library Exception) and the MinGW-w64",
            "runtime's DLL start-up code (ZPL-2.1 and public domain).",
        ]
    return "\n".join(lines + [""] + sorted(rows)) + "\n"


PLATFORM_NAMES = {"linux64": "Linux x86-64", "win64": "Windows x86-64, 10 and later"}
WIN64_TESTED = (
    " The <code>win64</code> binary is tested under Wine with a C importer, against the <code>linux64</code> one;"
    " it needs only DLLs of every Windows 10 and later (kernel32, ntdll, msvcrt, the API set of WaitOnAddress)."
)


def platform_text(platforms: list[str]) -> str:
    return ("platforms " if len(platforms) > 1 else "platform ") + ", ".join(
        f"<code>{p}</code> ({PLATFORM_NAMES[p]})" for p in platforms
    )


def documentation(md: ET.Element, platforms: list[str]) -> str:
    guid = md.get("guid")
    version = md.get("version")
    win64_tested = WIN64_TESTED if "win64" in platforms else ""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>QuadrupedCpg {html.escape(version)}: FMI 2.0 co-simulation FMU</title>
<style>
body {{ font-family: sans-serif; max-width: 75em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; font-size: 90%; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.4em; vertical-align: top; }}
th {{ background: #eee; }}
code, pre {{ background: #f5f5f5; }}
pre {{ padding: 0.6em; }}
</style>
</head>
<body>
<h1>QuadrupedCpg {html.escape(version)}</h1>
<p>{html.escape(md.get("description", ""))}.</p>
<p>FMI 2.0 co-simulation, <code>modelIdentifier="QuadrupedCpg"</code>, GUID <code>{html.escape(guid)}</code>,
{platform_text(platforms)}. Tested with fmpy, libcosimpy (libcosim, Open Simulation Platform) and the Rust
<code>fmi</code> crate; checked by <code>fmpy validate</code> and <code>fmutool -check</code>.{win64_tested}</p>

<h2>Usage with fmpy</h2>
<pre>fmpy info QuadrupedCpg.fmu
fmpy simulate QuadrupedCpg.fmu --stop-time 5 --output-interval 0.001 --output-file out.csv</pre>
<pre>from fmpy import simulate_fmu
import numpy as np

# Open loop: every input has a start value (a walk of period 1 s, duty factor 0.75).
result = simulate_fmu("QuadrupedCpg.fmu", stop_time=5.0, output_interval=1e-3,
                      start_values={{"mu": 0.0225, "gait": 2}},      # 0.15 rad hip amplitude, trot
                      output=["LF.hip.command", "LF.knee.command", "LF.stance"])
t, hip = result["time"], result["LF.hip.command"]
print("hip command range:", hip.min(), hip.max())

# Closed loop: set the measured pitch, joint angles and velocities before each step,
# read the commands (or torques) after it, with fmpy.fmi2.FMU2Slave.</pre>

<h2>Conventions</h2>
<ul>
<li>SI units, angles in radians. World frame x forward, y left, z up.</li>
<li>Legs <code>LF RF LH RH</code>, joints <code>hip</code> (pitch) and <code>knee</code>; names are
<code>&lt;leg&gt;.&lt;joint&gt;.&lt;quantity&gt;</code> (structured naming).</li>
<li><code>hip</code>: thigh angle from the trunk's downward normal, positive when the foot moves forward.
<code>knee</code>: flexion from a straight leg. The initial posture is hip = &pi;/6, knee = &pi;/3.</li>
<li><code>pitch</code>: body pitch, nose up positive. With <code>biasCompensation</code> on, hip command =
medium + x &minus; pitch.</li>
<li>Oscillator z &gt; 0 is stance, z &lt; 0 swing; the period is &pi;/&omega;<sub>swing</sub> + &pi;/&omega;<sub>stance</sub>.</li>
<li>Gaits (lag of each leg behind LF as a fraction of the period, legs LF RF LH RH): walk (1) 0 0.5 0.75 0.25,
trot (2) 0 0.5 0.5 0, pace (3) 0 0.5 0 0.5, bound (4) 0 0 0.5 0.5. A change of <code>gait</code> is a smooth
transition over <code>gaitTransitionTime</code>.</li>
<li><code>gaitNumber</code> (Integer input, 0&ndash;4, start 0): libcosim (Open Simulation Platform) and Vico/ecos
ignore Enumeration variables, so <code>gait</code> cannot be set there. Set <code>gaitNumber</code> instead: 0 follows
<code>gait</code>; 1 walk, 2 trot, 3 pace, 4 bound take precedence over <code>gait</code> while nonzero (the gait in
effect is <code>gaitNumber</code> if nonzero, else <code>gait</code>). A change of the gait in effect is a smooth
transition, as for <code>gait</code>.</li>
<li>Contact feedback (an addition beyond the paper, after Righetti &amp; Ijspeert, ICRA 2008), off by default
(<code>contactFeedback</code> = false: the paper's CPG exactly). Feed the measured normal foot forces into
<code>&lt;leg&gt;.footForce</code> (N, 0&ndash;10000, start 0); a foot is loaded above <code>loadThreshold</code>
(N). With the feedback on: (1) a leg's oscillator is held at lift-off (stance to swing) while its foot is loaded;
(2) it is held at touch-down (swing to stance) while its foot is not loaded, once the foot has been loaded at
least once; (3) a loaded foot in the second half of swing pushes its oscillator toward stance
(<code>touchdownRate</code>, rad/s). A hold keeps the oscillator's phase and lasts at most
<code>maxHoldTime</code> (s). With no force connected (all 0) none of the rules acts, and the FMU behaves as
without feedback. <code>&lt;leg&gt;.held</code> shows a hold.</li>
<li>Reflexes beyond the paper (from the walking study on a non-sticky contact), each a Boolean switch, off by
default (the paper's outputs exactly). <code>levelling</code>: a roll-levelling leg-length reflex; feed the measured
trunk roll into <code>roll</code> (rad, about +x, left side up positive, &minus;&pi;/2&ndash;&pi;/2, start 0). Each foot is
lowered by e = w&middot;clip(&minus;<code>levellingGain</code>&middot;roll&middot;y, &plusmn;<code>levellingLimit</code>) (m; y =
+<code>hipHalfWidth</code> for the left legs, &minus; for the right), so the low side's legs lengthen and the high
side's shorten; w follows the commanded stance (1) and swing (0) over <code>levellingBlendTime</code>, so a swing
foot is never pushed down. <code>touchdownSearch</code>: a foot in the first half of its commanded stance (x &gt; 0)
whose <code>&lt;leg&gt;.footForce</code> is below <code>searchForce</code> reaches down at <code>searchSpeed</code> (m/s)
up to <code>searchDepth</code> (m); the reach is held while loaded and in the second half, and released in swing over
<code>searchReleaseTime</code>; with no force connected (all 0) every stance searches to <code>searchDepth</code>.
Both lower the foot by the leg's inverse kinematics at the same horizontal position (with
<code>stanceHeightCompensation</code> from its mid-stance height), in stance and swing alike;
<code>&lt;leg&gt;.levellingOffset</code> and <code>&lt;leg&gt;.searchDepth</code> show them. Switching one off removes its
offset at once. <code>posturePitchCompensation</code> (with <code>biasCompensation</code>): the hips subtract the pitch
the medium values imply on level ground, atan2(z<sub>H</sub> &minus; z<sub>F</sub>, 2&middot;<code>hipHalfLength</code>)
(z<sub>F</sub>, z<sub>H</sub> the mean foot heights below the front and hind hips, up positive; crouched front legs give
a negative, nose-down pitch), instead of the measured pitch; <code>compensationPitch</code> shows it.</li>
<li><code>steer</code>: left hip amplitudes &times;(1 &minus; steer), right &times;(1 + steer); positive turns left.</li>
</ul>

<h2>Behaviour at the FMI interface</h2>
<ul>
<li>Inputs and tunable parameters set between steps take effect at the next <code>fmi2DoStep</code> (they are
held over the step). Outputs are those of the last communication point: after <code>fmi2SetReal</code> of an
input and before the next <code>fmi2DoStep</code>, <code>fmi2GetReal</code> returns the outputs computed at the
end of the last step. No output depends directly on an input (<code>dependencies=""</code>).</li>
<li>A communication step is split into equal internal RK4 substeps of at most <code>maxStep</code>; the variable
communication step size is supported. <code>currentCommunicationPoint</code> must equal the FMU's time within a
relative 1e-9; steps must be &gt; 0 and not pass a defined stop time.</li>
<li>A value that is not finite or outside its <code>[min, max]</code> (or a Boolean other than 0/1, a gait other than
1&ndash;4, a <code>gaitNumber</code> other than 0&ndash;4) is rejected: the call returns <code>fmi2Error</code>, logs the variable's name, the value and the valid
range, applies none of the values of that call, and the instance stays usable (stricter than the standard).
Fixed parameters can be set only before <code>fmi2ExitInitializationMode</code>; <code>biasCompensation</code> and
<code>amplitudeAdjustment</code>, <code>contactFeedback</code>, <code>stanceHeightCompensation</code>,
<code>constantSpeedSweep</code>, <code>levelling</code>, <code>touchdownSearch</code> and
<code>posturePitchCompensation</code> (every Boolean switch) also between steps. Invalid combinations of parameters (e.g. sqrt(mu) &gt;
amplitudeLimit) are reported by <code>fmi2ExitInitializationMode</code>, which then stays in Initialization Mode.</li>
<li>A call in the wrong state returns <code>fmi2Error</code> and logs the call and the state; unknown value
references are errors. A panic inside the FMU is caught and returned as <code>fmi2Fatal</code>.</li>
<li>When the amplitude adjustment of eq. (8) (or steering) becomes clamped at <code>amplitudeLimit</code> during a
step, <code>fmi2DoStep</code> returns <code>fmi2Warning</code> and logs it in <code>logStatusWarning</code>;
<code>&lt;leg&gt;.amplitudeClamped</code> shows the clamp.</li>
<li>Logging: <code>logStatusError</code> and <code>logStatusFatal</code> are on by default; all categories are on
with <code>loggingOn=true</code>; <code>fmi2SetDebugLogging</code> switches any of them (<code>logAll</code> adds a
trace of every call). Nothing is logged on the normal path unless asked.</li>
<li>FMU state: get/set/free/serialize/deserialize are supported. The serialized state is a versioned,
checksummed, platform-independent byte format (never a memory dump); a corrupt or foreign buffer is rejected.
Restoring a state and stepping reproduces the outputs bit for bit, in the same or another instance.</li>
<li><code>fmi2GetDirectionalDerivative</code>, <code>fmi2SetRealInputDerivatives</code>,
<code>fmi2GetRealOutputDerivatives</code> and <code>fmi2CancelStep</code> return <code>fmi2Error</code>
(not supported); <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> and
<code>fmi2GetBooleanStatus(fmi2Terminated)</code> are answered, other status kinds return <code>fmi2Discard</code>.</li>
</ul>

<h2>Variables</h2>
{reference.html_tables(md)}

<h2>Licence</h2>
<p>{html.escape(md.get("license", ""))}: see <code>licenses/</code>, with the licences of the linked crates in
<code>licenses/THIRD-PARTY.txt</code>.</p>
</body>
</html>
"""


def zip_dir(stage: Path, dest: Path) -> None:
    tmp = dest.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as z:
        for path in sorted(p for p in stage.rglob("*") if p.is_file()):
            info = zipfile.ZipInfo(path.relative_to(stage).as_posix(), ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if os.access(path, os.X_OK) else 0o644) << 16
            z.writestr(info, path.read_bytes())
    tmp.replace(dest)


def check_model_description() -> None:
    """The committed modelDescription.xml must be the one generated from src/fmi2/variables.rs."""
    test = subprocess.run(
        ["cargo", "test", "--quiet", "--release", "--lib", "fmi2::model_description"], cwd=ROOT, text=True,
        capture_output=True,
    )
    if test.returncode != 0:
        sys.stderr.write(test.stdout[-3000:] + test.stderr[-3000:])
        fail("modelDescription.xml is not the generated one: run `make model-description` and commit it")


def main() -> None:
    parser = argparse.ArgumentParser(description="Builds target/fmu/QuadrupedCpg.fmu.")
    parser.add_argument("--win64", action="store_true", help="also binaries/win64/QuadrupedCpg.dll (fmu/windows.py)")
    args = parser.parse_args()
    platforms = ["linux64", "win64"] if args.win64 else ["linux64"]
    if args.win64:
        windows.require_tools()  # before the long part, not after it
    check_model_description()
    problem = reference.check()
    if problem:
        fail(problem)
    md_path = ROOT / "modelDescription.xml"
    md = ET.parse(md_path).getroot()
    if md.find("CoSimulation").get("modelIdentifier") != MODEL_IDENTIFIER:
        fail("modelDescription.xml has another modelIdentifier")
    if STAGE.exists():
        shutil.rmtree(STAGE)
    so = STAGE / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so"
    build_binary(so)
    check_binary(so)
    binaries = [so]
    if args.win64:
        dll = STAGE / "binaries" / "win64" / f"{MODEL_IDENTIFIER}.dll"
        windows.build(dll, FMI2_FUNCTIONS)
        try:
            windows.check(dll, FMI2_FUNCTIONS)
        except windows.CheckError as e:
            fail(str(e))
        binaries.append(dll)
    shutil.copyfile(md_path, STAGE / "modelDescription.xml")
    doc = STAGE / "documentation"
    (doc / "licenses").mkdir(parents=True)
    (doc / "index.html").write_text(documentation(md, platforms), encoding="utf-8")
    for name in ("LICENSE-MIT", "LICENSE-APACHE"):
        shutil.copyfile(ROOT / "fmu" / "licenses" / name, doc / "licenses" / name)
    (doc / "licenses" / "THIRD-PARTY.txt").write_text(third_party(platforms), encoding="utf-8")
    zip_dir(STAGE, FMU)
    sizes = ", ".join(f"{b.relative_to(STAGE)} {b.stat().st_size} bytes" for b in binaries)
    print(f"{FMU.relative_to(ROOT)}: {FMU.stat().st_size} bytes ({sizes})")


if __name__ == "__main__":
    main()
