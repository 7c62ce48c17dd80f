"""The ExecutionReport: what a ``tamp run`` did, per action planned vs executed time, checks, failures.

One typed dataclass tree with JSON (de)serialisation in one place (:meth:`ExecutionReport.to_dict`,
:meth:`ExecutionReport.from_dict`) and an atomic writer. Wall-clock fields are kept apart in
``wall`` so two runs of the same scene and seed compare equal on everything else
(:meth:`ExecutionReport.deterministic_dict`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp.atomic_write import write_json_atomic

REPORT_FORMAT = "tamp-execution-report/1"


@dataclass(frozen=True)
class StepRecord:
    """One executed step of an action: a timed motion, a gripper move or a settle.

    ``kind``: base / transit / transfer / approach / retreat / gripper / settle; ``timing``:
    blended or stop_at_waypoints for motions ("" otherwise); ``mode``: kinematic or physics replay;
    ``offset_s``: a motion run alongside one of the other group (an arm motion during a drive, or
    a drive that starts with the tuck before it), starting this long after the last step recorded
    without an offset started (None: the step starts when all before it ended).
    """

    kind: str
    label: str
    duration_s: float
    timing: str = ""
    requested_timing: str = ""
    fallback: str = ""
    mode: str = "kinematic"
    export_index: int | None = None
    offset_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind, "label": self.label, "duration_s": self.duration_s, "timing": self.timing,
               "requested_timing": self.requested_timing, "fallback": self.fallback, "mode": self.mode,
               "export_index": self.export_index}
        if self.offset_s is not None:
            out["offset_s"] = self.offset_s
        return out

    @staticmethod
    def from_dict(d: dict[str, Any]) -> StepRecord:
        idx, off = d.get("export_index"), d.get("offset_s")
        return StepRecord(d["kind"], d["label"], float(d["duration_s"]), d.get("timing", ""),
                          d.get("requested_timing", ""), d.get("fallback", ""), d.get("mode", "kinematic"),
                          None if idx is None else int(idx), None if off is None else float(off))


def step_starts(steps) -> tuple[list[float], float]:
    """Each step's start from the first step's start, and the end of the last to end (the span):
    a step without ``offset_s`` starts when every step before it has ended, one with it that long
    after the last such step started."""
    starts, anchor, end = [], 0.0, 0.0
    for s in steps:
        start = end if s.offset_s is None else anchor + s.offset_s
        if s.offset_s is None:
            anchor = start
        starts.append(start)
        end = max(end, start + s.duration_s)
    return starts, end


@dataclass(frozen=True)
class CheckRecord:
    """A physics check: ``kind`` rest / stack_intact / in_slot, on ``object_id`` against ``target``;
    or ``bystander`` (an object the action did not handle moved; ``target`` names the action)."""

    kind: str
    object_id: str
    target: str
    ok: bool
    value: float = 0.0  # the main measured number (slip or displacement, m)
    reasons: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "object": self.object_id, "target": self.target, "ok": self.ok,
                "value": self.value, "reasons": list(self.reasons)}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> CheckRecord:
        return CheckRecord(d["kind"], d["object"], d["target"], bool(d["ok"]), float(d.get("value", 0.0)),
                           tuple(d.get("reasons", ())))


@dataclass(frozen=True)
class Failure:
    """Why a run failed: which action (index, kind), which object, the stage and the reason."""

    action_index: int
    action_kind: str
    object_id: str
    stage: str
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"action_index": self.action_index, "action_kind": self.action_kind, "object": self.object_id,
                "stage": self.stage, "reason": self.reason}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Failure:
        return Failure(int(d["action_index"]), d["action_kind"], d["object"], d["stage"], d["reason"])

    def message(self) -> str:
        return (f"action {self.action_index} ({self.action_kind}) on {self.object_id or '-'} failed at "
                f"{self.stage}: {self.reason}")


@dataclass(frozen=True)
class ActionRecord:
    """One TaskPlan action: planned (time model) vs executed duration, its steps and checks."""

    index: int
    kind: str
    group: int
    objects: tuple[str, ...]
    target: str
    planned_s: float
    executed_s: float
    success: bool
    steps: tuple[StepRecord, ...] = ()
    checks: tuple[CheckRecord, ...] = ()
    executed: bool = True
    replanned: bool = False  # abandoned for a re-plan (its executed steps are kept)

    @property
    def motion_success(self) -> bool:
        return self.executed and self.success

    @property
    def ok(self) -> bool:
        """Succeeded, or was abandoned for a re-plan (which the report's replans account for)."""
        return self.success or self.replanned

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "kind": self.kind, "group": self.group, "objects": list(self.objects),
                "target": self.target, "planned_s": self.planned_s, "executed_s": self.executed_s,
                "success": self.success, "executed": self.executed, "replanned": self.replanned,
                "steps": [s.to_dict() for s in self.steps], "checks": [c.to_dict() for c in self.checks]}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> ActionRecord:
        return ActionRecord(int(d["index"]), d["kind"], int(d["group"]), tuple(d["objects"]), d["target"],
                            float(d["planned_s"]), float(d["executed_s"]), bool(d["success"]),
                            tuple(StepRecord.from_dict(s) for s in d.get("steps", ())),
                            tuple(CheckRecord.from_dict(c) for c in d.get("checks", ())),
                            bool(d.get("executed", True)), bool(d.get("replanned", False)))


