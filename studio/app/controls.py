"""The design controls of a session (right-hand panel): every editable design field.

Each widget edits one field through :meth:`Session.propose` (validated; a refusal
is shown and the design stays). Typed fields (numbers and per-rotor lists) are text
fields in viser forms that commit their whole text on Enter, when another control is
used, or when idle (:mod:`studio.app.entries`) — never keystroke by keystroke. A
refusal names the field, what was typed and what is allowed in the field's units,
and the widget shows the accepted value again. :meth:`Controls.sync` writes the
design back into the widgets after undo, reset, presets, uploads and edits made
elsewhere (e.g. the β slider updates the exact β entry and vice versa).
"""

from __future__ import annotations

import itertools
import math
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.analysis.efficiency import comparator_span_m
from studio.app.compare import CompareControls
from studio.app.downloads import Downloads, design_file_name
from studio.app.entries import (
    IDLE_COMMIT_S,
    Entry,
    EntryEditor,
    FieldUnits,
    field_refusal,
    format_number,
    parse_number,
    range_in_units,
)
from studio.app.messages import describe_exception
from studio.app.rotor_table import RotorTable
from studio.app.submits import after_redraw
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
from studio.design.model import DRAG_TO_THRUST_RANGE_M, THRUST_COEFF_RANGE
from studio.design.render import one_line
from studio.geometry import as_class, as_free, rotor_geometry

