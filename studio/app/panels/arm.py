"""The manipulator arm under the body, from the design's ``[manipulator]`` table.

Forward kinematics come from :func:`studio.manipulator.link_frames` (the seed's
modified-DH Table 5.1); joint sliders edit ``[manipulator] joint_positions_deg``
through the session, so the pose is part of the design (undo, download, exports).
Links are drawn as a polyline through the frame origins, servo bodies as boxes
at the joint frames, and the tool frame as axes. A design without an arm shows
a button that adds the seed's arm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import viser.transforms as vtf

from studio.app import meshes, notes
from studio.design import Design, with_changes

if TYPE_CHECKING:
    from studio.app.session import Session


def _manipulator_api() -> Any:
    import studio.manipulator as manipulator

    return manipulator


class ArmPanel:
    """The arm in the 3D scene and its joint sliders."""

    def __init__(self) -> None:
        self._sliders: list[Any] = []
        self._structure: Any = None
        self._links: Any = None
        self._servos: Any = None
        self._tool: Any = None

    def build(self, session: Session) -> None:
        self._session = session
        with session.tab("Arm"):
            self._summary = session.gui.add_html("")
            self._add = session.gui.add_button("Add the seed's 5-servo arm", visible=False)
            self._add.on_click(session.guarded(lambda _e: self._add_arm()))
            self._folder = session.gui.add_folder("Joint angles (design pose)")
            session.gui.add_markdown(notes.ARM)
        session.add_sync(self._sync)

    def _sync(self, design: Design, skip: object) -> None:
        m = design.manipulator
        if m is None or len(m.joint_positions_deg) != len(self._sliders):
            return  # update() rebuilds the sliders with the right values
        for slider, value in zip(self._sliders, m.joint_positions_deg, strict=True):
            if slider is not skip and slider.value != float(value):
                slider.value = float(value)

    def _add_arm(self) -> None:
        from studio.design.manipulator import Manipulator

        self._session.propose(lambda d: with_changes(d, None, manipulator=Manipulator()),
                              key=None)

    def _structure_key(self, design: Design) -> Any:
        m = design.manipulator
        if m is None:
            return None
        # Everything but the pose and payload: the sliders and meshes depend on it.
        return (m.joint_rows, m.joint_min_deg, m.joint_max_deg, m.dh_alpha_deg, m.dh_a_m,
                m.dh_d_m, m.dh_theta_deg, m.mount_position_m, m.mount_rpy_deg)

    def _rebuild(self, session: Session, design: Design) -> None:
        for slider in self._sliders:
            slider.remove()
        self._sliders = []
        for handle in (self._links, self._servos, self._tool):
            if handle is not None:
                handle.remove()
        self._links = self._servos = self._tool = None
        m = design.manipulator
        self._add.visible = m is None
        if m is None:
            self._summary.content = (
                "<div style='padding:0 0.6em;font-size:0.85em'>This design has no "
                "<code>[manipulator]</code> section, so no arm is drawn.</div>")
            return
        with self._folder:
            for j, row in enumerate(m.joint_rows):
                slider = session.gui.add_slider(
                    f"θ{row} (°)", float(m.joint_min_deg[j]), float(m.joint_max_deg[j]), 1.0,
                    float(m.joint_positions_deg[j]),
                    hint=f"Servo joint of DH row {row} (Table 5.1)")
                slider.on_update(session.guarded(lambda e, j=j: self._set_joint(j, e)))
                self._sliders.append(slider)
        frames = _manipulator_api().link_frames(design)
        count = frames.shape[0]
        servo = meshes.servo_box()
        joints = [r for r in m.joint_rows]
        self._links = session.scene.add_line_segments(
            "/airframe/arm/links", np.zeros((count - 1, 2, 3)), (120, 120, 135), thickness=0.016)
        self._servos = session.scene.add_batched_meshes_simple(
            "/airframe/arm/servos", servo.vertices, servo.faces,
            batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (len(joints), 1)),
            batched_positions=np.zeros((len(joints), 3)), batched_colors=(35, 35, 40),
            lod="off")
        self._tool = session.scene.add_frame("/airframe/arm/tool", axes_length=0.06,
                                             axes_radius=0.004)

    def _set_joint(self, j: int, event: Any) -> None:
        m = self._session.design.manipulator
        if m is None:
            return
        pose = list(m.joint_positions_deg)
        pose[j] = float(event.target.value)
        self._session.edit("manipulator", source=event.target, key=f"manipulator.joint{j}",
                           joint_positions_deg=tuple(pose))

    def derive(self, design: Design) -> None:
        """The arm's link frames (when there is an arm); raises if they cannot be derived."""
        if design.manipulator is not None:
            _manipulator_api().link_frames(design)

    def update(self, session: Session, design: Design, previous: Design | None) -> None:
        key = self._structure_key(design)
        if previous is None or key != self._structure:
            self._rebuild(session, design)
            self._structure = key
        m = design.manipulator
        if m is None:
            return
        if previous is not None and previous.manipulator == m:
            return
        frames = _manipulator_api().link_frames(design)
        origins = frames[:, :3, 3]
        self._links.points = np.stack([origins[:-1], origins[1:]], axis=1)
        rows = list(m.joint_rows)
        self._servos.batched_positions = origins[rows]
        self._servos.batched_wxyzs = np.array(
            [vtf.SO3.from_matrix(frames[r, :3, :3]).wxyz for r in rows])
        self._tool.position = origins[-1]
        self._tool.wxyz = vtf.SO3.from_matrix(frames[-1, :3, :3]).wxyz
        tool = origins[-1]
        self._summary.content = (
            "<div style='padding:0 0.6em;font-size:0.85em'>"
            f"Arm mass {m.arm_mass_kg:.3f} kg + payload {m.payload_kg:.3f} kg, "
            f"{servo_text(m.joint_rows)} Tool at "
            f"({tool[0]:+.3f}, {tool[1]:+.3f}, {tool[2]:+.3f}) m in the body frame.</div>")


def servo_text(joint_rows: tuple[int, ...]) -> str:
    """How the arm's servos are counted: the DH joints that move (θ of ``joint_rows``) plus
    the gripper servo, which the DH table does not model (assets/ASSUMPTIONS-arm.md)."""
    thetas = ", ".join(f"θ{r}" for r in joint_rows)
    n = len(joint_rows)
    return (f"{n + 1} servos: {n} joint servo{'s' if n != 1 else ''} ({thetas}) move the arm "
            "and one more drives the gripper. The DH table does not model the gripper "
            "(its mass is part of the last link), so it has no slider.")
