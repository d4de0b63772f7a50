"""The packaged FMU against the checkers and against the contract of DESIGN.md.

- `fmpy validate` and `fmutool -check` (fmu-manipulation-toolbox) report no problem: each catches
  defects the other misses.
- Every name of the contract table (fmu/contract.md, a copy of ../shared/DESIGN.md's "The FMU contract") is in the model
  description with the contract's causality, type and unit, plus the additions of issue 3.
"""

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fmu_support import ROOT, model_description, require_fmu

BIN = Path(sys.executable).parent
DESIGN = ROOT.parent / "shared" / "DESIGN.md"
CONTRACT = ROOT / "fmu" / "contract.md"  # the contract section of DESIGN.md, copied into the repository
# The contract writes units with · and ²; the model description with . and 2.
UNIT = {"rad": "rad", "rad/s": "rad/s", "s": "s", "m": "m", "rad²": "rad2", "N·m/rad": "N.m/rad",
        "N·m·s/rad": "N.m.s/rad", "N·m": "N.m"}


def test_fmpy_validate_finds_no_problem():
    r = subprocess.run([str(BIN / "fmpy"), "validate", str(require_fmu())], capture_output=True, text=True)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr


def test_fmutool_check_finds_no_problem():
    r = subprocess.run([str(BIN / "fmutool"), "-input", str(require_fmu()), "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "No semantic error" in out and "compliant with FMI-2.0" in out, out
    assert not re.search(r"\b(ERROR|WARNING)\b", out), out


def test_archive_layout():
    with zipfile.ZipFile(require_fmu()) as z:
        names = set(z.namelist())
    assert {"modelDescription.xml", "binaries/linux64/QuadrupedCpg.so", "documentation/index.html"} <= names
    assert any(n.startswith("documentation/licenses/") for n in names)
    # The packaged description is the committed one, byte for byte.
    with zipfile.ZipFile(require_fmu()) as z:
        assert z.read("modelDescription.xml") == (ROOT / "modelDescription.xml").read_bytes()


def _contract_section(text: str) -> str:
    return text.split("## The FMU contract", 1)[1].split("\n## ", 1)[0]


def contract_vocabulary() -> tuple[list[str], list[str]]:
    """The legs and joints as the contract's text names them ("`<leg>` is one of LF RF LH RH and ...")."""
    text = " ".join(_contract_section(CONTRACT.read_text(encoding="utf-8")).split())
    found = re.search(r"`<leg>` is one of ([A-Za-z ]+?) and `<joint>` one of ([A-Za-z ]+?)\.", text)
    assert found, "the sentence naming the legs and joints was not found in fmu/contract.md"
    return found.group(1).split(), found.group(2).split()


LEGS, JOINTS = contract_vocabulary()


def test_the_contract_copy_is_the_shared_design():
    if not DESIGN.exists():
        pytest.skip(f"{DESIGN} is not beside the repository (only the project's own machines have it)")
    assert _contract_section(CONTRACT.read_text(encoding="utf-8")) == _contract_section(
        DESIGN.read_text(encoding="utf-8")
    ), "fmu/contract.md differs from the contract section of DESIGN.md: copy it again"


def contract_rows():
    """(names, causality, type, unit) of each row of the contract table (fmu/contract.md)."""
    text = _contract_section(CONTRACT.read_text(encoding="utf-8"))
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 5 or not cells[0].startswith("`"):
            continue
        names = []
        for pattern in re.findall(r"`([^`]+)`", cells[0]):
            expanded = [pattern]
            if "<leg>" in pattern:
                expanded = [p.replace("<leg>", leg) for p in expanded for leg in LEGS]
            if "<joint>" in pattern:
                expanded = [p.replace("<joint>", j) for p in expanded for j in JOINTS]
            names += expanded
        rows.append((names, cells[1], cells[2], cells[3]))
    return rows


def test_every_contract_name_has_its_causality_type_and_unit():
    rows = contract_rows()
    assert len(rows) >= 20, "the contract table was not found in fmu/contract.md"
    variables = {v.name: v for v in model_description().modelVariables}
    checked = 0
    for names, causality, type_, unit_cell in rows:
        # One unit for all names, or one per name ("N·m/rad, N·m·s/rad, N·m").
        units = [u.strip() for u in unit_cell.split(",")]
        units = units if len(units) == len(names) else [unit_cell] * len(names)
        for name, unit in zip(names, units):
            assert name in variables, f"contract name {name} is missing"
            v = variables[name]
            assert v.causality == causality.split()[0], f"{name}: causality {v.causality}, contract {causality}"
            if "tunable" in causality:
                assert v.variability == "tunable", f"{name} must be tunable"
            assert v.type == type_.split()[0], f"{name}: type {v.type}, contract {type_}"
            if unit:
                assert v.unit == UNIT[unit], f"{name}: unit {v.unit}, contract {unit}"
            checked += 1
    assert checked >= 93  # the contract table of DESIGN.md as of issue 3


def test_gait_enumeration_and_additions():
    md = model_description()
    gait_type = next(t for t in md.typeDefinitions if t.name == "Gait")
    assert [(i.name, int(i.value)) for i in gait_type.items] == [("walk", 1), ("trot", 2), ("pace", 3), ("bound", 4)]
    variables = {v.name: v for v in md.modelVariables}
    for leg in LEGS:
        for j in JOINTS:
            assert variables[f"{leg}.{j}.commandRate"].unit == "rad/s"
        assert variables[f"{leg}.amplitudeClamped"].type == "Boolean"
    assert variables["steer"].causality == "input" and float(variables["steer"].min) == -0.9
    for name, unit in [("maxStep", "s"), ("gaitTransitionTime", "s"), ("amplitudeLimit", "rad")]:
        assert variables[name].causality == "parameter" and variables[name].unit == unit


def test_every_variable_has_description_and_start_or_is_calculated():
    for v in model_description().modelVariables:
        assert v.description, v.name
        if v.causality == "output":
            assert v.initial == "calculated" and v.start is None, v.name
        else:
            assert v.start is not None, v.name
            if v.type == "Real":
                assert v.min is not None and v.max is not None, v.name
                assert float(v.min) <= float(v.start) <= float(v.max), v.name


def test_model_structure_lists_every_output():
    md = model_description()
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert all(u.dependencies == [] for u in md.outputs), "outputs have no direct feedthrough"
    assert [u.variable for u in md.initialUnknowns] == outputs
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    assert md.variableNamingConvention == "structured"
