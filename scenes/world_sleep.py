"""Resting objects put to sleep in a :class:`scenes.world.World`, sooner than Bullet would.

Bullet wakes a whole simulation island when one member moves, and it builds islands from
overlapping bounding boxes: tableware a few centimetres apart, the hand working near it, a stack
released beside it. An island sleeps again only after every member has been still for 2 s of
stepped time, and the robot's next physics phase usually woke it before that: on generated n15 H4
seed 10675 `hrl`, 7-15 resting objects were awake at 63 % of the physics steps, and such a step
cost 0.8-1.3 ms against 0.4-0.7 ms with two to four awake (scripts/awake_steps.py).

So the world looks every :data:`REST_LOOK` of physics (:class:`RestingSleeper`). It puts to sleep
each awake object that is not held, does not touch the robot, and has rested (:func:`resting`) at
the last :data:`REST_LOOKS` looks. Bullet wakes it again as soon as something awake reaches it
(docs/execution.md, "Kinematic vs physics").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from robots.bullet import pb

if TYPE_CHECKING:
    from scenes.world import World

REST_SPEED = 1e-3  # m/s: a body slower than this rests (a rider: relative to the held object)
REST_SPIN = 1e-2  # rad/s, likewise for its rotation and for the arm's joints
REST_LOOK = 0.05  # s of physics between looks (a whole number of steps: 25 at 500 Hz)
REST_LOOKS = 4  # consecutive looks an object must have rested at before it sleeps (0.2 s)


def resting(v, w) -> bool:
    """Whether a body moving at linear velocity ``v`` and angular velocity ``w`` rests."""
    return float(np.linalg.norm(v)) <= REST_SPEED and float(np.linalg.norm(w)) <= REST_SPIN


def asleep(client: int, body: int) -> bool:
    """Whether Bullet has put ``body`` to sleep."""
    return _sleeping(*pb.getBaseVelocity(body, physicsClientId=client))


def _sleeping(v, w) -> bool:
    """Whether velocities read from Bullet are a sleeping body's (Bullet zeroes them exactly)."""
    return not (any(v) or any(w))


@dataclass
class RestingSleeper:
    """The looks' bookkeeping: physics steps since the last look, and per awake object the
    consecutive looks it has rested at."""

    look_every: int  # physics steps between looks
    since_look: int = 0
    looks: dict[str, int] = field(default_factory=dict)

    @classmethod
    def for_time_step(cls, time_step: float) -> RestingSleeper:
        return cls(max(1, round(REST_LOOK / time_step)))

    def forget(self, object_id: str) -> None:
        """``object_id`` was woken (moved, held or let go): its rest starts again."""
        self.looks.pop(object_id, None)

    def stepped(self, world: World) -> None:
        """Count one physics step of ``world``; look when one is due."""
        self.since_look += 1
        if self.since_look >= self.look_every:
            self.since_look = 0
            self._look(world)

    def _look(self, world: World) -> None:
        held, c = set(world.held), world.client
        for oid, ob in world.objects.items():
            v, w = pb.getBaseVelocity(ob.body, physicsClientId=c)
            if oid in held or _sleeping(v, w):  # held, or asleep already
                self.looks.pop(oid, None)
                continue
            if not resting(v, w) or pb.getContactPoints(world.robot.body, ob.body, physicsClientId=c):
                self.looks[oid] = 0  # the hand may still move it: its rest starts once it lets go
                continue
            n = self.looks.get(oid, 0) + 1
            if n >= REST_LOOKS:
                pb.changeDynamics(ob.body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=c)
                n = 0
            self.looks[oid] = n

    def state(self) -> tuple[int, tuple[tuple[str, int], ...]]:
        """What :meth:`restore` needs to continue exactly from here (for world snapshots)."""
        return self.since_look, tuple(sorted(self.looks.items()))

    def restore(self, state: tuple[int, tuple[tuple[str, int], ...]]) -> None:
        self.since_look, looks = state
        self.looks = dict(looks)
