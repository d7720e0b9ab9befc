"""Command-line hygiene shared by the scripts: one-line errors (exit code 2), pre-flight checks, quiet libraries.

Every script checks what the user handed it (device, checkpoint, dataset, configs, output names) *before* it creates
a directory or builds a simulator, and reports a problem as one line on stderr naming the flag or file and what is
wrong, with exit code 2::

    try:
        device = check_device(args.device)
        ckpt = check_checkpoint(args.checkpoint)
    except CLIError as e:
        fail("play", e)

Library chatter (rsl-rl's network summary and observation sets, Warp's greeting) goes to stderr, so stdout holds
only what the user asked for (:func:`stdout_to_stderr`, :func:`quiet_warp`).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, NoReturn

EXIT_USAGE = 2


class CLIError(ValueError):
    """Bad user input of a script (a flag, a file); the message is one line naming it."""


def fail(tool: str, error: BaseException | str) -> NoReturn:
    """Print ``<tool>: error: <message>`` (first line only) to stderr and exit with code 2."""
    text = str(error).strip().splitlines()
    print(f"{tool}: error: {text[0] if text else type(error).__name__}", file=sys.stderr, flush=True)
    raise SystemExit(EXIT_USAGE)


def check_device(device: str | None, flag: str = "--device") -> str:
    """``device`` (default: ``cuda:0`` if available, else ``cpu``) if it is ``cpu`` or an available ``cuda[:N]``."""
    import torch

    if device is None:
        return "cuda:0" if torch.cuda.is_available() else "cpu"
    if device == "cpu":
        return device
    if device != "cuda" and not device.startswith("cuda:"):
        raise CLIError(f"{flag}: {device!r} is not allowed; use 'cpu' or 'cuda[:N]'")
    index = device.partition(":")[2] or "0"
    if not index.isdigit():
        raise CLIError(f"{flag}: {device!r} is not allowed; use 'cpu' or 'cuda[:N]'")
    if not torch.cuda.is_available():
        raise CLIError(f"{flag}: {device!r} requested but CUDA is not available on this machine; use --device cpu")
    if int(index) >= torch.cuda.device_count():
        raise CLIError(f"{flag}: {device!r} but only {torch.cuda.device_count()} CUDA device(s) are visible")
    return device


def check_checkpoint(
    path: str | os.PathLike | None,
    flag: str = "--checkpoint",
    required: Iterable[str] = ("actor_state_dict",),
) -> dict[str, Any]:
    """Load a training checkpoint on the CPU; raise :class:`CLIError` if it is missing, unreadable (truncated, not
    a torch file) or foreign (not a dict with ``required`` keys). Returns the loaded dict."""
    import torch

    if path is None or not Path(path).is_file():
        raise CLIError(f"{flag}: no checkpoint file at {os.fspath(path) if path is not None else None!r}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # truncated zip, pickle of something else, a text file, ...
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise CLIError(f"{flag}: {os.fspath(path)} is not a readable checkpoint ({type(e).__name__}: {first})") from e
    if not isinstance(ckpt, dict):
        raise CLIError(f"{flag}: {os.fspath(path)} is not a training checkpoint (holds a {type(ckpt).__name__})")
    missing = [k for k in required if k not in ckpt]
    if missing:
        raise CLIError(
            f"{flag}: {os.fspath(path)} is not a legged_gait checkpoint: missing {missing} (found {sorted(ckpt)[:8]})"
        )
    return ckpt


def check_extra(flag: str, *modules: str) -> None:
    """Raise :class:`CLIError` if an optional package that ``flag`` needs (the ``viz`` extra) is missing."""
    import importlib

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise CLIError(f"{flag} needs the Python package {name!r}: pip install 'legged_gait[viz]'") from e


def check_plain_name(name: str, flag: str) -> str:
    """``name`` if it is a plain file or directory name (no path separators, not ``.``/``..``, not absolute)."""
    bad = not name or name in (".", "..") or "/" in name or "\\" in name or os.sep in name or "\0" in name
    if bad or (os.altsep and os.altsep in name):
        raise CLIError(f"{flag}: {name!r} must be a plain name without '/', '\\' or '..' (it names a file in a folder)")
    return name


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send ``print`` output of the enclosed code (library chatter) to stderr."""
    sys.stdout.flush()
    with contextlib.redirect_stdout(sys.stderr):
        yield


def quiet_warp() -> None:
    """Warp prints its greeting (devices, kernel cache) to stdout at ``wp.init()``: keep warnings only."""
    try:
        import warp
    except ImportError:
        return
    warp.config.log_level = max(int(getattr(warp.config, "log_level", 0)), int(getattr(warp, "LOG_WARNING", 30)))
