"""Run a generated ArduPilot Lua script in a real Lua 5.4 interpreter (lupa) with fakes.

The fake bindings (``Motors_6DoF``, ``MotorsMatrix``, ``attitude_control``, ``rc``,
``gcs``, ``motors``, ``arming``, ``param``, ``ahrs``) record every call with its
arguments and their Lua types (``integer``, ``float``, ``boolean``, ...), insist on
method-call syntax (``obj:method``), and return what the firmware would return
(``init`` → true). ``os``, ``io``, ``require``, ``dofile`` and ``loadfile`` are
removed, so a script can only talk to the fakes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

_PRELUDE = r"""
os, io, require, dofile, loadfile, package = nil, nil, nil, nil, nil, nil
_STUDIO_CALLS = {}
_STUDIO_STATE = {armed = false, switch_pos = nil, params = {}}
local function rec(name, ...)
  local n = select('#', ...)
  local args, types = {...}, {}
  for i = 1, n do
    local v = args[i]
    types[i] = (type(v) == 'number') and math.type(v) or type(v)
  end
  _STUDIO_CALLS[#_STUDIO_CALLS + 1] = {name = name, n = n, args = args, types = types}
end
local function binding(objname, methods)
  local obj = {}
  for m, ret in pairs(methods) do
    obj[m] = function(self, ...)
      if self ~= obj then
        error(objname .. '.' .. m .. ' called without ":" (method call syntax)', 2)
      end
      rec(objname .. ':' .. m, ...)
      if type(ret) == 'function' then return ret(...) end
      return ret
    end
  end
  return obj
end
local channel = binding('rc_channel', {
  get_aux_switch_pos = function() return _STUDIO_STATE.switch_pos or 0 end,
})
Motors_6DoF = binding('Motors_6DoF', {add_motor = false, init = true})
MotorsMatrix = binding('MotorsMatrix', {add_motor_raw = false, init = true,
                                        set_throttle_factor = true})
attitude_control = binding('attitude_control', {set_offset_roll_pitch = false,
  set_forward_enable = false, set_lateral_enable = false})
rc = binding('rc', {find_channel_for_option = function(opt)
  if _STUDIO_STATE.switch_pos == nil then return nil end
  return channel
end})
gcs = binding('gcs', {send_text = false})
motors = binding('motors', {set_frame_string = false})
arming = binding('arming', {is_armed = function() return _STUDIO_STATE.armed end})
ahrs = binding('ahrs', {get_roll = 0.0, get_pitch = 0.0, get_yaw = 0.0})
param = binding('param', {get = function(name) return _STUDIO_STATE.params[name] end})
"""


class LuaScriptError(Exception):
    """The script did not load or raised an error while running."""


@dataclass(frozen=True)
class LuaCall:
    """One recorded call into a fake binding."""

    name: str
    """``"Motors_6DoF:add_motor"`` etc."""
    args: tuple[Any, ...]
    """Python values of the arguments (numbers, booleans, strings)."""
    types: tuple[str, ...]
    """Lua types of the arguments: ``integer``, ``float``, ``boolean``, ``string``, ..."""


@dataclass
class LuaRun:
    """A loaded script: its calls so far and a handle to call its update loop again."""

    calls: list[LuaCall] = field(default_factory=list)
    """Every recorded call, in order."""
    update: Any = None
    """The function the script returned for the scheduler (or None)."""
    interval_ms: Any = None
    """The rescheduling interval the script returned (or None)."""
    _lua: Any = None
    _seen: int = 0

    def set_state(self, *, armed: bool | None = None, switch_pos: int | None = None) -> None:
        """Change the fake vehicle state seen by the next update call."""
        state = self._lua.globals()["_STUDIO_STATE"]
        if armed is not None:
            state.armed = armed
        if switch_pos is not None:
            state.switch_pos = switch_pos

    def step(self) -> list[LuaCall]:
        """Call the returned update function once; return the calls it made."""
        if self.update is None:
            raise LuaScriptError("the script returned no update function to call again")
        start = len(self.calls)
        try:
            result = self.update()
        except Exception as exc:
            raise LuaScriptError(f"update() raised: {_first_line(exc)}") from None
        self._collect()
        if isinstance(result, tuple) and result:
            self.update = result[0]
            self.interval_ms = result[1] if len(result) > 1 else None
        return self.calls[start:]

    def _collect(self) -> None:
        table = self._lua.globals()["_STUDIO_CALLS"]
        total = len(table)
        for k in range(self._seen + 1, total + 1):
            entry = table[k]
            n = int(entry.n)
            args = tuple(_py(entry.args[i]) for i in range(1, n + 1))
            types = tuple(str(entry.types[i]) for i in range(1, n + 1))
            self.calls.append(LuaCall(str(entry.name), args, types))
        self._seen = total


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _py(value: Any) -> Any:
    return value if isinstance(value, (bool, int, float, str)) or value is None else str(value)


def run_script(
    text: str, *, chunk_name: str = "script.lua", switch_pos: int | None = None,
    armed: bool = False,
) -> LuaRun:
    """Load and run ``text`` once (as ArduPilot does at boot); return the recorded calls.

    ``switch_pos`` None means no RC channel has the scripting option; otherwise the
    fake channel reports that aux switch position (0 low, 1 mid, 2 high).
    """
    from lupa import lua54

    lua = lua54.LuaRuntime(register_eval=False, unpack_returned_tuples=True)
    lua.execute(_PRELUDE)
    run = LuaRun(_lua=lua)
    run.set_state(armed=armed)
    if switch_pos is not None:
        run.set_state(switch_pos=switch_pos)
    loaded = lua.globals().load(text, "=" + chunk_name)
    chunk = loaded[0] if isinstance(loaded, tuple) else loaded
    if chunk is None:
        message = loaded[1] if isinstance(loaded, tuple) and len(loaded) > 1 else "syntax error"
        raise LuaScriptError(f"Lua syntax error: {message}")
    try:
        result = chunk()
    except Exception as exc:
        run._collect()
        raise LuaScriptError(f"Lua runtime error: {_first_line(exc)}") from None
    run._collect()
    if isinstance(result, tuple) and result:
        run.update = result[0]
        run.interval_ms = result[1] if len(result) > 1 else None
    elif result is not None and callable(result):
        run.update = result
    return run
