"""Design optimisation: ``SPEC.toml`` (:mod:`studio.optimize.spec`), the search
(:mod:`studio.optimize.search`, :mod:`studio.optimize.result`) and the output folder
(:mod:`studio.optimize.output`) behind ``studio optimize``."""
