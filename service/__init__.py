"""The faces of mcatune: CLI, REST API, dashboard.

``mcas`` is imported first so that every process started here (``mcatune``, the API server, the
workers) runs its BLAS on one thread, set before numpy loads it (:mod:`mcas.blas`)."""

import mcas  # noqa: F401
