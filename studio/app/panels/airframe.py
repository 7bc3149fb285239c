"""The 3D airframe: hub, arms, motors tilted per rotor frame, propeller discs coloured by
spin with a curved arrow, thrust-axis arrows, rotor numbers and the body frame.

Scene tree (all per client)::

    /airframe/body_frame            FLU body frame (x red = forward, y green, z blue)
    /airframe/hub
    /airframe/arm_i                 tube from the hub to rotor i (scaled by L/2)
    /airframe/rotor_i               frame B_R_M of rotor i at its position
    /airframe/rotor_i/{motor,disc,spin,thrust,label}

A change of β or L only moves ``rotor_i`` frames (and scales arms and discs);
meshes are re-sent only when the rotor count changes (and the spin arrows when
a spin changes).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import viser.transforms as vtf

from studio.app import meshes, notes
from studio.design import Design
from studio.geometry import RotorGeometry, rotor_geometry

if TYPE_CHECKING:
    from studio.app.session import Session

THRUST_ARROW_M = 0.22
"""Drawn length of each thrust-axis arrow (m)."""


def legend_html() -> str:
    """Colour legend of the spin directions (shown next to the scene)."""
    def swatch(rgb: tuple[int, int, int]) -> str:
        return (f"<span style='display:inline-block;width:0.9em;height:0.9em;border-radius:50%;"
                f"background:rgb{rgb};vertical-align:middle;margin-right:0.3em'></span>")

    return (
        "<div style='font-size:0.85em;padding:0 0.6em'>"
        f"{swatch(meshes.CCW_RGB)}<b>counter-clockwise ↺</b> seen from above the rotor "
        "(q<sub>i</sub> = −1)<br>"
        f"{swatch(meshes.CW_RGB)}<b>clockwise ↻</b> (q<sub>i</sub> = +1)<br>"
        "<span style='color:#666'>The curved arrow on each disc points the way the propeller "
        "turns; the straight arrow is its thrust axis.</span></div>"
    )


def _wxyz(rotation: np.ndarray) -> np.ndarray:
    return vtf.SO3.from_matrix(rotation).wxyz


class AirframePanel:
    """The airframe in the 3D scene plus its legend and display options."""

    def __init__(self) -> None:
        self._n = 0
        self._rotors: list[dict[str, Any]] = []
        self._arms: list[Any] = []
        self._spins: tuple[int, ...] = ()
        self._span = -1.0
        self._positions: np.ndarray | None = None

    def build(self, session: Session) -> None:
        scene = session.scene
        scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.25,
                       position=(0.0, 0.0, -0.45))
        scene.add_frame("/airframe", show_axes=False)
        scene.add_frame("/airframe/body_frame", axes_length=0.16, axes_radius=0.006)
        scene.add_label("/airframe/body_frame/front", "x (front)", position=(0.2, 0.0, 0.0),
                        font_screen_scale=0.8)
        hub = meshes.hub()
        scene.add_mesh_simple("/airframe/hub", hub.vertices, hub.faces, color=(70, 70, 78))
        with session.tab("Scene"):
            session.gui.add_html(legend_html())
            self.show_labels = session.gui.add_checkbox("Rotor numbers", True)
            self.show_thrust = session.gui.add_checkbox("Thrust axes", True)
            self.show_labels.on_update(session.guarded(lambda _e: self._toggle()))
            self.show_thrust.on_update(session.guarded(lambda _e: self._toggle()))
            session.gui.add_markdown(notes.AIRFRAME)

    def _toggle(self) -> None:
        for rotor in self._rotors:
            rotor["label"].visible = self.show_labels.value
            rotor["thrust"].visible = self.show_thrust.value

    def _rebuild(self, session: Session, geometry: RotorGeometry) -> None:
        scene = session.scene
        for rotor in self._rotors:
            rotor["frame"].remove()
        for arm in self._arms:
            arm.remove()
        self._rotors, self._arms, self._spins = [], [], ()
        motor, disc, tube = meshes.motor(), meshes.prop_disc(), meshes.arm_tube()
        for i in range(geometry.rotor_count):
            base = f"/airframe/rotor_{i + 1}"
            arm = scene.add_mesh_simple(f"/airframe/arm_{i + 1}", tube.vertices, tube.faces,
                                        color=(95, 95, 105))
            frame = scene.add_frame(base, show_axes=False)
            rotor = {
                "frame": frame,
                "motor": scene.add_mesh_simple(f"{base}/motor", motor.vertices, motor.faces,
                                               color=(40, 40, 40)),
                "disc": scene.add_mesh_simple(f"{base}/disc", disc.vertices, disc.faces,
                                              color=(200, 200, 200), opacity=0.45,
                                              cast_shadow=False),
                "spin": None,
                "thrust": scene.add_arrows(
                    f"{base}/thrust", np.array([[[0.0, 0.0, 0.02], [0.0, 0.0, THRUST_ARROW_M]]]),
                    (220, 30, 30), shaft_radius=0.006, head_radius=0.016, head_length=0.04,
                    visible=self.show_thrust.value),
                "label": scene.add_label(f"{base}/label", str(i + 1),
                                         position=(0.0, 0.0, THRUST_ARROW_M + 0.04),
                                         visible=self.show_labels.value),
            }
            self._arms.append(arm)
            self._rotors.append(rotor)
        self._n = geometry.rotor_count
        self._span = -1.0
        self._positions = None

    def derive(self, design: Design) -> None:
        """Rotor frames and propeller size of ``design``; raises if they cannot be derived."""
        geometry = rotor_geometry(design)
        meshes.prop_scale(design.airframe.cross_span_m, geometry.rotor_count)

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        geometry = rotor_geometry(design)
        if geometry.rotor_count != self._n:
            self._rebuild(session, geometry)
        n = geometry.rotor_count
        span = design.airframe.cross_span_m
        prop_scale = meshes.prop_scale(span, n)
        positions = geometry.positions_m
        moved = self._positions is None or not np.array_equal(positions, self._positions)
        for i, rotor in enumerate(self._rotors):
            rotor["frame"].wxyz = _wxyz(geometry.rotations[i])
            if moved:
                rotor["frame"].position = positions[i]
        if moved:
            radius = span / 2
            for i, arm in enumerate(self._arms):
                if self._positions is None:  # γ_i depends on n only
                    arm.wxyz = vtf.SO3.from_z_radians(float(geometry.gamma_rad[i])).wxyz
                arm.scale = (max(radius - 0.02, 0.01), 1.0, 1.0)
            for rotor in self._rotors:
                rotor["disc"].scale = (prop_scale, prop_scale, 1.0)
            self._positions = np.array(positions)
        spins = tuple(int(q) for q in geometry.spin)
        if spins != self._spins or moved:
            for i, rotor in enumerate(self._rotors):
                q = spins[i]
                if self._spins and i < len(self._spins) and self._spins[i] == q \
                        and rotor["spin"] is not None:
                    rotor["spin"].scale = prop_scale
                    continue
                arrow = meshes.spin_arrow(q)
                if rotor["spin"] is not None:
                    rotor["spin"].remove()
                rotor["spin"] = session.scene.add_mesh_simple(
                    f"/airframe/rotor_{i + 1}/spin", arrow.vertices, arrow.faces,
                    color=meshes.spin_rgb(q), scale=prop_scale)
                rotor["disc"].color = meshes.spin_rgb(q)
            self._spins = spins
