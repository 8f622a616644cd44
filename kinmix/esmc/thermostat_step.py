"""A thermostat's velocity update inside the ESMC time step: the compiled function the kernel calls.

A thermostat that drives a simulation hands the kernel one compiled function of
the signature :data:`STEP_SIGNATURE` (a ``numba.cfunc``: the kernel takes it as a
first-class function, so the kernel is compiled and cached once for every
thermostat) and its parameters as a float64 array.  The kernel calls it twice in
each time step (the step of :mod:`kinmix.esmc.kernel`):

``stage = 0``
    at the start of the step, before its energy ``E_start`` is measured;
``stage = 1``
    after the second half of the streaming (step 5 of the kernel's docstring), with
    ``energy = [E_start, E_after, loss, injected]`` filled in: the kinetic energy at
    the start of the step, after the streaming, and the step's inelastic loss.

Its arguments: ``stage, v, frame, moments, masses, counts, rng, dt, params, energy``
(the replica's arrays as in :func:`kinmix.esmc.kernel.run_steps`; ``rng`` the
replica's own xoshiro256++ stream).  It may change the velocities only through
``v``, ``frame = [c, b]`` (physical ``V = c (I - b e_x e_y^T) v``) and must then
keep ``moments[s] = sum_(k in s) m_s v_k v_k^T`` exact; it adds the kinetic energy
it put in to ``energy[3]``.  It returns ``STATUS_OK`` (0) or one of the kernel's
``STATUS_*`` codes, which stops the run.  A stage that does nothing returns at once:
the Gaussian family rescales at stage 1 only, so its chain is bitwise the one of
the kernel before thermostats became functions.

No thermostat is imported here: :func:`compiled_step` checks what a plugin gives.
"""

from __future__ import annotations

import math

import numpy as np
from numba import cfunc, types

from kinmix.errors import PluginError

#: ``stage, v, frame, moments, masses, counts, rng, dt, params, energy -> status``
STEP_SIGNATURE = types.int64(
    types.int64,
    types.float64[:, ::1],
    types.float64[::1],
    types.float64[:, :, ::1],
    types.float64[::1],
    types.int64[::1],
    types.uint64[::1],
    types.float64,
    types.float64[::1],
    types.float64[::1],
)

#: the slots of the ``energy`` array
E_START, E_AFTER, LOSS, INJECTED = range(4)

#: the kernel's status codes (kinmix.esmc.kernel), repeated so that a step needs no kernel import
STATUS_OK = 0  #: the step (and a kernel run) went well
STATUS_BAD_TARGET = 2  #: a thermostat target energy non-finite or <= 0
STATUS_BAD_FRAME = 3  #: the frame scalar c or b non-finite (or c <= 0) after the thermostat


@cfunc(STEP_SIGNATURE, cache=True)
def rescaling_step(stage, v, frame, moments, masses, counts, rng, dt, params, energy):
    """The Gaussian family (eq. 5.0): ``V -> lambda V`` with ``lambda = sqrt(E_target/E_after)``,
    ``E_target = E_after + w_loss loss - w_heat (E_after + loss - E_start)``, ``params = [w_loss, w_heat]``.

    ``(1, 0)`` restores the step's inelastic loss (errata item 7), ``(1, 1)`` also removes the viscous
    heating (the steady protocol), ``(0, 0)`` does nothing.  Operation for operation the kernel's own
    step 5 before it called a function, so the chain is bitwise unchanged.
    """
    if stage != 1:
        return STATUS_OK
    e_start = energy[0]
    e_after = energy[1]
    loss = energy[2]
    e_target = e_after + params[0] * loss - params[1] * (e_after + loss - e_start)
    if not (np.isfinite(e_target) and e_target > 0.0):
        return STATUS_BAD_TARGET
    lam = math.sqrt(e_target / e_after)
    c = frame[0] * lam
    frame[0] = c
    energy[3] += e_target - e_after
    if not (np.isfinite(c) and c > 0.0 and np.isfinite(frame[1])):
        return STATUS_BAD_FRAME
    return STATUS_OK


def rescaling(w_loss: float, w_heat: float):
    """``(rescaling_step, [w_loss, w_heat])``: the Gaussian family's step and parameters."""
    return rescaling_step, np.array([float(w_loss), float(w_heat)], dtype=np.float64)


def compiled_step(plugin, step, params):
    """``(step, params)`` as the kernel takes them, or a :class:`~kinmix.errors.PluginError`
    naming ``plugin``: ``step`` a ``numba.cfunc`` of :data:`STEP_SIGNATURE`, ``params`` finite
    numbers (a float64 array)."""
    name = getattr(plugin, "name", type(plugin).__name__)
    from numba import typeof  # numba loads when a step is checked for a run, not on import

    try:
        kind = typeof(step)
    except Exception as exc:  # noqa: BLE001 - anything numba cannot type is not a step
        raise PluginError(f"thermostat {name!r}: its simulation step is not a compiled function ({exc})") from None
    if kind != types.FunctionType(STEP_SIGNATURE):
        raise PluginError(
            f"thermostat {name!r}: its simulation step is {kind}, not a numba.cfunc of the signature "
            f"kinmix.esmc.thermostat_step.STEP_SIGNATURE"
        )
    try:
        values = np.ascontiguousarray(np.asarray(params, dtype=np.float64).reshape(-1))
    except (TypeError, ValueError):
        raise PluginError(f"thermostat {name!r}: its step parameters {params!r:.60} are not numbers") from None
    if values.size == 0:
        values = np.zeros(1)
    if not np.all(np.isfinite(values)):
        raise PluginError(f"thermostat {name!r}: its step parameters {values.tolist()} are not all finite")
    return step, values
