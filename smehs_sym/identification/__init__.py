"""Parameter identification from rig logs, with confidence.

``fit.identify(logs, fit=[...], start=rig)`` fits chosen :class:`RigParameters` fields
to logged commands and measurements and returns an ``IdentificationResult`` (frozen
dataclass) with standard errors, intervals, correlations, s², residuals and the
combinations the data cannot separate. One module per job:

* :mod:`.logs` — reading and checking logs (the simulator's CSV format), ``LogError``;
* :mod:`.request` — the checks of a request and its defaults (noise levels, step);
* :mod:`.shooting` — the NLP: multiple shooting on the plant's RK4 step, Ipopt with a
  Gauss–Newton Hessian;
* :mod:`.trajectory` — start of the shooting nodes, single-shooting runs, the
  integrator check;
* :mod:`.sensitivity`, :mod:`.covariance` — the residual Jacobian along a trajectory and
  the covariance analysis;
* :mod:`.fit` — :func:`~.fit.identify`; :mod:`.result` — what it returns;
* :mod:`.excitation` — ``suggest_experiment``: a closed-loop experiment within the rig's
  limits that makes the chosen parameters identifiable, with its predicted confidence.

``smehs_sym.presentation.identification`` formats and plots the results; ``smehs-sym
identify`` is the command (docs/identification.md).
"""
