"""Discrete-time controllers as CasADi Functions (BSTDNDO, pressure regulator, ADS, SMC)."""
