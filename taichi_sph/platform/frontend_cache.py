"""Memoised steps of Taichi's Python frontend, which dominates a run whose kernels the offline
cache already holds.

Taichi turns every kernel, and every ti.func at every call site, from Python source into its
IR before it can look the kernel up in the offline cache. Most of that time goes to three pure
steps repeated for the same source: finding and reading a function's source lines, re-filling
each line (textwrap.fill), and building each expression's source-position text for error
messages (ASTTransformerContext.get_pos_info, a TextWrapper per node). Measured on Poiseuille
dp 0.04 with MUSCL, the kernels in the cache: 1.9 s of frontend against 0.1 s of cache loads.

`enable()` memoises those three steps. Each memo returns what Taichi's own function returns for
the same inputs (computed by it on the first call), so the IR, the offline-cache keys and the
error messages are unchanged; tests/test_frontend_cache.py checks that. The memos are keyed by
everything the functions read, and they outlive ti.init, so a warm worker's later schemes find
most positions already built.

Written against Taichi 1.7 (WRITTEN_FOR): on any other version enable() does nothing, nor on a
1.7 without these internals, and TAICHI_SPH_FRONTEND_CACHE=0 in the environment turns it off (to
compare, or to rule it out). tests/test_frontend_cache.py fails when the internals it memoises
change their source (INTERNALS_SHA1).
"""
import functools
import os
import textwrap
import types

_enabled = False
WRITTEN_FOR = (1, 7)  # the Taichi major.minor whose frontend internals these memos reproduce
# sha1 of inspect.getsource of what the memos stand in for, on Taichi 1.7.4
INTERNALS_SHA1 = {"ASTTransformerContext.get_pos_info": "e5efd236a7f72457d95adf8556598e8e1c88be5d"}
POSITION_TYPES = ("For", "While", "FunctionDef", "If")  # get_pos_info reads body[0] of these


def enable():
    """Installs the memos (idempotent); returns whether they are installed."""
    global _enabled
    if _enabled:
        return True
    if os.environ.get("TAICHI_SPH_FRONTEND_CACHE", "1") == "0" or not supported_taichi():
        return False
    try:
        from taichi.lang import kernel_impl
        from taichi.lang.ast import ast_transformer_utils as utils
    except ImportError:
        return False
    context = getattr(utils, "ASTTransformerContext", None)
    if (context is None or not hasattr(context, "get_pos_info") or getattr(kernel_impl, "textwrap", None) is not textwrap
            or not all(callable(getattr(kernel_impl, name, None)) for name in ("getsourcefile", "getsourcelines"))):
        return False
    kernel_impl.getsourcefile = _memo_by_function(kernel_impl.getsourcefile)
    kernel_impl.getsourcelines = _memo_lines(kernel_impl.getsourcelines)
    kernel_impl.textwrap = _textwrap_with_memo_fill()
    context.get_pos_info = _memo_positions(context.get_pos_info)
    _enabled = True
    return True


def supported_taichi():
    """Whether the installed Taichi is the version these memos were written for."""
    try:
        import taichi
        version = tuple(taichi.__version__)
    except (ImportError, TypeError):
        return False
    return version[:2] == WRITTEN_FOR


def _memo_by_function(fn):
    """fn(function) memoised on the function object and its code object: a function whose code
    is swapped in place (IPython's autoreload) is read again. (A source file edited under a
    running function without a reload is not: Taichi would then compile the new text.)"""
    memo = {}

    @functools.wraps(fn)
    def memoised(obj):
        try:
            key = (obj, getattr(obj, "__code__", None))
            return memo[key]
        except KeyError:
            memo[key] = result = fn(obj)
            return result
        except TypeError:  # unhashable: not memoised
            return fn(obj)
    return memoised


def _memo_lines(fn):
    """getsourcelines memoised on the function object; each caller gets its own list."""
    def read(obj):
        lines, start = fn(obj)
        return tuple(lines), start
    inner = _memo_by_function(read)

    @functools.wraps(fn)
    def memoised(obj):
        lines, start = inner(obj)
        return list(lines), start
    return memoised


def _textwrap_with_memo_fill():
    """A stand-in for the textwrap module inside kernel_impl: fill memoised, the rest textwrap's."""
    module = types.ModuleType("textwrap")
    module.__dict__.update({k: v for k, v in vars(textwrap).items() if not k.startswith("__")})
    fill = functools.lru_cache(maxsize=1 << 16)(textwrap.fill)

    def memo_fill(text, width=70, **kwargs):
        return fill(text, width, **kwargs)
    module.fill = memo_fill
    return module


def _memo_positions(get_pos_info):
    """ASTTransformerContext.get_pos_info memoised on everything it reads: the file, the line
    offset, the function's name, the indent, the node's span and type (with its body's first
    line for compound statements), and the source lines of that span."""
    memo = {}

    @functools.wraps(get_pos_info)
    def memoised(self, node):
        try:
            lo, hi = node.lineno, node.end_lineno
            kind = type(node).__name__
            body0 = node.body[0].lineno if kind in POSITION_TYPES else None
            key = (self.file, self.lineno_offset, self.func.func.__name__, self.indent, lo, hi,
                   node.col_offset, node.end_col_offset, kind, body0, tuple(self.src[lo - 1:hi]))
        except (AttributeError, IndexError, TypeError):
            return get_pos_info(self, node)
        try:
            return memo[key]
        except KeyError:
            memo[key] = text = get_pos_info(self, node)
            return text
    return memoised
