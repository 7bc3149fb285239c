"""``studio serve [DESIGN] [--host 127.0.0.1] [--port 8080]``: the browser studio."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from studio.design import load


def register(subparsers: Any) -> None:
    """Add the ``serve`` sub-command."""
    parser = subparsers.add_parser(
        "serve", help="open the design studio in the browser",
        description="Serve the browser design studio (viser). Every browser tab is its own "
                    "session with its own design.")
    parser.add_argument("design", nargs="?", default="prototype",
                        help="preset name or design TOML file (default: prototype)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default 127.0.0.1; other addresses expose the "
                             "studio to the network)")
    parser.add_argument("--port", type=_port, default=8080, help="TCP port (default 8080)")
    parser.set_defaults(func=run)


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid port {text!r}: an integer 1-65535") from None
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"invalid port {value}: an integer 1-65535")
    return value


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C; exit code 2 for a bad design, 1 for a busy port."""
    design = load(args.design)  # DesignError → printed by studio.cli.main, exit 2
    from studio.app.server import PortBusyError, serve

    try:
        serve(design, host=args.host, port=args.port)
    except PortBusyError as exc:
        print(f"studio: {exc}", file=sys.stderr)
        return 1
    return 0
