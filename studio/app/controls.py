"""The design controls of a session (right-hand panel): every editable design field.

Each widget edits one field through :meth:`Session.edit` (validated; a refusal
is shown and the design stays). :meth:`Controls.sync` writes the design back
into the widgets after undo, reset, presets, uploads and edits made elsewhere
(e.g. the β slider updates the exact β entry and vice versa).
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.app.downloads import Downloads
from studio.app.uploads import UploadGuard
from studio.design import (
    ORIENTATION_CLASSES,
    Design,
    DesignError,
    Problem,
    dumps,
    load_preset,
    loads,
    preset_names,
    with_changes,
)
from studio.geometry import rotor_geometry

if TYPE_CHECKING:
    from studio.app.session import Session


def describe_exception(exc: BaseException) -> str:
    """``TypeName: message`` of ``exc``, at most ~160 characters."""
    from studio.app.session import describe_exception as describe

    return describe(exc)

ROTOR_COUNTS: tuple[str, ...] = ("4", "6", "8", "10", "12")
ALPHA_OPTIONS: dict[int, str] = {1: "+1 (α₁ = +90°)", -1: "−1 (α₁ = −90°)"}
SPIN_OPTIONS: dict[int, str] = {-1: "CCW ↺ (q₁ = −1)", 1: "CW ↻ (q₁ = +1)"}
NO_PRESET = "— choose a preset —"


def _sig(x: float, digits: int = 12) -> float:
    """``x`` rounded to ``digits`` significant digits (keeps unit conversions exact)."""
    return float(f"{x:.{digits}g}")


def _format_list(values: Any, fmt: str = "{:g}") -> str:
    return ", ".join(fmt.format(float(v)) for v in values)


def _parse_list(text: str, key: str, n: int, *, kind: str) -> tuple[float, ...] | tuple[int, ...]:
    """Parse a comma-separated list for a per-rotor field; DesignError if malformed."""
    allowed = (f"a comma-separated list of rotor_count = {n} numbers in degrees"
               if kind == "float" else
               f"a comma-separated list of rotor_count = {n} values, each +1 (CW) or -1 (CCW)")
    parts = [p.strip() for p in text.replace(";", ",").split(",") if p.strip()]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise DesignError([Problem(key, text, allowed)]) from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise DesignError([Problem(key, text, allowed)])
    if kind == "sign":
        if not all(v in (1.0, -1.0) for v in values):
            raise DesignError([Problem(key, text, allowed)])
        return tuple(int(v) for v in values)
    return tuple(values)


class Controls:
    """Widgets editing the design of one session."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self._bindings: list[tuple[Any, Callable[[Design], Any]]] = []

    # -- building ------------------------------------------------------------------------

    def _bind(self, handle: Any, getter: Callable[[Design], Any],
              on_change: Callable[[Any], None]) -> Any:
        """Register ``handle`` (shows ``getter(design)``; calls ``on_change(value)`` on edit)."""
        guarded = self.session.guarded(lambda event: on_change(event.target.value))
        handle.on_update(guarded)
        self._bindings.append((handle, getter))
        return handle

    def _edit(self, section: str, handle: Any, **changes: Any) -> None:
        self.session.edit(section, source=handle, **changes)

    def build(self) -> None:
        """Create the widgets for the session's current design."""
        s = self.session
        gui = s.gui
        d = s.design
        a = d.airframe
        with gui.add_folder("Airframe"):
            self.rotor_count = gui.add_dropdown(
                "Rotor count n", ROTOR_COUNTS, initial_value=str(a.rotor_count),
                hint="Even n from 4 to 12; rotor i sits at γ_i = (1−2i)π/n (Eq 2.4)")
            self._bind(self.rotor_count, lambda d: str(d.airframe.rotor_count),
                       self._set_rotor_count)
            self.orientation = gui.add_dropdown(
                "Orientation class", ORIENTATION_CLASSES, initial_value=a.orientation_class,
                hint="Rotor-frame class of Table 2.1; S1 = R_z(γ+α)·R_y(β) (Eq 2.11)")
            self._bind(self.orientation, lambda d: d.airframe.orientation_class,
                       self._set_orientation)
            self.tilt = gui.add_slider("Tilt β (°)", 0.0, 89.5, 0.5, a.tilt_deg,
                                       hint="Design tilt β of every rotor (Eq 3.21)")
            self._bind(self.tilt, lambda d: d.airframe.tilt_deg,
                       lambda v: self._edit("airframe", self.tilt, tilt_deg=float(v)))
            self.tilt_exact = gui.add_number("β exact (°)", a.tilt_deg, step=1e-4,
                                             hint="Exact β; 0 ≤ β < 90")
            self._bind(self.tilt_exact, lambda d: d.airframe.tilt_deg,
                       lambda v: self._edit("airframe", self.tilt_exact, tilt_deg=float(v)))
            self.alpha_sign = gui.add_dropdown(
                "α sign s_α", tuple(ALPHA_OPTIONS.values()),
                initial_value=ALPHA_OPTIONS[a.alpha_sign],
                hint="α_i = s_α·(−1)^(i+1)·90° (Eq 3.25)")
            self._bind(self.alpha_sign, lambda d: ALPHA_OPTIONS[d.airframe.alpha_sign],
                       lambda v: self._edit("airframe", self.alpha_sign,
                                            alpha_sign=_key_of(ALPHA_OPTIONS, v)))
            self.spin_q1 = gui.add_dropdown(
                "Spin of rotor 1", tuple(SPIN_OPTIONS.values()),
                initial_value=SPIN_OPTIONS[a.spin_q1],
                hint="Seen from above: q = −1 counter-clockwise, +1 clockwise; "
                     "q_i = (−1)^(i+1)·q1 (Eq 3.27)")
            self._bind(self.spin_q1, lambda d: SPIN_OPTIONS[d.airframe.spin_q1],
                       lambda v: self._edit("airframe", self.spin_q1,
                                            spin_q1=_key_of(SPIN_OPTIONS, v)))
            self.span = gui.add_number("Cross-span L (m)", a.cross_span_m, step=1e-4,
                                       hint="Rotor-to-opposite-rotor distance L_i (Eq 2.4)")
            self._bind(self.span, lambda d: d.airframe.cross_span_m,
                       lambda v: self._edit("airframe", self.span, cross_span_m=float(v)))
            self.comparator = gui.add_number(
                "Comparator L_j (m)", a.comparator_span_m, step=1e-4,
                hint="Span of the parallel airframe the efficiencies compare with (Eq 4.16)")
            self._bind(self.comparator, lambda d: d.airframe.comparator_span_m,
                       lambda v: self._edit("airframe", self.comparator,
                                            comparator_span_m=float(v)))
            self.per_rotor_alpha = gui.add_text(
                "α_i (°)", _format_list(np.degrees(rotor_geometry(d).alpha_rad)),
                hint="Per-rotor α_i, comma-separated (classes other than S1)")
            self._bind(self.per_rotor_alpha,
                       lambda d: _format_list(np.degrees(rotor_geometry(d).alpha_rad)),
                       lambda v: self._set_per_rotor("alpha_deg", self.per_rotor_alpha, v))
            self.per_rotor_beta = gui.add_text(
                "β_i (°)", _format_list(np.degrees(rotor_geometry(d).beta_rad)),
                hint="Per-rotor β_i, comma-separated (classes other than S1)")
            self._bind(self.per_rotor_beta,
                       lambda d: _format_list(np.degrees(rotor_geometry(d).beta_rad)),
                       lambda v: self._set_per_rotor("beta_deg", self.per_rotor_beta, v))
            self.per_rotor_spin = gui.add_text(
                "Spins q_i", _format_list(rotor_geometry(d).spin, "{:+.0f}"),
                hint="Per-rotor spin, comma-separated: −1 CCW, +1 CW (classes other than S1)")
            self._bind(self.per_rotor_spin,
                       lambda d: _format_list(rotor_geometry(d).spin, "{:+.0f}"),
                       lambda v: self._set_per_rotor("spin", self.per_rotor_spin, v))
        with gui.add_folder("Rotor and body"):
            r = d.rotor
            self.thrust = gui.add_number("b (µN·s²/rad²)", _sig(r.thrust_coeff * 1e6),
                                         step=1e-4, hint="Thrust = b·ω² (Eq 2.1)")
            self._bind(self.thrust, lambda d: _sig(d.rotor.thrust_coeff * 1e6), self._set_b)
            self.drag_ratio = gui.add_number("d/b (mm)", _sig(d.drag_to_thrust_m * 1e3),
                                             step=1e-4, hint="Drag torque = d·ω²; d/b in mm")
            self._bind(self.drag_ratio, lambda d: _sig(d.drag_to_thrust_m * 1e3),
                       self._set_drag_ratio)
            self.max_speed = gui.add_number("ω_max (rad/s)", r.max_speed_rad_s, step=0.1,
                                            hint="Rotor speed limit 0 ≤ ω ≤ ω_max (Eq 6.1)")
            self._bind(self.max_speed, lambda d: d.rotor.max_speed_rad_s,
                       lambda v: self._edit("rotor", self.max_speed, max_speed_rad_s=float(v)))
            self.mass = gui.add_number("Mass m (kg)", d.body.mass_kg, step=1e-3,
                                       hint="m* of the body without the arm (seed: 3.188 kg)")
            self._bind(self.mass, lambda d: d.body.mass_kg,
                       lambda v: self._edit("body", self.mass, mass_kg=float(v)))
        with gui.add_folder("Design file"):
            self.preset = gui.add_dropdown("Load preset", (NO_PRESET, *preset_names()),
                                           initial_value=NO_PRESET)
            self.preset.on_update(self.session.guarded(self._load_preset))
            self.undo_button = gui.add_button("Undo last change", icon="arrow-back-up")
            self.undo_button.on_click(self.session.guarded(lambda _e: self.session.undo()))
            self.reset_button = gui.add_button("Reset to start design", icon="restore")
            self.reset_button.on_click(self.session.guarded(lambda _e: self.session.reset()))
            self.upload = gui.add_upload_button("Upload design (.toml)", icon="upload",
                                                mime_type=".toml,text/plain,application/toml")
            self.upload.on_upload(self.session.guarded(self._upload))
            self.upload_guard = UploadGuard(s, self.upload)
            self.download = gui.add_button("Download design (.toml)", icon="download")
            self.download.on_click(self.session.guarded(self._download))
        self.downloads = Downloads(s)
        self.downloads.build()
        self._set_visibility(d)

    # -- syncing -------------------------------------------------------------------------

    def sync(self, design: Design, *, skip: object = None) -> None:
        """Show ``design`` in every widget except ``skip`` (the one being edited)."""
        with self.session.syncing_widgets():
            for handle, getter in self._bindings:
                if handle is skip:
                    continue
                value = getter(design)
                if handle.value != value:
                    handle.value = value
            self._set_visibility(design)

    def _set_visibility(self, design: Design) -> None:
        per_rotor = design.airframe.orientation_class != "S1"
        for handle in (self.per_rotor_alpha, self.per_rotor_beta, self.per_rotor_spin):
            if handle.visible != per_rotor:
                handle.visible = per_rotor

    # -- edits needing more than one field -----------------------------------------------

    def _set_rotor_count(self, value: str) -> None:
        n = int(value)

        def change(d: Design) -> Design:
            # Per-rotor lists no longer fit: fall back to the fully-actuated pattern.
            return with_changes(d, "airframe", rotor_count=n, alpha_deg=None, beta_deg=None,
                                spin=None)

        self.session.propose(change, source=self.rotor_count, key="airframe.rotor_count")

    def _set_orientation(self, value: str) -> None:
        def change(d: Design) -> Design:
            if value == "S1":  # S1 is the fully-actuated solution: no overrides
                return with_changes(d, "airframe", orientation_class=value, alpha_deg=None,
                                    beta_deg=None, spin=None)
            return with_changes(d, "airframe", orientation_class=value)

        self.session.propose(change, source=self.orientation, key="airframe.orientation_class")

    def _set_per_rotor(self, field: str, handle: Any, text: str) -> None:
        n = self.session.design.airframe.rotor_count
        values = _parse_list(text, f"airframe.{field}", n,
                             kind="sign" if field == "spin" else "float")
        self.session.edit("airframe", source=handle, **{field: values})

    def _set_b(self, value: float) -> None:
        b = _sig(float(value) * 1e-6)

        def change(d: Design) -> Design:
            ratio = d.drag_to_thrust_m
            return with_changes(d, "rotor", thrust_coeff=b, drag_coeff=_sig(b * ratio))

        self.session.propose(change, source=self.thrust, key="rotor.thrust_coeff")

    def _set_drag_ratio(self, value: float) -> None:
        ratio_m = float(value) * 1e-3

        def change(d: Design) -> Design:
            return with_changes(d, "rotor", drag_coeff=_sig(d.rotor.thrust_coeff * ratio_m))

        self.session.propose(change, source=self.drag_ratio, key="rotor.drag_coeff")

    # -- file actions --------------------------------------------------------------------

    def _load_preset(self, event: Any) -> None:
        name = event.target.value
        if name == NO_PRESET:
            return
        design = load_preset(name)
        with self.session.syncing_widgets():
            self.preset.value = NO_PRESET
        self.session.propose(design, key=None, info=f"Loaded preset “{name}”.")

    def _upload(self, event: Any) -> None:
        uploaded = event.target.value
        guard = self.upload_guard
        name = str(uploaded.name)[:80]
        try:
            data = guard.content(uploaded)  # size checked before anything is decoded
            del uploaded
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError:
                raise DesignError([Problem("(file)", name, "must be UTF-8 TOML text")]) \
                    from None
            del data
            design = loads(text)
        except DesignError as exc:
            guard.refuse(None, exc)
            return
        except Exception as exc:  # never a traceback in the page, never a dead server
            traceback.print_exc()
            guard.refuse(None, DesignError([Problem(
                "(file)", name, f"could not be read ({describe_exception(exc)})")]))
            return
        self.session.propose(design, key=None, info=f"Loaded {name} ({design.name}).",
                             on_refusal=lambda exc: guard.refuse(None, exc))

    def _download(self, _event: Any) -> None:
        design = self.session.design
        self.session.client.send_file_download(
            f"{design.name}.toml", dumps(design).encode("utf-8"), save_immediately=True)


def _key_of(options: dict[int, str], label: str) -> int:
    for key, text in options.items():
        if text == label:
            return key
    raise DesignError([Problem("option", label, "one of " + ", ".join(options.values()))])