@dataclass(frozen=True)
class Replan:
    """One answer of the task layer to a skill that found no command (tamp.execution.feedback).

    ``action_index``: the record of the action that failed; ``trigger``: which skill and why;
    ``remedy``: forbid_edge / defer / another_slot / unstack / put_back_unstack / regrasp / give_up; ``detail``: what changed
    (the edge, the new grouping); ``cost_s``: executed time the remedy's extra motions took.
    """

    action_index: int
    trigger: str
    objects: tuple[str, ...]
    reason: str
    remedy: str
    detail: str
    cost_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"action_index": self.action_index, "trigger": self.trigger, "objects": list(self.objects),
                "reason": self.reason, "remedy": self.remedy, "detail": self.detail, "cost_s": self.cost_s}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Replan:
        return Replan(int(d["action_index"]), d["trigger"], tuple(d["objects"]), d["reason"], d["remedy"],
                      d["detail"], float(d.get("cost_s", 0.0)))


@dataclass(frozen=True)
class ExecutionReport:
    """A whole run: the plan it executed, every action, the final checks and the totals."""

    scene: str
    method: str
    seed: int
    groups: tuple[tuple[str, ...], ...]
    actions: tuple[ActionRecord, ...]
    final_checks: tuple[CheckRecord, ...] = ()
    failures: tuple[Failure, ...] = ()
    wall: dict[str, float] = field(default_factory=dict)  # wall-clock seconds: not deterministic
    replans: tuple[Replan, ...] = ()
    given_up: tuple[str, ...] = ()  # objects no skill could pick (named in failures too)
    time_model: str = "paper"  # what priced planned_s: the scene's paper constants, or "calibrated" (--time-model)

    @property
    def success(self) -> bool:
        return (not self.failures and not self.given_up and all(a.ok for a in self.actions)
                and all(c.ok for c in self.final_checks))

    @property
    def planned_total_s(self) -> float:
        return float(sum(a.planned_s for a in self.actions))

    @property
    def executed_total_s(self) -> float:
        return float(sum(a.executed_s for a in self.actions))

    @property
    def planned_executed_s(self) -> float:
        """Planned time of the actions that were executed (all of them in a complete run)."""
        return float(sum(a.planned_s for a in self.actions if a.executed))

    @property
    def ratio(self) -> float | None:
        """Executed / planned time over the executed actions (None when nothing planned ran)."""
        planned = self.planned_executed_s
        return self.executed_total_s / planned if planned > 0 else None

    def timing_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for a in self.actions:
            for s in a.steps:
                if s.timing:
                    out[s.timing] = out.get(s.timing, 0) + 1
        return out

    def to_dict(self) -> dict[str, Any]:
        watched = [c for a in self.actions for c in a.checks if c.kind == "bystander"]
        checks = [c for a in self.actions for c in a.checks if c.kind != "bystander"] + list(self.final_checks)
        return {
            "format": REPORT_FORMAT,
            "scene": self.scene, "method": self.method, "seed": self.seed, "success": self.success,
            "time_model": self.time_model, "groups": [list(g) for g in self.groups],
            "totals": {
                "planned_s": self.planned_total_s, "executed_s": self.executed_total_s,
                "planned_executed_s": self.planned_executed_s, "ratio": self.ratio,
                "actions": len(self.actions), "actions_executed": sum(a.executed for a in self.actions),
                "actions_failed": sum(a.executed and not a.ok for a in self.actions),
                "replans": len(self.replans), "replan_cost_s": float(sum(r.cost_s for r in self.replans)),
                "checks": len(checks), "checks_failed": sum(not c.ok for c in checks),
                "bystanders_moved": len(watched), "bystanders_knocked": sum(not c.ok for c in watched),
                "timings": self.timing_counts(),
            },
            "actions": [a.to_dict() for a in self.actions],
            "final_checks": [c.to_dict() for c in self.final_checks],
            "failures": [f.to_dict() for f in self.failures],
            "replans": [r.to_dict() for r in self.replans],
            "given_up": list(self.given_up),
            "wall": dict(self.wall),
        }

    def deterministic_dict(self) -> dict[str, Any]:
        """``to_dict`` without the wall-clock fields (equal for equal scene and seed)."""
        out = self.to_dict()
        out.pop("wall")
        return out

    @staticmethod
    def from_dict(d: dict[str, Any]) -> ExecutionReport:
        if d.get("format") != REPORT_FORMAT:
            raise ValueError(f"expected format {REPORT_FORMAT!r}, got {d.get('format')!r}")
        return ExecutionReport(
            d["scene"], d["method"], int(d["seed"]), tuple(tuple(g) for g in d["groups"]),
            tuple(ActionRecord.from_dict(a) for a in d["actions"]),
            tuple(CheckRecord.from_dict(c) for c in d.get("final_checks", ())),
            tuple(Failure.from_dict(f) for f in d.get("failures", ())),
            {k: float(v) for k, v in d.get("wall", {}).items()},
            tuple(Replan.from_dict(r) for r in d.get("replans", ())),
            tuple(d.get("given_up", ())),
            str(d.get("time_model", "paper")),
        )


def save_report(report: ExecutionReport, path: str | Path) -> Path:
    """Write the report as JSON atomically."""
    return write_json_atomic(path, report.to_dict())


def load_report(path: str | Path) -> ExecutionReport:
    import json

    return ExecutionReport.from_dict(json.loads(Path(path).read_text()))
