"""The `cablesim` command line (also `python -m cablesim`): one module per command, each
with ``add_parser(commands)`` and ``run(args) -> int``.

Exit status: 0 done, 1 the run failed (diverged), 2 bad input or a refused output
folder, 130 interrupted by Ctrl-C, 143 by SIGTERM.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
from collections.abc import Sequence
from typing import Any

from cablesim import __version__

# Each command's name on the command line and its module in cablesim.cli, in the order of
# `cablesim --help`. A run imports only its own command's module (and what that needs):
# `cablesim --version` and `cablesim robots` pay for no figures, controllers or SciPy.
COMMANDS = {"reproduce": "reproduce", "simulate": "simulate", "workspace": "workspace", "retime": "retime",
            "show": "show",
            "excite": "excite", "identify": "identify", "calibration-poses": "calibration_poses",
            "calibrate": "calibrate", "sweep": "sweep", "design": "design", "check": "check",
            "stiffness": "stiffness", "robots": "robots", "import": "import_caspr", "export": "export"}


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
        "  cablesim retime --robot suspended8 --cable-speed 1.5 --out fast\n"
        "  cablesim show --robot suspended8 --pose 0.2,0,1.5,0,0,10 --out view\n"
        "  cablesim excite --duration 20 --out exc\n"
        "  cablesim simulate --controller inverse-dynamics --trajectory exc/excitation.csv \\\n"
        "                    --record run.csv --tension-noise 0.5 --out run3\n"
        "  cablesim identify --data run3/run.csv --out ident\n"
        "  cablesim calibration-poses --robot suspended8 --count 40 --out poses\n"
        "  cablesim calibrate --robot suspended8 --data run1/run.csv --out cal1\n"
        "  cablesim sweep study.toml --out study\n"
        "  cablesim design anchors.toml --out anchors\n"
        "  cablesim check my_robot.toml\n"
        "  cablesim stiffness my_elastic_robot.toml --pose 0.1,0,1.2,0,0,5\n"
        "  cablesim robots --show default > my_robot.toml\n"
        "  cablesim import caspr CoGiRo_bodies.xml CoGiRo_cables.xml --out cogiro.toml\n"
        "  cablesim export c --robot suspended8 --out suspended8.h\n"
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


# A value that starts like a negative number (or a list of them): "-0.1,0,1", "-5", "-inf".
_NEGATIVE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _value_options(top: argparse.ArgumentParser) -> set[str]:
    """Every option of every command that takes one value (--home, --pose, --duration, ...)."""
    found: set[str] = set()
    parsers = [top]
    while parsers:
        p = parsers.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                parsers += action.choices.values()
            elif action.option_strings and action.nargs is None and isinstance(action, argparse._StoreAction):
                found.update(o for o in action.option_strings if o.startswith("--"))
    return found


def _glue_values(argv: Sequence[str], options: set[str]) -> list[str]:
    """["--home", "-0.1,0,1,0,0,0"] -> ["--home=-0.1,0,1,0,0,0"]: argparse would take a value
    that starts with "-" for an option, for every option that takes a value."""
    out: list[str] = []
    items = iter(argv)
    for item in items:
        if item in options:
            value = next(items, None)
            if value is None:
                out.append(item)
            elif _NEGATIVE.match(value):
                out.append(f"{item}={value}")
            else:
                out += [item, value]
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
    top = parser(only=_command(argv))  # only the command that runs: its value options are glued
    args = top.parse_args(_glue_values(argv, _value_options(top)))
    args.argv = argv
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.run(args))
    except Exception as error:
        if _raised(error, "cablesim.sim.simulator", "SimulationDiverged"):
            print(f"cablesim: {error}", file=sys.stderr)
            return 1
        if _raised(error, "cablesim.io.output", "OutputRefused") or _raised(
                error, "cablesim.native.compiled", "CompilerNotFound"):
            print(f"cablesim: {error}", file=sys.stderr)
            return 2
        if isinstance(error, BrokenPipeError):  # `cablesim robots | head -1`: the reader has gone
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 0
        if not isinstance(error, ValueError):
            raise
        # includes RobotFileError: bad input, said plainly
        print(f"cablesim: error: {error}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Interrupted) as stop:
        print("\ncablesim: interrupted; previous results untouched", file=sys.stderr)
        return 143 if isinstance(stop, Interrupted) else 130
    finally:
        signal.signal(signal.SIGTERM, previous)
