"""The test suite's process: one BLAS thread, as the CLI's entry point sets (hpt4m_app.threads), before numpy loads.

Importing hpt4m sets nothing; the suite's timings and the child interpreters it starts (which inherit the
environment) are as they were when the package set OPENBLAS_NUM_THREADS on import."""

from hpt4m_app.threads import limit_blas_threads

limit_blas_threads()
