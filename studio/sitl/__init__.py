"""ArduPilot SITL: a frame model for its built-in multicopter and a JSON physics bridge.

* :mod:`studio.sitl.frame_model` — ``<name>-sitl.json`` for ``arducopter --model hexa:...``;
* :mod:`studio.sitl.sitl_model` — SITL's motor model re-implemented (export validation);
* :mod:`studio.sitl.protocol` — the JSON interface's servo packets and state lines;
* :mod:`studio.sitl.bridge` — ``studio sitl``: the studio's plant as SITL's physics backend.
"""

from __future__ import annotations
