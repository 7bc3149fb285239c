"""The Lua sandbox of the export validation: no Python, no files, no hang, bounded memory."""

from __future__ import annotations

from pathlib import Path

import pytest

from studio.design import load
from studio.exports import ardupilot
from studio.exports.lua_harness import LuaScriptError, run_script

MARKER = "studio-sandbox-marker"


def _attacks(marker: Path) -> dict[str, str]:
    m = str(marker)
    return {
        "python.builtins": f"python.builtins.__import__('os').system('touch {m}')",
        "python.builtins via package.loaded": "package.loaded.python.builtins.open"
                                              f"('{m}', 'w')",
        "python.eval": f"python.eval(\"open('{m}', 'w')\")",
        "python.none attributes": "return python.none.__class__.__base__.__subclasses__()",
        "os.execute": f"os.execute('touch {m}')",
        "io.open": f"io.open('{m}', 'w'):write('x')",
        "require": f"require('os').execute('touch {m}')",
        "dofile": f"dofile('{m}')",
        "loadfile": f"loadfile('{m}')",
        "load": f"load(\"os.execute('touch {m}')\")()",
        "loadstring": "loadstring('return 1')()",
        "string.dump": "return string.dump(function() end)",
        "string.dump as a method": "return (''):dump()",
        "debug.getregistry": "return debug.getregistry()",
        "collectgarbage": "collectgarbage('stop')",
        "print": "print('hello')",
        "setmetatable __gc": "setmetatable({}, {__gc = function() while true do end end})",
        "string patterns": "return ('a'):rep(20000):find('.-.-.-.-b')",
        "pattern method": "return ('a'):gsub('a', 'b')",
        "binary chunk": "\x1bLua",
    }


@pytest.mark.parametrize("case", sorted(_attacks(Path("m"))))
def test_each_escape_route_fails_cleanly_and_touches_nothing(tmp_path: Path, case: str) -> None:
    marker = tmp_path / MARKER
    with pytest.raises(LuaScriptError) as info:
        run_script(_attacks(marker)[case])
    assert "\n" not in str(info.value) and len(str(info.value)) < 300
    assert not marker.exists()


HANGS = {
    "endless loop": "while true do end",
    "pcall swallowing the budget error": "while true do pcall(function() while true do end end)"
                                         " end",
    "xpcall with a looping handler": "while true do xpcall(function() while true do end end, "
                                     "function() while true do end end) end",
    "endless loop in a coroutine": "local co = coroutine.create(function() while true do end "
                                   "end) coroutine.resume(co)",
    "endless loop in coroutine.wrap": "coroutine.wrap(function() while true do end end)()",
    "pcall around looping coroutines": "while true do pcall(coroutine.wrap(function() while true"
                                       " do end end)) end",
    "empty string.rep of 2^62": "string.rep('', 2^62) while true do end",
    "endless recursion": "local function f() return f() + 1 end f()",
}
MEMORY = {
    "string.rep 2^30": "local s = string.rep('x', 2^30)",
    "doubling string": "local s = 'x' while true do s = s .. s end",
    "table growth": "local t = {} while true do t[#t + 1] = {1, 2, 3, 4} end",
}


@pytest.mark.parametrize("case", sorted(HANGS) + sorted(MEMORY))
def test_endless_loops_and_memory_bombs_fail_in_bounded_time(case: str) -> None:
    # returning at all is the point: the budget, the clocks and the memory cap end each one
    with pytest.raises(LuaScriptError, match=r"ran too long|memory limit|stack overflow"):
        run_script(HANGS.get(case) or MEMORY[case])


def test_an_endless_update_loop_fails_cleanly_too() -> None:
    run = run_script("return function() while true do end end, 100")
    with pytest.raises(LuaScriptError, match=r"update\(\) raised: .*ran too long"):
        run.step()


def test_call_and_argument_counts_are_bounded() -> None:
    with pytest.raises(LuaScriptError, match="more than 10000 calls"):
        run_script("for i = 1, 1e7 do gcs:send_text(6, 'x') end")
    with pytest.raises(LuaScriptError, match="more than 32 arguments"):
        run_script("gcs:send_text(table.unpack({}, 1, 1000))")


def test_only_the_whitelist_is_visible() -> None:
    run = run_script("local names = {} for k in pairs(_G) do names[#names + 1] = k end "
                     "table.sort(names) gcs:send_text(6, table.concat(names, ' '))")
    visible = set(run.calls[0].args[1].split())
    assert visible.isdisjoint({"python", "os", "io", "package", "require", "dofile", "loadfile",
                               "load", "loadstring", "debug", "collectgarbage", "print",
                               "getmetatable", "setmetatable", "utf8"})
    assert {"Motors_6DoF", "MotorsMatrix", "motors", "gcs", "math", "string"} <= visible


def test_non_values_are_recorded_as_text_not_objects() -> None:
    run = run_script("gcs:send_text({}, coroutine.create(function() end), nil)")
    (call,) = run.calls
    assert call.types == ("table", "thread", "nil")
    assert all(isinstance(a, str) for a in call.args)


def test_the_generated_scripts_still_run_with_exactly_their_calls() -> None:
    design = load("prototype")
    run = run_script(ardupilot.lua_6dof(design).decode())
    names = [c.name for c in run.calls]
    assert names[:6] == ["Motors_6DoF:add_motor"] * 6
    assert names[6:] == ["Motors_6DoF:init", "motors:set_frame_string",
                         "rc:find_channel_for_option", "attitude_control:set_offset_roll_pitch",
                         "attitude_control:set_forward_enable",
                         "attitude_control:set_lateral_enable", "gcs:send_text"]
    assert run.interval_ms == 100 and run.step() == []
