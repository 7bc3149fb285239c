"""Flight controllers: backstepping (Eq 5.6–5.8, App. C), FULLY_ACT, cascaded STABILIZE, MRAC.

Configuration in :mod:`studio.control.controller`, compiled arithmetic in
:mod:`studio.control.kernel`. The mixer allocates through A⁺ (``studio.allocation``)
and clips squared speeds to [0, ω_max²], reporting saturation.
"""

from __future__ import annotations

from studio.control.controller import (
    GAIN_LAYOUT,
    MODES,
    Controller,
    ControllerConfig,
    default_mode,
    gain_vector,
)

__all__ = ["GAIN_LAYOUT", "MODES", "Controller", "ControllerConfig", "default_mode",
           "gain_vector"]
