"""mocapseg for Python: read motion capture (C3D, BVH, TRC, ASF/AMC) into numpy arrays, segment every rigid
body optimally (the annotation document, as ``mocapseg segment --json`` prints it), convert to annotated
glTF/GLB, USD, BVH, C3D or TRC.

    import mocapseg
    take = mocapseg.read("walk.c3d")                    # take.positions: (frames, markers, 3) metres, NaN gaps
    doc = mocapseg.segment(take, max_error_linf=0.02)   # dict: bodies, segments, settings, warnings...
    mocapseg.convert("walk.c3d", "walk.glb", episodes=True)

Keyword options are the command line's flags with ``_`` for ``-`` (``max_error=0.1`` is ``--max-error
0.1``, ``episodes=True`` is ``--episodes``, ``body=["LeftKnee"]`` repeats ``--body``, ``quant_step=[0.1,
0.2]`` is ``--quant-step 0.1,0.2``); they are parsed and checked by the CLI's own definitions, so they
mean, default to and fail as the flags do. Errors raise :class:`MocapsegError` (a ``ValueError``;
:class:`UsageError` for a bad option, :class:`MocapsegOSError`, also an ``OSError``, for I/O) with the CLI's
one-line message; warnings are issued as :class:`MocapsegWarning`.
"""

import json as _json
import os as _os
import pathlib as _pathlib
import warnings as _warnings

from . import _native
from ._errors import MocapsegError, MocapsegOSError, MocapsegWarning, UsageError
from ._native import Take

__all__ = ["Take", "read", "segment", "convert", "shard", "MocapsegError", "UsageError", "MocapsegOSError",
           "MocapsegWarning"]
__version__ = _native.__version__

# Flags given as positional arguments here, or meaningless from Python.
_NOT_OPTIONS = {"inspect": {"json"}, "segment": {"json"}, "convert": {"output"}}
_kinds_cache = {}


def _kinds(command):
    if command not in _kinds_cache:
        _kinds_cache[command] = {name: kind for name, kind in _native._options(command)
                                 if name not in _NOT_OPTIONS[command]}
    return _kinds_cache[command]


def _text(value):
    if isinstance(value, bool):
        raise TypeError("expected a number, a string or a path, got %r" % value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, _os.PathLike):
        return _os.fspath(value)
    return str(value)


def _values(value):
    if isinstance(value, (str, bytes, _os.PathLike)) or not hasattr(value, "__iter__"):
        return [value]
    return list(value)


def _flags(command, function, options):
    """Keyword options as the CLI's flags (``None`` leaves an option out)."""
    kinds = _kinds(command)
    flags = []
    for key, value in options.items():
        name = key.replace("_", "-")
        kind = kinds.get(name)
        if kind is None:
            raise TypeError("%s() got an unexpected keyword argument %r (options: %s)"
                            % (function, key, ", ".join(sorted(k.replace("-", "_") for k in kinds))))
        if value is None:
            continue
        if kind == "flag":
            if not isinstance(value, bool):
                raise TypeError("%s(): %s takes True or False, got %r" % (function, key, value))
            if value:
                flags.append("--" + name)
        elif kind == "append":
            for v in _values(value):
                flags += ["--" + name, _text(v)]
        elif kind == "list":
            flags += ["--" + name, ",".join(_text(v) for v in _values(value))]
        else:
            flags += ["--" + name, _text(value)]
    return flags


def _warn(lines):
    for line in lines:
        _warnings.warn(line, MocapsegWarning, stacklevel=3)


def read(path, **options):
    """Reads a capture (.c3d, .bvh, .trc, .amc/.asf) into a :class:`Take`. Options: the CLI's reading flags
    (``bvh_unit``, ``asf``, ``up``, ``scale``, ``fps``, ``ignore_residual``). The reader's warnings are in
    ``take.warnings`` (and issued as :class:`MocapsegWarning`)."""
    take = _native.read(_os.fspath(path), _flags("inspect", "read", options))
    _warn("%s: %s" % (_os.fspath(path), w) for w in take.warnings)
    return take


def segment(take_or_path, **options):
    """Segments every rigid body of a :class:`Take` or a file (also a .csv/.npy signal, with
    ``model="l2"`` or ``"poly"``) and returns the annotation document as dicts: the same document as
    ``mocapseg segment --json`` (schemas/annotation.schema.json). Options: those of ``mocapseg segment``
    (``segments``, ``max_error``, ``max_error_linf``, ``penalty``, ``model``, ``bodies``, ``body``,
    ``episodes``, ...; reading options only with a path)."""
    src = take_or_path if isinstance(take_or_path, Take) else _os.fspath(take_or_path)
    text, warnings = _native.segment(src, _flags("segment", "segment", options))
    _warn(warnings)
    return _json.loads(text)


def convert(src, dst, **options):
    """Converts a :class:`Take` or a file to the format ``dst``'s extension names (.glb, .gltf, .usda, .bvh,
    .c3d, .trc), annotated when an analysis is asked (``episodes=True``, ``segments=K``, ...: the options
    of ``mocapseg convert``). The write is atomic and never overwrites the input."""
    src = src if isinstance(src, Take) else _os.fspath(src)
    _warn(_native.convert(src, _os.fspath(dst), _flags("convert", "convert", options)))


def shard(paths, index, count):
    """Shard ``index`` (1-based) of ``count`` of ``paths``, as ``mocapseg batch --shard INDEX/COUNT`` splits
    its sorted file list (path by path component, duplicates dropped): every ``count``-th file from the
    ``index``-th. For a cluster whose tasks each take one shard (Dask, Ray; see the README)."""
    if not (isinstance(index, int) and isinstance(count, int)) or not 1 <= index <= count:
        raise UsageError("shard %r/%r: expected I/N with 1 <= I <= N (e.g. 2/8)" % (index, count))
    files = sorted({_os.fspath(p) for p in paths}, key=lambda p: _pathlib.PurePath(p).parts)
    return files[index - 1::count]
