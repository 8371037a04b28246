"""Controllers written in Python (docs/python.md#controllers-written-in-python).

A controller of your own is a subclass of :class:`auvtrack.Controller`::

    class Saturated(at.Controller):
        def __init__(self, params, gain):
            super().__init__(params, F_u_max=200.0, F_r_max=50.0)
            self.gain = gain

        def unlimited_forces(self, state, ref_point, controller_state=None):
            return (...F_u [N]..., ...F_r [N m]...)

or, for a stateless law given as a function, :class:`CustomController`. Either is
accepted wherever a controller is (``simulate``, ``Scenario``, ``Stepper``,
``compare``) and pickles when its class is importable and its attributes (or ``fn``)
pickle.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Tuple

from . import _core

__all__ = ["CustomController"]


class CustomController(_core.Controller):
    """A stateless controller given by a function: ``fn(state, ref_point) -> (F_u, F_r)``.

    ``CustomController(params, fn, F_u_max=None, F_r_max=None)``: ``params`` the
    controller's :class:`VehicleParams` (they build the reference; m11 < m22); ``fn``
    is called with the measured state (an array (x, y, psi, u, v, r)) and a
    :class:`ReferencePoint` (the time is ``ref_point.t``) and returns the forces
    before the limits, two finite numbers (F_u [N], F_r [N m]); ``F_u_max`` [N],
    ``F_r_max`` [N m]: actuator limits > 0 or None (unlimited), applied by
    :meth:`forces`. It pickles when ``fn`` does (a module-level function, not a lambda).
    """

    def __init__(
        self,
        params: _core.VehicleParams,
        fn: Callable[..., Any],
        F_u_max: Optional[float] = None,
        F_r_max: Optional[float] = None,
    ) -> None:
        if not callable(fn):
            raise ValueError(f"fn: must be callable (state, ref_point) -> (F_u, F_r), got {fn!r}")
        super().__init__(params, F_u_max=F_u_max, F_r_max=F_r_max)
        self._fn = fn

    @property
    def fn(self) -> Callable[..., Any]:
        """The function ``fn(state, ref_point) -> (F_u [N], F_r [N m])``."""
        return self._fn

    def unlimited_forces(
        self, state: Any, ref_point: _core.ReferencePoint, controller_state: Any = None
    ) -> Tuple[float, float]:
        """``fn(state, ref_point)``: the forces before the actuator limits."""
        return self._fn(state, ref_point)

    def __repr__(self) -> str:
        return (
            f"CustomController({self.params!r}, {self._fn!r}, "
            f"F_u_max={self.F_u_max!r}, F_r_max={self.F_r_max!r})"
        )
