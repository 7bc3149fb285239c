"""The 3D airframe: hub, arms, motors tilted per rotor frame, propeller discs coloured by
spin with a curved arrow, thrust-axis arrows, rotor numbers and the body frame.

Scene tree (all per client)::

    /airframe/body_frame            FLU body frame (x red = forward, y green, z blue)
    /airframe/hub
    /airframe/arm_i                 tube from the hub to rotor i (scaled by L/2)
    /airframe/rotor_i               frame B_R_M of rotor i at its position
    /airframe/rotor_i/{motor,disc,spin,thrust}
    /airframe/label_i               motor number and spin (↻ CW, ↺ CCW, seen from the
                                    thrust side), radially outside its disc
                                    (:func:`studio.app.layout.rotor_label_positions`)
    /airframe/reference_a           the pinned design A's arms, propeller rims and thrust
                                    axes as dark grey lines (sent once per pin)

A change of β or L only moves ``rotor_i`` frames (and scales arms and discs);
meshes are re-sent only when the rotor count changes (and the spin arrows when
a spin changes).
"""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import viser.transforms as vtf
from scipy.spatial.transform import Rotation

from studio.analysis.props import prop_diameter_m
from studio.app import layout, meshes, notes
from studio.design import Design
from studio.geometry import RotorGeometry, rotor_geometry

if TYPE_CHECKING:
    from studio.app.session import Session

AMBIENT_LIGHT = 1.0
"""Intensity of the ambient light added to the scene. viser's default lights are two
directional lights (from above and, dimmer, from below) and no ambient term, so a surface
seen edge-on to them (a disc tilted to β = 80°) was lit at ~20 % and its spin colour turned
grey; the ambient term keeps every disc's colour at every tilt."""
THRUST_ARROW_M = layout.THRUST_ARROW_M
"""Drawn length of each thrust-axis arrow (m)."""
AUTO_FRAME_S = 15.0
"""For this long after the first redraw the initial view follows the canvas size the
browser reports (s)."""
GHOST_RGB = (55, 55, 55)
"""Colour of the pinned design A's ghost airframe (outlines: arms, propeller rims, thrust
axes)."""
GHOST_THICKNESS_PX = 2.0
"""Line thickness of the ghost airframe (screen pixels, so it reads at any zoom)."""
VIEW_BUTTONS = ("Top", "Front", "Side", "Isometric")
"""Camera presets offered in the Scene tab (see :data:`studio.app.layout.VIEW_DIRECTIONS`)."""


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


