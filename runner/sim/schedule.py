"""When disturbances act: time and zone triggers, windows, and friction patches under the wheels."""

from __future__ import annotations

from runner.scenario.disturbances import FrictionPatch


class Activation:
    """One robot disturbance acting on one agent: waiting, then active for its window, then done."""

    def __init__(self, disturbance, agent, physics_hz: float):
        self.disturbance = disturbance
        self.agent = agent
        self.window = disturbance.window_steps(physics_hz)
        waits_for_zone = disturbance.zone is not None
        self.start_step = None if waits_for_zone else round((disturbance.at or 0.0) * physics_hz)
        self.end_step: int | None = None
        self.active = False
        self.undo = None  # what ends its lasting effect, from disturbance.apply


class Schedule:
    """Starts, steps and ends every disturbance of a run, recording an event for each change."""

    def __init__(self, disturbances, agents, world, events: list):
        self.events = events
        self.patches = [d for d in disturbances if isinstance(d, FrictionPatch)]
        self.activations = [
            Activation(d, agent, world.physics_hz)
            for d in disturbances
            if not isinstance(d, FrictionPatch)
            for agent in agents
            if d.robot in (None, agent.spec.name)
        ]
        self.on_patch = {agent.spec.name: [None, None] for agent in agents}  # patch under each wheel

    def before_step(self, step: int, t: float) -> None:
        """Start what is due at this physics step, act for the active, end what is over."""
        for act in self.activations:
            if not act.active and act.start_step == step:
                self._start(act, step, t)
            if act.active:
                act.disturbance.each_step(act.agent.effects)
                if act.end_step is not None and step + 1 >= act.end_step:
                    self._end(act, t)

    def on_tick(self, agent, step: int, t: float, x: float, y: float) -> None:
        """At a control tick of `agent`: zone triggers on its position, friction under its wheels."""
        for act in self.activations:
            if act.agent is agent and act.start_step is None and act.disturbance.zone.contains(x, y):
                act.start_step = step
                self._start(act, step, t)
        if self.patches:
            self._update_friction(agent, t)

    def _start(self, act: Activation, step: int, t: float) -> None:
        act.active = True
        act.end_step = None if act.window is None else step + act.window
        act.undo = act.disturbance.apply(act.agent.effects)
        self._event(act.agent, t, act.disturbance, "start")

    def _end(self, act: Activation, t: float) -> None:
        act.active = False
        act.start_step = -1  # never again
        if act.undo is not None:
            act.undo()
        if act.window != 1:  # an instantaneous push has no end worth telling
            self._event(act.agent, t, act.disturbance, "end")

    def _update_friction(self, agent, t: float) -> None:
        under = self.on_patch[agent.spec.name]
        before = next((p for p in under if p is not None), None)
        for wheel, (wx, wy, _) in enumerate(agent.body.wheel_positions()):
            patch = next((p for p in self.patches if p.zone.contains(wx, wy)), None)
            if patch is not under[wheel]:
                under[wheel] = patch
                if patch is None:
                    agent.body.set_wheel_friction(wheel, None, None)
                else:
                    agent.body.set_wheel_friction(wheel, patch.longitudinal_friction, patch.lateral_friction)
        now = next((p for p in under if p is not None), None)
        if now is not None and before is None:
            self._event(agent, t, now, "start")
        elif now is None and before is not None:
            self._event(agent, t, before, "end")

    def _event(self, agent, t: float, disturbance, phase: str) -> None:
        pose = agent.body.pose()
        self.events.append(
            {
                "t": t,
                "robot": agent.spec.name,
                "kind": disturbance.type,
                "phase": phase,
                "label": disturbance.label() + ("" if phase == "start" else " ends"),
                "x": pose.x,
                "y": pose.y,
            }
        )
