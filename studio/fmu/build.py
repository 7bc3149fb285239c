"""Generate the C sources of a design's FMU, compile them with the system C compiler, zip.

The C model (``studio/fmu/c/*.c|h``, package data) is the same for every design; the
design enters through two generated headers: ``config.h`` (rotor count, value-reference
offsets, GUID) and ``start_values.h`` (every variable's start value). The binary is
compiled against the FMI 2.0 headers shipped inside the installed ``fmpy`` package, in a
temporary directory, and the FMU is assembled in memory (deterministic zip: fixed
timestamps, sorted entries), so nothing half-written is ever left on disk.
"""

from __future__ import annotations

import io
import os
import shlex
import shutil
import subprocess
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from studio.design import Design, validate
from studio.exports.escape import c_comment, c_string, display_name, plain_line
from studio.fmu.documentation import documentation_html
from studio.fmu.layout import Layout, layout
from studio.fmu.model_description import (
    C_SOURCES,
    fmu_guid,
    model_description_xml,
    model_identifier,
)

C_HEADERS: tuple[str, ...] = ("plant.h",)
"""Static headers copied into ``sources/`` next to the generated ``config.h`` and
``start_values.h``."""

CFLAGS: tuple[str, ...] = ("-std=c99", "-O3", "-fno-math-errno", "-fPIC", "-shared",
                           "-ffp-contract=off", "-Wall")
"""Compiler flags. ``-ffp-contract=off`` keeps the arithmetic identical to the Python plant
(no fused multiply-add); no ``-ffast-math``/``-march=native`` (exact IEEE arithmetic, a binary
that runs on any machine of the platform)."""

COMPILER_NAMES: tuple[str, ...] = ("cc", "gcc", "clang")
"""Compilers looked for with :func:`shutil.which` (after ``$CC``)."""

INSTALL_HINT = (
    "The FMU export compiles its binary with the system C compiler, and none was found "
    "(looked for $CC, cc, gcc, clang). Install one, e.g. `sudo apt-get install gcc` "
    "(or `build-essential`) on Debian/Ubuntu, `sudo dnf install gcc` on Fedora, "
    "`xcode-select --install` on macOS, then export again."
)
"""Message of the error raised when no compiler is found."""

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)

Progress = Callable[[str], None]
"""A progress callback: receives a short description of the step that starts."""


class FmuError(Exception):
    """The FMU could not be built or failed its validation (nothing was produced).

    ``check`` names the failing step (``compiler``, ``compile``, ``hover``,
    ``validate_fmu``, ``comparison``); ``details`` holds JSON-able measurements.
    """

    def __init__(self, message: str, *, check: str, details: dict | None = None) -> None:
        super().__init__(message)
        self.message = message
        """What went wrong and what to do."""
        self.check = check
        """The failing step."""
        self.details = dict(details or {})
        """JSON-able facts behind the failure."""


@dataclass(frozen=True)
class BuiltFmu:
    """An FMU in memory (not yet validated)."""

    data: bytes
    """The ``.fmu`` zip archive."""
    model_identifier: str
    """C identifier; the binary is ``binaries/<platform>/<model_identifier><ext>``."""
    guid: str
    """The FMU's GUID (deterministic from the design hash)."""
    platform: str
    """fmpy platform name of the binary (``linux64`` …)."""
    compiler: str
    """Compiler command and its version line."""
    layout: Layout
    """The variable table."""


def find_compiler() -> str:
    """Path of the system C compiler (``$CC``, cc, gcc or clang); raises :class:`FmuError`."""
    candidates = []
    env_cc = os.environ.get("CC", "").strip()
    if env_cc:
        candidates.append(shlex.split(env_cc)[0])
    candidates += COMPILER_NAMES
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    raise FmuError(INSTALL_HINT, check="compiler")


def fmi2_headers_dir() -> Path:
    """The folder with ``fmi2Functions.h`` inside the installed fmpy package."""
    import fmpy

    here = Path(fmpy.__file__).resolve().parent
    for candidate in (here / "c-code", here / "c-code" / "fmi2", here / "c-code" / "include"):
        if (candidate / "fmi2Functions.h").is_file():
            return candidate
    found = sorted(here.rglob("fmi2Functions.h"))
    if found:
        return found[0].parent
    raise FmuError(f"the FMI 2.0 headers (fmi2Functions.h) were not found inside fmpy at {here}; "
                   "reinstall fmpy (`pip install --force-reinstall fmpy`)", check="compile")


def host_platform() -> tuple[str, str]:
    """(fmpy platform name, shared-library extension) of this machine."""
    import fmpy

    return fmpy.platform, fmpy.sharedLibraryExtension


def _c_double(value: float) -> str:
    text = repr(float(value))
    if text in ("inf", "-inf", "nan"):
        raise ValueError(f"start value {value} is not finite")
    return text


def config_header(lay: Layout, *, identifier: str, guid: str) -> str:
    """``config.h``: rotor count, variable count and group offsets."""
    lines = [
        "/* Generated by the studio's FMU exporter for one design: do not edit. */",
        "#ifndef STUDIO_CONFIG_H",
        "#define STUDIO_CONFIG_H",
        f"#define MODEL_IDENTIFIER {c_string(identifier)}",
        f"#define MODEL_GUID {c_string(guid)}",
        f"#define N_ROTORS {lay.rotor_count}",
        f"#define NVR {len(lay.variables)}",
    ]
    lines += [f"#define VR_{name} {first}  /* {count} variable(s) */"
              for name, (first, count) in lay.groups.items()]
    lines += ["#endif", ""]
    return "\n".join(lines)


