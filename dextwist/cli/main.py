"""The ``dextwist`` command line: one sub-command per module of :mod:`dextwist.cli`."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from dextwist.errors import DexTwistError

# sub-command name → module in dextwist.cli (each has add_arguments(parser) and run(args) -> int)
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("demo", "generate a twist recording, retarget it and print the evaluation table"),
    "retarget": ("retarget", "retarget a recording and write a result file"),
    "eval": ("evaluate", "kinematic evaluation (Table I) on generated recordings"),
    "bench": ("bench", "per-frame speed and accuracy of every solver backend (and the peer)"),
    "synth": ("synth", "write generated recordings with known truth"),
    "sim": ("sim", "retarget a recording in the PyBullet simulation"),
    "sim-eval": ("sim_eval", "physics evaluation (Table II) in PyBullet"),
    "view": ("view", "show a recording or result in Meshcat, or export it to HTML"),
    "teleop": ("teleop", "live teleoperation from the Vision Pro stream"),
    "batch": ("batch", "retarget many recordings in parallel (process pool or Ray)"),
    "hand": ("hand", "check a robot description (bundled name or role file) and print its conventions"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dextwist", description=__doc__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        try:
            mod = importlib.import_module(f"dextwist.cli.{module}")
        except ModuleNotFoundError as e:
            if e.name and e.name.startswith("dextwist.cli."):
                continue  # command not part of this build
            raise
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except DexTwistError as e:
        print(f"dextwist {args.command}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except ImportError as e:
        print(f"dextwist {args.command}: error: missing optional dependency: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt as e:
        why = f" ({e})" if str(e) else ""
        print(f"dextwist {args.command}: interrupted{why}", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: still one line (DEXTWIST_TRACEBACK=1 shows the traceback)
        if os.environ.get("DEXTWIST_TRACEBACK"):
            raise
        print(
            f"dextwist {args.command}: internal error (please report it): {type(e).__name__}: "
            f"{_one_line(e)} (set DEXTWIST_TRACEBACK=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


def _one_line(e: BaseException) -> str:
    """The message of ``e`` on one line."""
    return " ".join(str(e).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
