"""The analysis core: pure functions of a design (seed §3–§4 and beyond).

Modules (import them directly; this package imports nothing heavy):

- :mod:`studio.analysis.bases` — the n-rotor allocation bases E (Eq 3.31, 4.13–4.15).
- :mod:`studio.analysis.decomposition` — A = diag(b)·E (Eq 3.30) and the four solutions.
- :mod:`studio.analysis.efficiency` — ε_z, ε_τ, ε_n, c_p and their curves (Eq 4.5–4.10, 4.16).
- :mod:`studio.analysis.compensation` — cross-span compensation and isoclines (Eq 4.17–4.18).
- :mod:`studio.analysis.polytopes` — the seed's force polygon and attitude polytope (Eq 4.8–4.15).
- :mod:`studio.analysis.wrench_set` — the attainable wrench set with 0 ≤ ω ≤ ω_max, in N and N·m.
- :mod:`studio.analysis.hull`, :mod:`studio.analysis.zonotope` — the pure geometry behind them.
- :mod:`studio.analysis.summary` — ``analyse(design)``: everything above, cached, and the report.
"""