def _wxyz_all(rotations: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) of (n, 3, 3) rotation matrices, in one call."""
    return Rotation.from_matrix(rotations).as_quat(scalar_first=True)


class AirframePanel:
    """The airframe in the 3D scene plus its legend and display options."""

    def __init__(self) -> None:
        self._n = 0
        self._rotors: list[dict[str, Any]] = []
        self._arms: list[Any] = []
        self._spins: tuple[int, ...] = ()
        self._span = -1.0
        self._positions: np.ndarray | None = None
        self._rotations: np.ndarray | None = None
        self._free = False
        self._labels: tuple[str, ...] = ()
        self._prop_scale = -1.0
        self._label_key: tuple[float, ...] | None = None
        self._label_at: np.ndarray | None = None
        self._session: Session | None = None
        self._framed_once = False
        self._auto: tuple[tuple[int, int], float] | None = None
        self._view_lock = threading.RLock()
        self.ambient: Any = None
        """The scene's ambient light (see :data:`AMBIENT_LIGHT`)."""
        self.ghost: Any = None
        """The pinned design A's ghost airframe node (``None``: nothing pinned)."""
        self._ghost_of: Design | None = None

    def build(self, session: Session) -> None:
        scene = session.scene
        scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.25,
                       position=(0.0, 0.0, -0.45))
        self.ambient = scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_LIGHT)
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
            self.show_ghost = session.gui.add_checkbox(
                "Ghost of A", True, hint="While a design A is pinned (Compare two designs), draw "
                "its arms, propeller rims and thrust axes as a dark grey outline")
            self.show_ghost.on_update(session.guarded(lambda _e: self._toggle()))
            self.views = session.gui.add_button_group("View", VIEW_BUTTONS)
            self.views.on_click(session.guarded(lambda e: self.set_view(session, e.target.value)))
            self.reset_view = session.gui.add_button(
                "Reset view", hint="Back to the initial view, framing the airframe and both "
                "polytopes")
            self.reset_view.on_click(session.guarded(lambda _e: self.set_view(session, "Reset")))
            session.gui.add_markdown(notes.AIRFRAME)
        self._session = session
        client = getattr(session, "client", None)  # (test doubles may have none)
        on_camera = None if client is None else getattr(client.camera, "on_update", None)
        if on_camera is not None:
            on_camera(self._first_camera_report)

    def _first_camera_report(self, _camera: Any) -> None:
        """Frame the initial view again when the browser reports a canvas size other than the
        one it was framed for (the first redraw may come before any report, and the canvas
        narrows once the side panels dock) — only in the first :data:`AUTO_FRAME_S` seconds
        and until the user picks a view."""
        session = self._session
        if self._auto is None or session is None:
            return
        with session.client.atomic(), self._view_lock:  # not interleaved with a preset
            auto = self._auto
            if auto is None:
                return
            if time.monotonic() - auto[1] > AUTO_FRAME_S:
                self._auto = None
                return
            canvas = self._canvas(session)
            if canvas == auto[0]:
                return
            self._set_view(session, "Reset")
            self._auto = (canvas, auto[1])
        session.client.flush()

    def apply_view(self, session: Session, options: dict[str, Any]) -> None:
        """Lesson view options this panel owns: ``rotor_numbers`` and ``thrust_axes``."""
        if "rotor_numbers" in options:
            self.show_labels.value = bool(options["rotor_numbers"])
        if "thrust_axes" in options:
            self.show_thrust.value = bool(options["thrust_axes"])
        if "rotor_numbers" in options or "thrust_axes" in options:
            self._toggle()

    def _toggle(self) -> None:
        for rotor in self._rotors:
            rotor["label"].visible = self.show_labels.value
            rotor["thrust"].visible = self.show_thrust.value
        if self.ghost is not None:
            self.ghost.visible = self.show_ghost.value

    def _show_ghost(self, session: Session, reference: Design | None) -> None:
        """Draw the pinned design's airframe (once per pin) or remove it."""
        if reference == self._ghost_of:
            return
        self._ghost_of = reference
        if self.ghost is not None:
            self.ghost.remove()
            self.ghost = None
        if reference is not None:
            self.ghost = session.scene.add_line_segments(
                "/airframe/reference_a", meshes.airframe_outline(reference), GHOST_RGB,
                thickness=GHOST_THICKNESS_PX, thickness_units="screen",
                visible=self.show_ghost.value)

    def set_view(self, session: Session, name: str, *, send: bool = True) -> layout.CameraView:
        """Move this tab's camera to preset ``name`` (a key of
        :data:`studio.app.layout.VIEW_DIRECTIONS`), framing the airframe and the polytopes
        (``send=False``: inside a redraw, which sends everything at its end)."""
        if not send:
            with self._view_lock:
                return self._set_view(session, name)
        with session.client.atomic(), self._view_lock:  # (lock order: atomic, then view)
            view = self._set_view(session, name)
        session.client.flush()
        return view

    def _set_view(self, session: Session, name: str) -> layout.CameraView:
        design = session.state.shown or session.design
        framed = scene_framed_box(session, design)
        camera = session.client.camera
        try:
            fov = float(camera.fov)
        except AssertionError:  # the browser has not reported its camera yet
            fov = layout.DEFAULT_FOV_RAD
        canvas = self._canvas(session)
        view = layout.camera_view(name, framed, fov_rad=fov, canvas_px=canvas)
        self._auto = None  # a preset the user asked for; only the initial view is re-framed
        self._aim(camera, view)
        return view

    @staticmethod
    def _canvas(session: Session) -> tuple[int, int]:
        """The canvas size the browser reported (px), or the assumed default."""
        camera = session.client.camera
        try:
            canvas = (int(camera.image_width), int(camera.image_height))
        except AssertionError:
            return layout.DEFAULT_CANVAS_PX
        return canvas if canvas[0] > 0 and canvas[1] > 0 else layout.DEFAULT_CANVAS_PX

    @staticmethod
    def _aim(camera: Any, view: layout.CameraView) -> None:
        camera.up_direction = view.up
        camera.position = view.position
        camera.look_at = view.look_at

    def _place_labels(self, design: Design, geometry: RotorGeometry) -> None:
        radius = layout.disc_radius_m(design)
        axes = geometry.rotations[:, :, 2]
        key = (radius, *geometry.positions_m.ravel().tolist(), *axes.ravel().tolist())
        if key == self._label_key:
            return
        self._label_key = key
        at_all = layout.rotor_label_positions(geometry.positions_m, radius, axes)
        before = self._label_at
        for i, (rotor, at) in enumerate(zip(self._rotors, at_all, strict=True)):
            if before is None or float(np.max(np.abs(before[i] - at))) > 1e-9:
                rotor["label"].position = at
        self._label_at = at_all

    def _rebuild(self, session: Session, geometry: RotorGeometry) -> None:
        scene = session.scene
        for rotor in self._rotors:
            rotor["frame"].remove()
            rotor["label"].remove()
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
                "label": scene.add_label(f"/airframe/label_{i + 1}", rotor_label(geometry, i),
                                         anchor="center-center",
                                         visible=self.show_labels.value),
            }
            self._arms.append(arm)
            self._rotors.append(rotor)
        self._n = geometry.rotor_count
        self._span = -1.0
        self._positions = None
        self._rotations = None
        self._labels = tuple(rotor_label(geometry, i) for i in range(geometry.rotor_count))
        self._label_key = None
        self._label_at = None

    def derive(self, design: Design) -> None:
        """Rotor frames and propeller size of ``design``; raises if they cannot be derived."""
        rotor_geometry(design)
        meshes.disc_scale(prop_diameter_m(design))

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        geometry = rotor_geometry(design)
        if geometry.rotor_count != self._n:
            self._rebuild(session, geometry)
        prop_scale = meshes.disc_scale(prop_diameter_m(design))  # true size, never shrunk
        resized = prop_scale != self._prop_scale
        self._prop_scale = prop_scale
        positions = geometry.positions_m
        moved = self._positions is None or not np.array_equal(positions, self._positions)
        turned = self._rotations is None or not np.array_equal(geometry.rotations,
                                                                 self._rotations)
        wxyz = _wxyz_all(geometry.rotations) if turned else None
        for i, rotor in enumerate(self._rotors):
            if wxyz is not None:
                rotor["frame"].wxyz = wxyz[i]
            if moved:
                rotor["frame"].position = positions[i]
        if turned:
            self._rotations = np.array(geometry.rotations)
        if moved and not design.free:
            radius = design.airframe.cross_span_m / 2
            for i, arm in enumerate(self._arms):
                if self._positions is None or self._free:  # γ_i depends on n only
                    arm.wxyz = vtf.SO3.from_z_radians(float(geometry.gamma_rad[i])).wxyz
                arm.scale = (max(radius - 0.02, 0.01), 1.0, 1.0)
        elif moved:  # a free layout: each arm from the hub to its rotor, in 3D
            for i, arm in enumerate(self._arms):
                arm.wxyz, length = _arm_pose(positions[i])
                arm.scale = (max(length - 0.02, 0.01), 1.0, 1.0)
        if moved:
            self._positions = np.array(positions)
        self._free = design.free
        labels = tuple(rotor_label(geometry, i) for i in range(geometry.rotor_count))
        if labels != self._labels:
            for rotor, text in zip(self._rotors, labels, strict=True):
                if rotor["label"].text != text:
                    rotor["label"].text = text
            self._labels = labels
        if moved or resized:
            for rotor in self._rotors:
                rotor["disc"].scale = (prop_scale, prop_scale, 1.0)
        self._place_labels(design, geometry)
        spins = tuple(int(q) for q in geometry.spin)
        if spins != self._spins or moved or resized:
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
        self._show_ghost(session, getattr(session, "reference", None))
        if not self._framed_once and hasattr(session, "client"):  # the first drawing frames
            self._framed_once = True  # the scene; later ones keep the user's view
            start = getattr(session, "start", None)
            if start is None or start.lesson is None:  # (a lesson link's step sets its view)
                self.set_view(session, "Reset", send=False)
                self._auto = (self._canvas(session), time.monotonic())


