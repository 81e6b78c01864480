"""ODE solvers that carry a flow from noise (t = 0) to motion (t = 1), picked at generation.

A solver is a :class:`~cospeech.parts.Part` in the ``SOLVERS`` registry (``euler``,
``midpoint``); a solver of your own subclasses :class:`ODESolver` and registers an alias.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

from torch import Tensor

from cospeech.parts import Part
from cospeech.registry import Registry

__all__ = ["SOLVERS", "EulerSolver", "MidpointSolver", "ODESolver", "Velocity"]

Velocity = Callable[[Tensor, float], Tensor]
"""``velocity(x, t)``: the flow's velocity at ``x`` ``(B, T, C)`` and time ``t``."""


class ODESolver(Part, ABC):
    """One step of an explicit solver of ``dx/dt = velocity(x, t)``."""

    #: Velocity evaluations per step (the cost of a step).
    evaluations: int = 1

    @abstractmethod
    def step(self, velocity: Velocity, x: Tensor, t: float, dt: float) -> Tensor:
        """``x`` at time ``t + dt``."""


SOLVERS: Registry[ODESolver] = Registry("ODE solver", ODESolver)


@SOLVERS.register("euler")
class EulerSolver(ODESolver):
    """``x + dt v(x, t)``: one evaluation a step."""

    def step(self, velocity: Velocity, x: Tensor, t: float, dt: float) -> Tensor:  # noqa: D102
        return x + dt * velocity(x, t)


@SOLVERS.register("midpoint")
class MidpointSolver(ODESolver):
    """The explicit midpoint rule (second order): two evaluations a step."""

    evaluations = 2

    def step(self, velocity: Velocity, x: Tensor, t: float, dt: float) -> Tensor:  # noqa: D102
        half = x + 0.5 * dt * velocity(x, t)
        return x + dt * velocity(half, t + 0.5 * dt)
