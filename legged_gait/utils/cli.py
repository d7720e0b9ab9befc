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
import math
import os
import signal
import sys
import threading
from collections.abc import Iterable, Iterator
from datetime import datetime
from pathlib import Path
from typing import Any, NoReturn

EXIT_USAGE = 2
EXIT_SIGINT = 130
EXIT_SIGTERM = 143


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
        raise CLIError(f"{flag}: {os.fspath(path)} is not a readable checkpoint: {load_problem(e)}") from e
    if not isinstance(ckpt, dict):
        raise CLIError(f"{flag}: {os.fspath(path)} is not a training checkpoint (holds a {type(ckpt).__name__})")
    missing = [k for k in required if k not in ckpt]
    if missing:
        raise CLIError(
            f"{flag}: {os.fspath(path)} is not a legged_gait checkpoint: missing {missing} (found {sorted(ckpt)[:8]})"
        )
    return ckpt


def load_problem(error: BaseException) -> str:
    """A short name of what is wrong with a file ``torch.load`` could not read (torch's own text of a bad zip archive
    is ~200 characters of miniz advice): the kind of problem and the exception type, no library prose."""
    text = str(error)
    kind = type(error).__name__
    if isinstance(error, EOFError) or "Ran out of input" in text:
        return f"empty or cut short ({kind})"
    if "central directory" in text:
        return f"truncated (incomplete zip archive, {kind})"
    if "zip archive" in text or "miniz" in text or "PytorchStreamReader" in text:
        return f"corrupted zip archive ({kind})"
    if isinstance(error, OSError):
        return f"cannot be read ({kind}: {error.strerror or text})"[:120]
    if "pickle" in kind.lower() or "load key" in text:
        return f"not a torch checkpoint file ({kind})"
    first = (text.strip().splitlines() or [""])[0]
    return f"{kind}: {first[:80]}{'...' if len(first) > 80 else ''}"


def check_extra(flag: str, *modules: str, extra: str = "viz") -> None:
    """Raise :class:`CLIError` if an optional package that ``flag`` needs (of the ``extra``, default ``viz``) is
    missing."""
    import importlib

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise CLIError(f"{flag} needs the Python package {name!r}: pip install 'legged_gait[{extra}]'") from e


def check_plain_name(name: str, flag: str) -> str:
    """``name`` if it is a plain file or directory name (no path separators, not ``.``/``..``, not absolute)."""
    bad = not name or name in (".", "..") or "/" in name or "\\" in name or os.sep in name or "\0" in name
    if bad or (os.altsep and os.altsep in name):
        raise CLIError(f"{flag}: {name!r} must be a plain name without '/', '\\' or '..' (it names a file in a folder)")
    return name


def count(text: str) -> int:
    """argparse ``type`` of a size (``--num_envs``): an integer, also written ``1e6`` / ``1_000_000``; ValueError (an
    argparse error) otherwise. Whether it fits is the tool's check (memory, bounds), with a message naming it."""
    try:
        return int(text)
    except ValueError:
        value = float(text)  # ValueError: not a number at all
        if not math.isfinite(value) or value != int(value):
            raise ValueError(f"{text!r} is not a whole number") from None
        return int(value)


count.__name__ = "whole number"  # argparse's message: "invalid whole number value: 'x'"


def check_number(
    value: float, flag: str, low: float | None = None, high: float | None = None, unit: str = "", why: str = ""
) -> float:
    """``value`` if it is finite and inside ``[low, high]`` (either end None: open), else :class:`CLIError`.

    ``why`` names where the range comes from (e.g. ``"the run's gait.freq_range"``)."""
    value = float(value)
    if not math.isfinite(value):
        raise CLIError(f"{flag}: {value} is not a finite number")
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        where = f" ({why})" if why else ""
        raise CLIError(f"{flag}: {value:g}{unit} is outside [{lo}, {hi}]{unit}{where}")
    return value


def parse_numbers(text: str, flag: str, names: Iterable[str]) -> tuple[float, ...]:
    """Comma-separated finite numbers, one per name (``"1,0,0"`` for ``("vx", "vy", "wz")``), else :class:`CLIError`."""
    names = tuple(names)
    try:
        values = tuple(float(x) for x in str(text).split(","))
    except ValueError:
        values = ()
    if len(values) != len(names):
        raise CLIError(f"{flag}: expected {','.join(names)} ({len(names)} numbers), got {text!r}")
    for name, v in zip(names, values):
        if not math.isfinite(v):
            raise CLIError(f"{flag}: {name} = {v} is not a finite number (got {text!r})")
    return values


def check_output_file(path: str | os.PathLike, flag: str) -> Path:
    """``path`` if a file can be written there: not a directory, and its nearest existing parent is a directory in
    which a file can be created (tried with a temporary file, so read-only mounts count too). Nothing is left behind
    (missing parent folders are not created here)."""
    p = Path(path)
    if p.is_dir():
        raise CLIError(f"{flag}: {os.fspath(path)} is a directory (give a file name)")
    check_output_dir(p.parent, flag, shown=path)
    return p


