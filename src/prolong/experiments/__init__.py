"""Reproduction experiments: one module per figure or table of Chapters 6-7.

Each module has ``ID`` (the dissertation's name), ``TITLE``, ``SECTION``, ``FULL`` and
``QUICK`` settings, ``run(config, rng) -> ExperimentResult`` and ``render(result, outdir)``;
:mod:`prolong.experiments.registry` lists them and :mod:`prolong.experiments.report`
writes the side-by-side report (``prolong reproduce``). :mod:`loads` and :mod:`faults`
are studies used by the report, the tests and ``prolong inject``.
"""
