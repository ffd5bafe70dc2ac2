"""Benchmarks of jumpbot-pin: the cost of dynamic models (the paper's Fig. 3 again), their growth with the
number of degrees of freedom, and the cost of the project's API, simulation and control loop.

Run them all with ``python -m benchmarks`` (``--quick`` for a few-second smoke run, ``--only NAME``).
"""
