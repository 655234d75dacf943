"""How fast smehs-sym is against what a user would otherwise write, side by side.

One module per case (``simulation``, ``damping``, ``controller_step``, ``memory``,
``identification``), the harness they share (timing, figures, the same-answer checks,
formats), the plain numpy/scipy baseline (``baseline_numpy``, benchmark-only: a hand
transcription of the plant, checked against the model before anything is timed) and the
C drivers in ``drivers/``. :mod:`smehs_sym.benchmarks.suite` runs them; ``smehs-sym
bench`` (``make bench``) prints the result.
"""