def rotor_label(geometry: RotorGeometry, i: int) -> str:
    """The label of rotor ``i`` (0-based): its firmware motor number and spin (↻ CW, ↺ CCW)."""
    return f"{int(geometry.motor_number[i])} {'↻' if geometry.spin[i] > 0 else '↺'}"


def _arm_pose(position: np.ndarray) -> tuple[np.ndarray, float]:
    """(wxyz, length) of an arm tube (drawn along +x) from the hub to ``position``."""
    length = float(np.linalg.norm(position))
    if length < 1e-9:
        return np.array([1.0, 0.0, 0.0, 0.0]), 0.0
    u = np.asarray(position, dtype=float) / length
    yaw = float(np.arctan2(u[1], u[0]))
    pitch = float(-np.arcsin(np.clip(u[2], -1.0, 1.0)))
    return (vtf.SO3.from_z_radians(yaw) @ vtf.SO3.from_y_radians(pitch)).wxyz, length


def scene_framed_box(session: Session, design: Design) -> np.ndarray:
    """What the camera presets frame ((k, 3) points, m): the layout the Constraints panel last
    placed (airframe and both polytopes), or the layout of ``design`` without a force set."""
    for panel in session.panels:
        placed = getattr(panel, "layout", None)
        if isinstance(placed, layout.SceneLayout):
            return placed.framed_points
    return layout.scene_layout(design, None).framed_points
