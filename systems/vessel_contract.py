"""The vessel signal contract: which ships a loop can have, and the check a user's ship passes.

A loop's ``vessel`` is a model of ``VESSEL_MODELS`` (the library's
ships, by name) or any continuous-time block of the user's whose inputs are
exactly ``VESSEL_INPUTS`` and whose outputs include
``VESSEL_OUTPUTS`` (``check_vessel``; ``build_loop(...,
vessel=block)``, ``docs/own_ship.md``). The loop builder
(``amsv_blocks.systems.loops``) takes its vessel from here, copied under the
name ``vessel`` with its parameter overrides.
"""

from __future__ import annotations

import importlib
import importlib.util

import control as ct
import numpy as np

__all__ = ["VESSEL_MODELS", "VESSEL_INPUTS", "VESSEL_OUTPUTS", "check_vessel"]

#: Vessel model name -> (module, factory): the ships the library has.
VESSEL_MODELS = {
    "supply": ("amsv_blocks.vessel", "vessel_block"),  # diagonal model (5)
    "supply-full": ("amsv_blocks.vessel_full", "vessel_full_block"),  # MSS supply.m full matrices
}

#: The vessel signal contract (``build_loop(vessel=...)``): its inputs, in
#: the units of ``amsv_blocks.vessel``, and the outputs the loop reads.
VESSEL_INPUTS = ("tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]")
VESSEL_OUTPUTS = ("x", "y", "psi", "u", "v", "r", "U", "beta")


def contract_vessel_model(model: str) -> tuple[str, str]:
    if model not in VESSEL_MODELS:
        raise ValueError(f"vessel model must be one of {tuple(VESSEL_MODELS)} or a block, got {model!r}")
    module, factory = VESSEL_MODELS[model]
    if importlib.util.find_spec(module) is None:
        raise ValueError(f"vessel model {model!r} needs the module {module}, which this installation lacks")
    return module, factory


def check_vessel(vessel) -> None:
    """Check that a block honours the vessel's signal contract.

    Parameters
    ----------
    vessel : control.InputOutputSystem
        A continuous-time system with the inputs ``VESSEL_INPUTS``
        (exactly those, any order) and at least the outputs
        ``VESSEL_OUTPUTS``.

    Raises
    ------
    ValueError
        Not a continuous-time input/output system, a missing input or
        output (named), or an input the loop would leave unconnected.
    """
    if not isinstance(vessel, ct.InputOutputSystem):
        raise ValueError(f"vessel must be a control.InputOutputSystem or a model name, got {type(vessel).__name__}")
    if not vessel.isctime():
        raise ValueError(f"vessel {vessel.name!r} must be a continuous-time system (dt = 0), got dt = {vessel.dt}")
    inputs, outputs = list(vessel.input_labels), list(vessel.output_labels)
    missing_in = [s for s in VESSEL_INPUTS if s not in inputs]
    missing_out = [s for s in VESSEL_OUTPUTS if s not in outputs]
    extra_in = [s for s in inputs if s not in VESSEL_INPUTS]
    if missing_in or missing_out:
        raise ValueError(
            f"vessel {vessel.name!r} lacks the signal(s) inputs {missing_in}, outputs {missing_out} of the "
            f"vessel contract (inputs {list(VESSEL_INPUTS)}, outputs {list(VESSEL_OUTPUTS)})"
        )
    if extra_in:
        raise ValueError(
            f"vessel {vessel.name!r} has input(s) {extra_in} that the loop would leave unconnected; "
            f"the contract's inputs are {list(VESSEL_INPUTS)}"
        )


def loop_vessel(vessel, overrides: dict):
    """The loop's vessel, named ``vessel``, with its parameter overrides."""
    if vessel is None or isinstance(vessel, str):
        module, factory = contract_vessel_model(vessel or "supply")
        return getattr(importlib.import_module(module), factory)(params=overrides or None, name="vessel")
    check_vessel(vessel)
    own = vessel.copy(name="vessel")
    if overrides:
        if hasattr(vessel, "validated_params"):  # a block of the factory: its own validator
            own.params = vessel.validated_params(overrides)
        else:  # a foreign block has no validator: at least finite numbers
            for key, value in overrides.items():
                arr = np.asarray(value)
                if arr.dtype.kind not in "biuf" or not np.all(np.isfinite(arr)):
                    raise ValueError(f"vessel {vessel.name!r}: parameter {key!r} must be a finite number, got {value!r}")
            own.params = {**vessel.params, **overrides}
    return own
