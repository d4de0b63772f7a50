"""The stages of a run through several gaits (cosim.experiments.transitions), without the simulation's
imports, for the command line's parser."""

from __future__ import annotations

from dataclasses import dataclass

from ..fmi.contract import GAITS, gait_frequencies


@dataclass(frozen=True)
class GaitStage:
    """A stretch of the run in one gait: period (s), duty factor, how long (s)."""

    gait: str
    period_s: float
    duty: float
    duration_s: float

    def validate(self) -> None:
        if self.gait not in GAITS:
            raise ValueError(f"gait {self.gait!r} is not one of {', '.join(GAITS)}")
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f"{self.gait} stage: duty factor {self.duty} must be in (0, 1)")
        if not self.period_s > 0.0:
            raise ValueError(f"{self.gait} stage: period {self.period_s} s must be > 0")
        if not self.duration_s > 0.0:
            raise ValueError(f"{self.gait} stage: duration {self.duration_s} s must be > 0")

    def inputs(self) -> dict:
        """The FMU inputs of the stage: its gait and frequencies."""
        return {"gait": GAITS[self.gait], **gait_frequencies(self.period_s, self.duty)}



def parse_stages(text: str) -> tuple[GaitStage, ...]:
    """Stages from ``gait:period:duty:duration,...`` (e.g. ``walk:1:0.75:6,trot:0.6:0.6:8``); ValueError
    naming the part that is wrong."""
    stages = []
    for part in text.split(","):
        fields = part.strip().split(":")
        if len(fields) != 4:
            raise ValueError(f"stage {part!r}: expected gait:period_s:duty:duration_s")
        try:
            stage = GaitStage(fields[0], float(fields[1]), float(fields[2]), float(fields[3]))
        except ValueError:
            raise ValueError(f"stage {part!r}: period, duty and duration must be numbers") from None
        stage.validate()
        stages.append(stage)
    if len(stages) < 2:
        raise ValueError(f"{text!r}: a transition needs two stages or more")
    return tuple(stages)


#: walk (the FMU's default T 1 s, duty 0.75) for 6 s -> trot (T 0.6 s, duty 0.6) for 8 s -> walk for 8 s
DEFAULT_STAGES_TEXT = "walk:1:0.75:6,trot:0.6:0.6:8,walk:1:0.75:8"
DEFAULT_STAGES = parse_stages(DEFAULT_STAGES_TEXT)