def check_output_dir(path: str | os.PathLike, flag: str, shown: str | os.PathLike | None = None) -> Path:
    """``path`` if it is a directory this process can create files in, or can be created: an existing path that is
    not a directory, a file on the way to it, or a read-only place (permissions, a read-only file system) raise
    :class:`CLIError` naming ``flag`` (and ``shown``, the path the user gave, if it is not ``path``). Nothing is
    created or left behind (the probe is an unnamed temporary file)."""
    import errno
    import tempfile

    p = Path(path)
    shown = os.fspath(path if shown is None else shown)
    if p.exists() and not p.is_dir():
        raise CLIError(f"{flag}: {shown}: {os.fspath(p)} exists and is not a directory")
    existing = p
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise CLIError(f"{flag}: {shown} cannot be created: {existing} is a file, not a directory")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as e:
        why = "read-only file system" if e.errno == errno.EROFS else (e.strerror or type(e).__name__).lower()
        raise CLIError(f"{flag}: {shown} is not writable: cannot write into {os.fspath(existing)} ({why})") from e
    return p


def new_run_dir(parent: str | os.PathLike, suffix: str = "") -> Path:
    """A new folder ``<parent>/<date_time>[_<suffix>]`` (``_2``, ``_3``, ... if that exists: two runs in the same
    second), made with ``exist_ok=False`` so that no two runs share one: a tool's default output folder
    (``logs/play/<date_time>``, ``logs/evaluate/<date_time>``) and train.py's run directories
    (``logs/<task>/<date_time>_<run_name>``)."""
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    base = f"{stamp}_{suffix}" if suffix else stamp
    root = Path(parent)
    root.mkdir(parents=True, exist_ok=True)
    for k in range(1, 10_000):
        d = root / (base if k == 1 else f"{base}_{k}")
        try:
            d.mkdir(exist_ok=False)
            return d
        except FileExistsError:
            continue
    raise RuntimeError(f"could not create a new folder under {root}")


def jsonable(x: Any) -> Any:
    """NaN/inf -> None, tuples and arrays -> lists, numpy / torch scalars -> Python, recursively (dict keys -> str)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if hasattr(x, "tolist") and getattr(x, "ndim", 0) > 0:  # numpy arrays, tensors
        return jsonable(x.tolist())
    if hasattr(x, "item") and not isinstance(x, str):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def json_text(data: Any, indent: int | None = 1, **kwargs: Any) -> str:
    """Strict JSON of a tool's result: :func:`jsonable` (a number that is not finite, i.e. not measured, becomes
    null), then ``json.dumps(allow_nan=False)`` (never a bare ``NaN`` / ``Infinity``, which JSON does not have)."""
    import json

    return json.dumps(jsonable(data), indent=indent, allow_nan=False, **kwargs)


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


# ---------------------------------------------------------------- Ctrl-C, kill -INT, SIGTERM


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM inside :func:`interruptible` (handled like Ctrl-C)."""


def raise_interrupted(signum: int, frame: Any) -> None:
    """Signal handler: SIGTERM -> :class:`Terminated`, SIGINT -> ``KeyboardInterrupt``; the signal's name is the
    message."""
    name = signal.Signals(signum).name
    raise Terminated(name) if signum == signal.SIGTERM else KeyboardInterrupt(name)


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """SIGINT and SIGTERM raise ``KeyboardInterrupt`` / :class:`Terminated` in the enclosed code, also when the process
    inherited SIGINT as *ignored* (a job started with ``&`` by a non-interactive shell: Python then installs no
    handler and ``kill -INT`` would do nothing). The previous handlers are restored on exit. Outside the main thread
    (no signal handlers there) it does nothing."""
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, raise_interrupted) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def interrupt_reason(error: BaseException) -> str:
    """What stopped a run, for messages: ``SIGTERM``, ``SIGINT`` (also a bare Ctrl-C ``KeyboardInterrupt``, whose
    message is empty) or the exception's type and first line."""
    if isinstance(error, Terminated):
        return "SIGTERM"
    if isinstance(error, KeyboardInterrupt):
        return str(error) or "SIGINT"
    first = (str(error).strip().splitlines() or [""])[0][:120]
    return f"{type(error).__name__}: {first}" if first else type(error).__name__


def interrupt_exit_code(error: BaseException) -> int:
    """130 for SIGINT / Ctrl-C, 143 for SIGTERM (the shell's 128 + signal number)."""
    return EXIT_SIGTERM if isinstance(error, Terminated) else EXIT_SIGINT


def ended_with(tool: str, paths: Iterable[str | os.PathLike | None]) -> None:
    """The last line of a tool on stderr: the files it wrote (``<tool>: wrote a, b``), or that it wrote none."""
    shown = [os.fspath(p) for p in paths if p is not None]
    print(f"[{tool}] wrote {', '.join(shown)}" if shown else f"[{tool}] wrote no files", file=sys.stderr, flush=True)
