"""The work behind the Simulate panel (:mod:`studio.app.panels.simulate`): a scenario run
on a thread of its own (:class:`SimulationJob`) and the translucent vehicle that plays the
flight back in the 3D scene (:class:`PlaybackVehicle`)."""

from __future__ import annotations

import threading
import traceback
from typing import Any

import numpy as np
from numpy.typing import NDArray

from studio.analysis.props import prop_diameter_m
from studio.app import meshes
from studio.design import Design
from studio.geometry import rotor_geometry
from studio.scenarios import ScenarioError, ScenarioResult, run_scenario

Mat = NDArray[np.float64]

GHOST_RGB = (40, 170, 90)
"""Colour of the translucent playback vehicle's hub (and of the flown path)."""


class Cancelled(Exception):
    """Raised inside a running simulation when its job is cancelled."""


class SimulationJob:
    """One scenario run on a daemon thread; poll :attr:`progress`, :attr:`result`, :attr:`error`."""

    def __init__(self, design: Design, scenario: str, duration_s: float | None) -> None:
        self.design = design
        self.scenario = scenario
        self.duration_s = duration_s
        self.progress = 0.0
        """Fraction of the run simulated so far."""
        self.result: ScenarioResult | None = None
        """The result once finished."""
        self.error: str | None = None
        """Why the run could not start or stopped (cancelled, refused by the scenario)."""
        self.done = threading.Event()
        """Set when the thread has finished (result or error)."""
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name="simulate")

    def start(self) -> SimulationJob:
        """Start the thread; returns ``self``."""
        self._thread.start()
        return self

    def cancel(self) -> None:
        """Ask the run to stop at its next progress report."""
        self._cancel.set()

    def _report(self, fraction: float) -> None:
        self.progress = fraction
        if self._cancel.is_set():
            raise Cancelled

    def _run(self) -> None:
        try:
            self.result = run_scenario(self.design, self.scenario, duration_s=self.duration_s,
                                       progress=self._report)
            self.progress = 1.0
        except Cancelled:
            self.error = "cancelled"
        except ScenarioError as exc:
            self.error = str(exc)
        except Exception as exc:  # shown in the page, never kills the server
            traceback.print_exc()
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self.done.set()


class PlaybackVehicle:
    """The translucent vehicle of the playback, created on first use, then edited in place.

    Nothing is added to the scene until :meth:`draw` is first called; later calls only
    assign poses, colours and scales to the existing nodes (viser skips unchanged values)
    and add or remove rotor nodes only when the rotor count differs.
    """

    def __init__(self, scene: Any) -> None:
        self._scene = scene
        self.root: Any = None
        """``/simulate/vehicle`` frame once drawn (``None`` before)."""
        self.rotors: list[Any] = []
        """Rotor frames ``/simulate/vehicle/rotor_i``."""
        self._discs: list[Any] = []
        self._design: Design | None = None
        self._lock = threading.RLock()

    @property
    def drawn(self) -> bool:
        """True once the vehicle's nodes exist."""
        return self.root is not None

    def draw(self, design: Design) -> None:
        """Give the vehicle the rotor geometry of ``design`` (creating nodes on first use)."""
        with self._lock:
            if design == self._design:
                return
            self._design = design
            scene = self._scene
            if self.root is None:
                self.root = scene.add_frame("/simulate/vehicle", show_axes=True,
                                            axes_length=0.12, axes_radius=0.005, visible=False)
                hub = meshes.hub()
                scene.add_mesh_simple("/simulate/vehicle/hub", hub.vertices, hub.faces,
                                      color=GHOST_RGB, opacity=0.6)
            geo = rotor_geometry(design)
            n = geo.rotor_count
            while len(self.rotors) > n:
                self._discs.pop().remove()
                self.rotors.pop().remove()
            disc = meshes.prop_disc()
            for i in range(len(self.rotors), n):
                base = f"/simulate/vehicle/rotor_{i + 1}"
                self.rotors.append(scene.add_frame(base, show_axes=False))
                self._discs.append(scene.add_mesh_simple(
                    f"{base}/disc", disc.vertices, disc.faces,
                    color=meshes.spin_rgb(int(geo.spin[i])), opacity=0.45))
            scale = meshes.disc_scale(prop_diameter_m(design))
            for i in range(n):
                self.rotors[i].position = geo.positions_m[i]
                self.rotors[i].wxyz = _wxyz(geo.rotations[i])
                self._discs[i].color = meshes.spin_rgb(int(geo.spin[i]))
                self._discs[i].scale = (scale, scale, 1.0)

    def place(self, position: Mat, wxyz: Mat) -> None:
        """Move the (drawn) vehicle to ``position`` (3,) m with attitude ``wxyz`` (4,)."""
        with self._lock:
            if self.root is not None:
                self.root.position = position
                self.root.wxyz = wxyz

    @property
    def visible(self) -> bool:
        """Whether the vehicle is shown."""
        return self.root is not None and bool(self.root.visible)

    @visible.setter
    def visible(self, visible: bool) -> None:
        with self._lock:
            if self.root is not None:
                self.root.visible = visible


def _wxyz(rotation: Mat) -> tuple[float, float, float, float]:
    import viser.transforms as vtf

    return tuple(float(v) for v in vtf.SO3.from_matrix(rotation).wxyz)  # type: ignore[return-value]
