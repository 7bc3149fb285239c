"""The sweep engine: many designs at once (:mod:`studio.sweep.batch`, compiled kernel in
:mod:`studio.sweep.kernel`) and its parallel runner (:mod:`studio.sweep.runner`)."""
