"""The analysis core: pure functions of a design (seed §3–§4 and beyond).

Modules (import them directly; this package imports nothing heavy):

- :mod:`studio.analysis.bases` — the n-rotor allocation bases E (Eq 3.31, 4.13–4.15).
- :mod:`studio.analysis.decomposition` — A = diag(b)·E (Eq 3.30) and the four solutions.
- :mod:`studio.analysis.efficiency` — ε_z, ε_τ, ε_n, c_p and their curves (Eq 4.5–4.10, 4.16).
- :mod:`studio.analysis.compensation` — cross-span compensation and isoclines (Eq 4.17–4.18).
- :mod:`studio.analysis.polytopes`, :mod:`studio.analysis.wrench_set` — constraint spaces.
"""
