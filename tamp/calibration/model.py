"""The calibrated time model (``tamp-time-model/1``): fitted paper constants and richer per-action terms.

How it is used (``--time-model``): grouping optimises the paper form with the fitted constants,
which replace the scene's C1, v1 and v2 (L1 stays the scene's geometry; only L1 / v2, the time
per drive, is identifiable from runs); the planned time of a task plan or an execution report is
the richer form's per-action prediction.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from tamp.atomic_write import write_json_atomic
from tamp.calibration.features import RICH_TERMS, action_features, paper_features
from tamp.checks import finite_number
from tamp.errors import TampInputError
from tamp.scene import Scene

MODEL_FORMAT = "tamp-time-model/1"
FREE_REACH_V1 = 1e6  # v1 when the fit gives reach no cost (no stacking in the data)


class _ActionLike(Protocol):
    kind: str
    group: int
    objects: tuple[str, ...]
    target: str


@dataclass(frozen=True)
class PaperConstants:
    """The paper form's constants: seconds per object, seconds per metre of reach, seconds per drive."""

    C1: float
    inv_v1: float
    drive_s: float

    @property
    def v1(self) -> float:
        return 1.0 / self.inv_v1 if self.inv_v1 > 1.0 / FREE_REACH_V1 else FREE_REACH_V1

    def v2(self, L1: float) -> float:
        return L1 / self.drive_s

    def predict(self, scene: Scene, groups: Sequence[Sequence[str]]) -> float:
        return float(paper_features(scene, groups) @ np.array([self.C1, self.inv_v1, self.drive_s]))


@dataclass(frozen=True)
class CalibratedModel:
    """Fitted constants of both forms plus how well they fit (``fit``: counts and held-out errors)."""

    paper: PaperConstants
    rich: dict[str, tuple[float, ...]]
    fit: dict[str, Any] = field(default_factory=dict)

    def apply_to_scene(self, scene: Scene) -> Scene:
        """The scene with C1, v1, v2 replaced by the fitted paper constants (what grouping optimises)."""
        p = scene.params
        return replace(scene, params=replace(p, C1=self.paper.C1, v1=self.paper.v1, v2=self.paper.v2(p.L1)))

    def predict_action(self, scene: Scene, groups: Sequence[Sequence[str]], action: _ActionLike) -> float:
        """The richer form's duration [s] of one action of the plan ``groups`` (0 for a remedy the
        task layer added, e.g. put_back or unstack: no plan foresees it)."""
        if action.kind not in self.rich:
            return 0.0
        x = action_features(scene, groups, action.kind, action.group, action.objects, action.target)
        return float(x @ np.asarray(self.rich[action.kind]))

    def predict_actions(self, scene: Scene, groups: Sequence[Sequence[str]], actions: Sequence[_ActionLike]) -> list[float]:
        return [self.predict_action(scene, groups, a) for a in actions]

    def replan_report(self, scene: Scene, report):
        """The ExecutionReport with every action's planned time from the richer form."""
        planned = self.predict_actions(scene, report.groups, report.actions)
        return replace(report, time_model="calibrated",
                       actions=tuple(replace(a, planned_s=p) for a, p in zip(report.actions, planned, strict=True)))

    def replan_task(self, scene: Scene, plan, groups: Sequence[Sequence[str]]):
        """The TaskPlan with every action's planned time from the richer form (time_form "calibrated")."""
        planned = self.predict_actions(scene, groups, plan.actions)
        return replace(plan, time_form="calibrated",
                       actions=tuple(replace(a, planned_s=p) for a, p in zip(plan.actions, planned, strict=True)))

    def to_dict(self) -> dict[str, Any]:
        return {"format": MODEL_FORMAT,
                "paper": {"C1": self.paper.C1, "inv_v1": self.paper.inv_v1, "drive_s": self.paper.drive_s,
                          "v1": self.paper.v1, "v2_at_L1_7": self.paper.v2(7.0)},
                "rich": {k: {"terms": list(RICH_TERMS[k]), "coef": list(v)} for k, v in self.rich.items()},
                "fit": self.fit}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> CalibratedModel:
        if d.get("format") != MODEL_FORMAT:
            raise ValueError(f"expected format {MODEL_FORMAT!r}, got {d.get('format')!r}")
        p = d["paper"]
        # the fit is non-negative least squares: a negative, NaN or infinite number was edited in
        rich = {k: tuple(finite_number(c, f"rich.{k}.coef[{i}]", nonnegative=True) for i, c in enumerate(v["coef"]))
                for k, v in d["rich"].items()}
        for k, terms in RICH_TERMS.items():
            if len(rich.get(k, ())) != len(terms):
                raise ValueError(f"rich.{k}: expected {len(terms)} coefficients ({', '.join(terms)})")
        paper = PaperConstants(finite_number(p["C1"], "paper.C1", nonnegative=True),
                               finite_number(p["inv_v1"], "paper.inv_v1", nonnegative=True),
                               finite_number(p["drive_s"], "paper.drive_s", positive=True))
        return CalibratedModel(paper, rich, dict(d.get("fit", {})))


def save_model(model: CalibratedModel, path: str | Path) -> Path:
    """Write the model JSON atomically."""
    return write_json_atomic(path, model.to_dict())


def load_model(path: str | Path, option: str = "--time-model") -> CalibratedModel:
    """Read a model file; bad input is a TampInputError naming the file and what to do."""
    try:
        return CalibratedModel.from_dict(json.loads(Path(path).read_text()))
    except FileNotFoundError:
        raise TampInputError(f"{option} {path}: no such file; fit one with `tamp calibrate RESULTS -o {path}`") from None
    except TampInputError as exc:
        raise TampInputError(f"{option} {path}: {exc} (a fitted model's numbers are finite and >= 0; "
                             "fit it again with `tamp calibrate`)") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:  # AttributeError: a list for an object
        raise TampInputError(f"{option} {path}: not a {MODEL_FORMAT} file ({exc}); fit one with `tamp calibrate`") from None
