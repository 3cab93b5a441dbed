"""The `cablesim` command line (also `python -m cablesim`): one module per command, each
with ``add_parser(commands)`` and ``run(args) -> int``.

Exit status: 0 done, 1 the run failed (diverged), 2 bad input or a refused output
folder, 130 interrupted by Ctrl-C, 143 by SIGTERM.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

from cablesim import __version__

# Each command's name on the command line and its module in cablesim.cli, in the order of
# `cablesim --help`. A run imports only its own command's module (and what that needs):
# `cablesim --version` and `cablesim robots` pay for no figures, controllers or SciPy.
COMMANDS = {"reproduce": "reproduce", "simulate": "simulate", "workspace": "workspace", "show": "show",
            "excite": "excite", "identify": "identify", "calibrate": "calibrate", "sweep": "sweep",
            "check": "check", "robots": "robots", "import": "import_caspr"}
# Options whose values may start with "-" (negative angles or positions): argparse would
# take "-0.1,0,0" for an option, so main() glues such a value to its option.
VALUE_OPTIONS = ("--orientation", "--pose")


def __getattr__(name: str) -> Any:
    if name == "SCENARIOS":  # the paper's scenarios, as `from cablesim.cli import SCENARIOS`
        return importlib.import_module("cablesim.cli.reproduce").SCENARIOS
    raise AttributeError(f"module 'cablesim.cli' has no attribute {name!r}")


class Interrupted(BaseException):
    """SIGTERM, raised like KeyboardInterrupt so that every cleanup runs."""


def parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser: every command's options, or with ``only`` that command's
    (the others are named, without their options)."""
    top = argparse.ArgumentParser(
        prog="cablesim",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
        "  cablesim reproduce --out results\n"
        "  cablesim simulate --controller adaptive --estimate table2 --out run1\n"
        "  cablesim simulate --robot suspended8 --controller slotine-li --out run2\n"
        "  cablesim workspace --trajectory --resolution 41 --out ws\n"
        "  cablesim show --robot suspended8 --pose 0.2,0,1.5,0,0,10 --out view\n"
        "  cablesim excite --duration 20 --out exc\n"
        "  cablesim simulate --controller inverse-dynamics --trajectory exc/excitation.csv \\\n"
        "                    --record run.csv --tension-noise 0.5 --out run3\n"
        "  cablesim identify --data run3/run.csv --out ident\n"
        "  cablesim calibrate --robot suspended8 --data run1/run.csv --out cal1\n"
        "  cablesim sweep study.toml --out study\n"
        "  cablesim check my_robot.toml\n"
        "  cablesim robots --show default > my_robot.toml\n"
        "  cablesim import caspr CoGiRo_bodies.xml CoGiRo_cables.xml --out cogiro.toml\n"
        "  cablesim COMMAND --help     (the options of one command)",
        description="Simulate and analyse cable-driven parallel robots. Every command works on\n"
        "the built-in default robot (6 cables, the seed paper's platform) unless --robot\n"
        "names another built-in robot (see `cablesim robots`) or a TOML file (format:\n"
        "`cablesim robots --show default`). Angles on the command line are in degrees.",
    )
    top.add_argument("--version", action="version", version=f"cablesim {__version__}")
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in COMMANDS.items():
        if only is None or name == only:
            importlib.import_module(f"cablesim.cli.{module}").add_parser(commands)
        else:
            commands.add_parser(name, add_help=False)
    return top


def _command(argv: Sequence[str]) -> str | None:
    """The command that ``argv`` runs, if it names one first; None for `--version`, `--help`
    and mistakes (which get the whole parser)."""
    first = next((item for item in argv if not item.startswith("-")), None)
    if first in COMMANDS:
        return first
    if "--version" in argv and not any(item in ("-h", "--help") for item in argv):
        return ""  # no command's options needed
    return None


def _glue_values(argv: Sequence[str]) -> list[str]:
    """["--orientation", "-5,0,0"] -> ["--orientation=-5,0,0"]."""
    out: list[str] = []
    items = iter(argv)
    for item in items:
        if item in VALUE_OPTIONS:
            value = next(items, None)
            out.append(item if value is None else f"{item}={value}")
        else:
            out.append(item)
    return out


def _terminate(signum: int, frame: object) -> None:
    raise Interrupted(signum)


def _raised(error: BaseException, module: str, name: str) -> bool:
    """``error`` is a ``module.name``; a module the run never imported raised nothing."""
    loaded = sys.modules.get(module)
    return loaded is not None and isinstance(error, getattr(loaded, name))


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    glued = _glue_values(argv)
    args = parser(only=_command(glued)).parse_args(glued)
    args.argv = argv
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.run(args))
    except Exception as error:
        if _raised(error, "cablesim.simulator", "SimulationDiverged"):
            print(f"cablesim: {error}", file=sys.stderr)
            return 1
        if _raised(error, "cablesim.output", "OutputRefused") or _raised(
                error, "cablesim.compiled", "CompilerNotFound"):
            print(f"cablesim: {error}", file=sys.stderr)
            return 2
        if isinstance(error, BrokenPipeError):  # `cablesim robots | head -1`: the reader has gone
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 0
        if not isinstance(error, ValueError):
            raise
        # includes RobotFileError: bad input, said plainly  # includes RobotFileError: bad input, said plainly
        print(f"cablesim: error: {error}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Interrupted) as stop:
        print("\ncablesim: interrupted; previous results untouched", file=sys.stderr)
        return 143 if isinstance(stop, Interrupted) else 130
    except BrokenPipeError:  # `cablesim robots | head -1`: the reader has gone, not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    finally:
        signal.signal(signal.SIGTERM, previous)