def start_values_header(lay: Layout) -> str:
    """``start_values.h``: ``START_VALUES[NVR]`` (calculated variables start at 0) and
    ``VARIABLE_NAMES[NVR]`` (for error messages)."""
    rows = [f"    {_c_double(v.start if v.start is not None else 0.0)},  "
            f"{c_comment(f'{v.value_reference} {v.name}')}" for v in lay.variables]
    names = [f"    {c_string(v.name)}," for v in lay.variables]
    return "\n".join([
        "/* Generated by the studio's FMU exporter: start values and names by value reference. */",
        "static const double START_VALUES[NVR] = {", *rows, "};",
        "static const char *const VARIABLE_NAMES[NVR] = {", *names, "};", ""])


def source_files(design: Design, lay: Layout, *, identifier: str, guid: str) -> dict[str, bytes]:
    """Every file of ``sources/`` (name → content)."""
    package = resources.files("studio.fmu") / "c"
    files = {name: (package / name).read_bytes() for name in (*C_SOURCES, *C_HEADERS)}
    files["config.h"] = config_header(lay, identifier=identifier, guid=guid).encode()
    files["start_values.h"] = start_values_header(lay).encode()
    title = plain_line(f"C sources of the FMU of design '{display_name(design.name)}' "
                       "(FMI 2.0, ME + CS).")
    files["README.txt"] = (
        f"{title}\n"
        "Rebuild the binary with any C99 compiler and the FMI 2.0 headers, e.g.\n"
        f"  cc {' '.join(CFLAGS)} -I<fmi2-headers> -I. {' '.join(C_SOURCES)} "
        f"-o {identifier}.so -lm\n"
        "(Windows: build a DLL from the same files.) -ffp-contract=off keeps results\n"
        "bit-compatible with the studio's Python plant.\n").encode()
    return files


def _compiler_version(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
        first = (out.stdout or out.stderr).strip().splitlines()
        return f"{cc}: {first[0]}" if first else cc
    except (OSError, subprocess.SubprocessError):
        return cc


def compile_binary(sources: dict[str, bytes], *, identifier: str, cc: str) -> bytes:
    """Compile ``sources`` into a shared library in a temporary directory; return its bytes."""
    _, ext = host_platform()
    headers = fmi2_headers_dir()
    with tempfile.TemporaryDirectory(prefix="studio-fmu-") as tmp:
        root = Path(tmp)
        for name, content in sources.items():
            (root / name).write_bytes(content)
        target = f"{identifier}{ext}"
        cmd = [cc, *CFLAGS, "-I.", f"-I{headers}", *C_SOURCES, "-o", target, "-lm"]
        try:
            proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise FmuError(f"running the C compiler failed: {exc}", check="compile") from exc
        if proc.returncode != 0 or not (root / target).is_file():
            raise FmuError(
                f"the C compiler failed (exit {proc.returncode}): {shlex.join(cmd)}\n"
                + (proc.stderr or proc.stdout).strip()[-4000:],
                check="compile", details={"command": shlex.join(cmd)})
        return (root / target).read_bytes()


def _zip(entries: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            mode = 0o755 if name.startswith("binaries/") else 0o644
            info.external_attr = (0o100000 | mode) << 16
            zf.writestr(info, entries[name])
    return buffer.getvalue()


def build_fmu(design: Design, *, progress: Progress | None = None) -> BuiltFmu:
    """Build (not validate) ``design``'s FMU in memory.

    Raises :class:`studio.design.DesignError` for an invalid design and :class:`FmuError`
    when the design cannot hover within its rotor limits, no compiler is found or the
    compilation fails.
    """
    from studio.dynamics import hover_speeds

    design = validate(design)
    cc = find_compiler()
    say = progress or (lambda _msg: None)
    try:
        hover = tuple(float(w) for w in hover_speeds(design))
    except ValueError as exc:
        raise FmuError(f"the FMU's default inputs are the hover speeds, but {exc}",
                       check="hover") from exc
    lay = layout(design, hover)
    identifier = model_identifier(design)
    guid = fmu_guid(design)
    platform, ext = host_platform()
    sources = source_files(design, lay, identifier=identifier, guid=guid)
    say(f"compiling {identifier}{ext} ({platform}) with {Path(cc).name}")
    binary = compile_binary(sources, identifier=identifier, cc=cc)
    entries = {"modelDescription.xml": model_description_xml(design, lay, identifier=identifier,
                                                             guid=guid),
               f"binaries/{platform}/{identifier}{ext}": binary}
    entries.update({f"sources/{name}": content for name, content in sources.items()})
    entries["documentation/index.html"] = documentation_html(design, lay, identifier=identifier)
    say("packaging the FMU")
    return BuiltFmu(data=_zip(entries), model_identifier=identifier, guid=guid,
                    platform=platform, compiler=_compiler_version(cc), layout=lay)