if TYPE_CHECKING:
    from studio.app.session_api import SessionAPI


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

    def __init__(self, session: SessionAPI) -> None:
        self.session = session
        self._bindings: list[tuple[Any, Callable[[Design], Any]]] = []
        self.entries = EntryEditor(guard=session.guarded)
        """The typed fields (commit on Enter, on leaving the field or when idle)."""
        self._commits = itertools.count(1)

    # -- building ------------------------------------------------------------------------

    def _bind(self, handle: Any, getter: Callable[[Design], Any],
              on_change: Callable[[Any], None]) -> Any:
        """Register ``handle`` (shows ``getter(design)``; calls ``on_change(value)`` on edit).

        Using it commits any typed field first (the browser would have blurred it)."""
        handle.on_update(self._leaving(lambda event: on_change(event.target.value)))
        self._bindings.append((handle, getter))
        return handle

    def _leaving(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        """``fn`` guarded, after committing every typed field (another control is used)."""

        def run(event: Any) -> None:
            self.entries.commit_all()
            fn(event)

        return self.session.guarded(run)

    def _edit(self, section: str, handle: Any, **changes: Any) -> None:
        key = f"{section}.{'/'.join(sorted(changes))}"
        self.session.propose(lambda d: with_changes(d, section, **changes), source=handle,
                             key=key, on_refusal=self._restoring(handle))

    def _restoring(self, handle: Any) -> Callable[[DesignError], None]:
        """A refusal handler: show the refusal, then show the accepted value in ``handle``
        again (a dropdown must not keep showing a refused option)."""

        def refuse(exc: DesignError) -> None:
            self.session.show_refusal(exc)
            getter = next((g for h, g in self._bindings if h is handle), None)
            if getter is not None:
                with self.session.syncing_widgets():
                    handle.value = getter(self.session.design)

        return refuse

    def _set_field(self, units: FieldUnits, handle: Any, value: Any, typed: str,
                   change: Callable[[Design, Any], Design],
                   shown: Callable[[Design], Any] | None = None, skip: bool = True) -> bool:
        """Propose ``change(design, value)`` for the field ``units`` (``typed``: its text).

        A refusal names the field, the text as typed and what is allowed in the field's
        units, says which value the field keeps, and shows that value in the field again.
        ``skip``: leave ``handle`` as it is when the change is accepted (a slider being
        dragged); typed fields are rewritten with the accepted value (``1e3`` → ``1000``).
        """

        def refuse(exc: DesignError) -> None:
            self._refuse_field(units, handle, typed, exc, shown, unchanged=not skip)

        # A slider's values while dragged merge into one undo step (same key); each commit
        # of a typed field is a change of its own (a key never used again).
        key = f"field:{units.label}" if skip else f"field:{units.label}#{next(self._commits)}"
        return self.session.propose(lambda d: change(d, value), source=handle if skip else None,
                                    key=key, on_refusal=refuse)

    def _refuse_field(self, units: FieldUnits, handle: Any, typed: str, exc: DesignError,
                      shown: Callable[[Design], Any] | None, *, unchanged: bool = True) -> None:
        """Show the refusal of ``typed`` in field ``units`` and the accepted value in the
        field. ``unchanged``: nothing of this edit was applied (a typed field's commit); a
        slider's earlier values of the same drag may have been, so its message only says
        which value the field keeps."""
        design = self.session.design
        getter = shown or next((g for h, g in self._bindings if h is handle), None)
        kept = getter(design) if getter is not None else None
        kept_text = kept if isinstance(kept, str) else (
            format_number(kept) if isinstance(kept, int | float) else "as it was")
        self.session.show_refusal(
            field_refusal(exc, units, typed, design),
            title=f"{units.label}: {one_line(typed.strip(), limit=40) or '(empty)'} refused",
            outcome=(f"the design is unchanged, {units.label} stays {kept_text}" if unchanged
                     else f"{units.label} stays {kept_text}"))
        if kept is not None:
            with self.session.syncing_widgets():
                handle.value = kept

    def _number_entry(self, units: FieldUnits, value: Callable[[Design], float],
                      change: Callable[[Design, float], Design], *, hint: str) -> Any:
        """A typed number field (text in a form): applies on commit, see :mod:`entries`."""

        def shown(d: Design) -> str:
            return format_number(value(d))

        def apply(handle: Any, text: str) -> None:
            try:
                number = parse_number(text, label=units.label, key=units.key)
            except DesignError as exc:
                self._refuse_field(units, handle, text, exc, shown)
                return
            self._set_field(units, handle, number, text, change, shown=shown, skip=False)

        return self._typed(units, shown, apply, hint=hint)

    def _list_entry(self, label: str, field: str, shown: Callable[[Design], str], *,
                    hint: str) -> Any:
        """A typed per-rotor list field (comma-separated), committed like a number field."""
        units = FieldUnits(label, f"airframe.{field}")

        def apply(handle: Any, text: str) -> None:
            n = self.session.design.airframe.rotor_count
            try:
                values = _parse_list(text, units.key or "", n,
                                     kind="sign" if field == "spin" else "float")
            except DesignError as exc:
                self._refuse_field(units, handle, text, exc, shown)
                return
            self._set_field(units, handle, values, text,
                            lambda d, v: with_changes(d, "airframe", **{field: v}), shown=shown,
                            skip=False)

        return self._typed(units, shown, apply, hint=hint)

    def _typed(self, units: FieldUnits, shown: Callable[[Design], str],
               apply: Callable[[Any, str], None], *, hint: str) -> Any:
        gui = self.session.gui
        with gui.add_form(None) as form:
            handle = gui.add_text(units.label, shown(self.session.design), hint=(
                f"{hint}. Applies on Enter, when you use another control or "
                f"{IDLE_COMMIT_S:g} s after the last key"))
        entry = self.entries.add(Entry(handle=handle, units=units, shown=shown,
                                       apply=lambda text: apply(handle, text)))
        handle.on_update(self.session.guarded(
            lambda event: self.entries.typed(entry, str(event.target.value))))
        # a coroutine, so viser sends the form's echo after the redraw (studio.app.submits)
        form.on_submit(after_redraw(self.session, lambda _event: self.entries.commit(entry)))
        self._bindings.append((handle, shown))
        return handle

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
            self._bind(self.rotor_count, lambda d: (str(d.airframe.rotor_count) if not d.free
                                                    else self.rotor_count.value),
                       self._set_rotor_count)
            self.orientation = gui.add_dropdown(
                "Orientation class", (*ORIENTATION_CLASSES, "free"),
                initial_value=a.orientation_class,
                hint="Rotor-frame class of Table 2.1; S1 = R_z(γ+α)·R_y(β) (Eq 2.11); free: "
                     "one row per rotor (position, axis, spin, motor number)")
            self._bind(self.orientation, lambda d: d.airframe.orientation_class,
                       self._set_orientation)
            self.tilt = gui.add_slider("Tilt β (°)", 0.0, 89.5, 0.5, a.tilt_deg or 0.0,
                                       hint="Design tilt β of every rotor (Eq 3.21)")
            tilt_units = FieldUnits("Tilt β (°)", "airframe.tilt_deg")
            self._bind(self.tilt, lambda d: _circle(d, "tilt_deg", self.tilt),
                       lambda v: self._set_field(tilt_units, self.tilt, v, format_number(v),
                                                 lambda d, x: with_changes(
                                                     d, "airframe", tilt_deg=x)))
            self.tilt_exact = self._number_entry(
                FieldUnits("β exact (°)", "airframe.tilt_deg"),
                lambda d: _circle(d, "tilt_deg", None, 0.0),
                lambda d, x: with_changes(d, "airframe", tilt_deg=x),
                hint="Exact β; 0 ≤ β < 90")
            self.alpha_sign = gui.add_dropdown(
                "α sign s_α", tuple(ALPHA_OPTIONS.values()),
                initial_value=ALPHA_OPTIONS[a.alpha_sign or 1],
                hint="α_i = s_α·(−1)^(i+1)·90° (Eq 3.25)")
            self._bind(self.alpha_sign,
                       lambda d: ALPHA_OPTIONS[_circle(d, "alpha_sign", None, 1)],
                       lambda v: self._edit("airframe", self.alpha_sign,
                                            alpha_sign=_key_of(ALPHA_OPTIONS, v)))
            self.spin_q1 = gui.add_dropdown(
                "Spin of rotor 1", tuple(SPIN_OPTIONS.values()),
                initial_value=SPIN_OPTIONS[a.spin_q1 or -1],
                hint="Seen from above: q = −1 counter-clockwise, +1 clockwise; "
                     "q_i = (−1)^(i+1)·q1 (Eq 3.27)")
            self._bind(self.spin_q1, lambda d: SPIN_OPTIONS[_circle(d, "spin_q1", None, -1)],
                       lambda v: self._edit("airframe", self.spin_q1,
                                            spin_q1=_key_of(SPIN_OPTIONS, v)))
            self.span = self._number_entry(
                FieldUnits("Cross-span L (m)", "airframe.cross_span_m"),
                lambda d: _circle(d, "cross_span_m", None, rotor_geometry(d).extent_m),
                lambda d, x: with_changes(d, "airframe", cross_span_m=x),
                hint="Rotor-to-opposite-rotor distance L_i (Eq 2.4)")
            self.comparator = self._number_entry(
                FieldUnits("Comparator L_j (m)", "airframe.comparator_span_m"),
                lambda d: comparator_span_m(d),
                lambda d, x: with_changes(d, "airframe", comparator_span_m=x),
                hint="Span of the parallel airframe the efficiencies compare with (Eq 4.16)")
            self.per_rotor_alpha = self._list_entry(
                "α_i (°)", "alpha_deg",
                lambda d: _format_list(np.degrees(rotor_geometry(d).alpha_rad)),
                hint="Per-rotor α_i, comma-separated (classes other than S1)")
            self.per_rotor_beta = self._list_entry(
                "β_i (°)", "beta_deg",
                lambda d: _format_list(np.degrees(rotor_geometry(d).beta_rad)),
                hint="Per-rotor β_i, comma-separated (classes other than S1)")
            self.per_rotor_spin = self._list_entry(
                "Spins q_i", "spin", lambda d: _format_list(rotor_geometry(d).spin, "{:+.0f}"),
                hint="Per-rotor spin, comma-separated: −1 CCW, +1 CW (classes other than S1)")
        self.rotor_table = RotorTable(s, self._leaving)
        self.rotor_table.build()
        with gui.add_folder("Rotor and body"):
            self.thrust = self._number_entry(
                FieldUnits("b (µN·s²/rad²)", "rotor.thrust_coeff", derived=("rotor.drag_coeff",),
                           allowed=lambda _d: range_in_units(*THRUST_COEFF_RANGE, scale=1e-6,
                                                             unit="µN·s²/rad²")),
                lambda d: _sig(d.rotor.thrust_coeff * 1e6), _change_b,
                hint="Thrust = b·ω² (Eq 2.1); d/b is kept")
            self.drag_ratio = self._number_entry(
                FieldUnits("d/b (mm)", "rotor.drag_coeff",
                           allowed=lambda _d: range_in_units(*DRAG_TO_THRUST_RANGE_M, scale=1e-3,
                                                             unit="mm")),
                lambda d: _sig(d.drag_to_thrust_m * 1e3), _change_drag_ratio,
                hint="Drag torque = d·ω²; d/b in mm")
            self.max_speed = self._number_entry(
                FieldUnits("ω_max (rad/s)", "rotor.max_speed_rad_s"),
                lambda d: d.rotor.max_speed_rad_s,
                lambda d, x: with_changes(d, "rotor", max_speed_rad_s=x),
                hint="Rotor speed limit 0 ≤ ω ≤ ω_max (Eq 6.1)")
            self.mass = self._number_entry(
                FieldUnits("Mass m (kg)", "body.mass_kg"), lambda d: d.body.mass_kg,
                lambda d, x: with_changes(d, "body", mass_kg=x),
                hint="m* of the body without the arm (seed: 3.188 kg)")
        with gui.add_folder("Design file"):
            self.preset = gui.add_dropdown("Load preset", (NO_PRESET, *preset_names()),
                                           initial_value=NO_PRESET)
            self.preset.on_update(self._leaving(self._load_preset))
            self.undo_button = gui.add_button("Undo last change", icon="arrow-back-up")
            self.undo_button.on_click(self._leaving(lambda _e: self.session.undo()))
            self.redo_button = gui.add_button("Redo", icon="arrow-forward-up",
                                              hint="Take the last undone change again")
            self.redo_button.on_click(self._leaving(lambda _e: self.session.redo()))
            for label, action in (("Undo last change", self.session.undo),
                                  ("Redo", self.session.redo)):
                command = gui.add_command(label, description="Design history",
                                          icon="history")
                command.on_trigger(self._leaving(lambda _e, act=action: act()))
            self.reset_button = gui.add_button("Reset to start design", icon="restore")
            self.reset_button.on_click(self._leaving(lambda _e: self.session.reset()))
            self.upload = gui.add_upload_button("Upload design (.toml)", icon="upload",
                                                mime_type=".toml,text/plain,application/toml")
            self.upload.on_upload(self.session.guarded(self._upload))
            self.upload_guard = UploadGuard(s, self.upload)
            self.download = gui.add_button("Download design (.toml)", icon="download")
            self.download.on_click(self._leaving(self._download))
        self.compare = CompareControls(s)
        self.compare.build(leaving=self._leaving)
        self.downloads = Downloads(s)
        self.downloads.build()
        self._set_visibility(d)

    # -- syncing -------------------------------------------------------------------------

    def sync(self, design: Design, *, skip: object = None) -> None:
        """Show ``design`` in every widget except ``skip`` (the one being edited)."""
        with self.session.syncing_widgets():
            for handle, getter in self._bindings:
                if handle is skip or self.entries.typing_in(handle):
                    continue  # never overwrite the text the user is typing
                value = getter(design)
                if handle.value != value:
                    self.entries.discard(handle)  # typed text no longer shown is never applied
                    handle.value = value
            self._set_visibility(design)

    def _set_visibility(self, design: Design) -> None:
        per_rotor = design.airframe.orientation_class not in ("S1", "free")
        for handle in (self.per_rotor_alpha, self.per_rotor_beta, self.per_rotor_spin):
            if handle.visible != per_rotor:
                handle.visible = per_rotor
        circle = not design.free  # a free layout's rotors are its table's rows
        for handle in (self.rotor_count, self.tilt, self.tilt_exact, self.alpha_sign,
                       self.spin_q1, self.span):
            if handle.visible != circle:
                handle.visible = circle
        self.rotor_table.sync(design)

    # -- edits needing more than one field -----------------------------------------------

    def _set_rotor_count(self, value: str) -> None:
        n = int(value)

        def change(d: Design) -> Design:
            # Per-rotor lists no longer fit: fall back to the fully-actuated pattern.
            return with_changes(d, "airframe", rotor_count=n, alpha_deg=None, beta_deg=None,
                                spin=None)

        self.session.propose(change, source=self.rotor_count, key="airframe.rotor_count",
                             on_refusal=self._restoring(self.rotor_count))

    def _set_orientation(self, value: str) -> None:
        def change(d: Design) -> Design:
            if value == "free":  # the same rotors, as one row each
                return as_free(d)
            if d.free:  # back on the seed's circle: its rotor count and size, S1's pattern
                return as_class(d, value)
            if value == "S1":  # S1 is the fully-actuated solution: no overrides
                return with_changes(d, "airframe", orientation_class=value, alpha_deg=None,
                                    beta_deg=None, spin=None)
            return with_changes(d, "airframe", orientation_class=value)

        self.session.propose(change, source=self.orientation, key="airframe.orientation_class",
                             on_refusal=self._restoring(self.orientation))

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
            design_file_name(design), dumps(design).encode("utf-8"), save_immediately=True)


def _change_b(design: Design, b_micro: float) -> Design:
    """``design`` with b = ``b_micro`` µN·s²/rad², keeping d/b (d follows b)."""
    b = _sig(b_micro * 1e-6)
    return with_changes(design, "rotor", thrust_coeff=b,
                        drag_coeff=_sig(b * design.drag_to_thrust_m))


def _change_drag_ratio(design: Design, ratio_mm: float) -> Design:
    """``design`` with d/b = ``ratio_mm`` mm (b kept)."""
    return with_changes(design, "rotor",
                        drag_coeff=_sig(design.rotor.thrust_coeff * ratio_mm * 1e-3))


def _circle(design: Design, key: str, handle: Any, default: Any = None) -> Any:
    """``[airframe] key`` of a design of the seed's classes; for a free layout (which has
    none) what ``handle`` shows, else ``default`` (the widget is hidden then)."""
    value = getattr(design.airframe, key)
    if value is not None:
        return value
    return handle.value if handle is not None else default


def _key_of(options: dict[int, str], label: str) -> int:
    for key, text in options.items():
        if text == label:
            return key
    raise DesignError([Problem("option", label, "one of " + ", ".join(options.values()))])


