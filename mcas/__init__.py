"""Motion cueing algorithms, tracks, plant and criteria inputs (the lowest layer of mcatune)."""

from mcas.blas import limit_blas_threads

limit_blas_threads()
