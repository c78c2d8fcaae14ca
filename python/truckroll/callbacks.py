"""fmi2CallbackFunctions with a Python logger, without fmpy's `addLoggerProxy`.

The FMI logger is variadic, which ctypes cannot receive. Our FMUs (like most) send
`logger(env, name, status, category, "%s", text)`; on the x86-64 and AArch64 Linux calling
conventions the first variadic pointer arrives where a sixth fixed parameter would, so a
six-parameter callback reads `text` (dereferenced only when the format is exactly "%s"; any
other format is recorded as it is). fmpy's own `addLoggerProxy` is NOT used: it keeps one
process-wide pointer to the last Python logger it was given, so a logger that has been
garbage-collected is still called by every proxied callback struct (a segmentation fault).
"""
import ctypes
from ctypes import c_int, c_void_p

LOGGER6 = ctypes.CFUNCTYPE(None, c_void_p, ctypes.c_char_p, c_int, ctypes.c_char_p,
                           ctypes.c_char_p, c_void_p)


def make_callbacks(sink: list):
    """An fmi2CallbackFunctions whose logger appends (status, category, message) to `sink`.
    Keep the returned struct alive as long as the instance."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions)

    def logger(env, instance, status, category, fmt, arg0):
        fmt = fmt or b""
        text = ctypes.string_at(arg0) if (fmt == b"%s" and arg0) else fmt
        sink.append((int(status), (category or b"").decode(errors="replace"),
                     text.decode(errors="replace")))

    thunk = LOGGER6(logger)
    cb = fmi2CallbackFunctions()
    # Same C signature up to the variadic part: cast the six-parameter thunk.
    cb.logger = ctypes.cast(thunk, type(cb.logger))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb._keep = thunk  # ctypes Structures accept extra Python attributes: keeps the thunk alive
    return cb
