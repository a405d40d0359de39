"""Auto-tuning: search space, ask/tell samplers (MVMO, MVMO-SH, baselines) and a driver (SPEC §6).

Import the modules themselves (``tuner.samplers``, ``tuner.cost``, ...): the package re-exports
nothing, so a tuner worker, which needs ``tuner.backends`` and ``tuner.cost`` only, does not import
the samplers and their scipy.optimize / Optuna dependencies (~0.3 s of every worker start).
The one exception, ``tuner.minimize`` (:func:`tuner.minimizer.minimize`, scipy.optimize's shape), is
imported on first use.  The Optuna sampler is :class:`tuner.optuna.MVMOSampler`.
"""

from typing import Any


def __getattr__(name: str) -> Any:
    if name == "minimize":
        from tuner.minimizer import minimize

        return minimize
    raise AttributeError(f"module 'tuner' has no attribute {name!r}")
