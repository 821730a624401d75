"""Benchmarks: numbers to report, never timed assertions.

``python -m scenarios.benchmarks [--quick] [--out DIR] [--sections ...]`` runs them all
(:mod:`scenarios.benchmarks.__main__`; the sections and :func:`~scenarios.benchmarks.suite.run`
in :mod:`scenarios.benchmarks.suite`). Each topic module offers
``run(quick: bool = False) -> dict``; some also a ``python -m`` entry that prints a table (e.g.
``python -m scenarios.benchmarks.registration``). This ``__init__`` imports nothing, so a topic
command loads only what it measures.
"""

__all__: list[str] = []
