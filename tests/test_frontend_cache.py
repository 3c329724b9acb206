"""The memoised frontend steps (taichi_sph/platform/frontend_cache.py) return exactly what Taichi's own
functions return, so the compiled kernels and their offline-cache keys do not change."""
import inspect
import textwrap

import numpy as np

from taichi_sph.platform import frontend_cache


def _muscl_solver_with_walls():
    from taichi_sph.engine.config import SolverConfig
    from taichi_sph.engine.particles import FLUID, WALL
    from taichi_sph.engine.solver import Solver
    n = 10
    x = np.stack(np.meshgrid(np.arange(n) * 0.1, np.arange(n) * 0.1), axis=-1).reshape(-1, 2) + 0.5
    kind = np.where(x[:, 1] < 0.65, WALL, FLUID)
    cfg = SolverConfig(dp=0.1, c0=10.0, domain_lo=(0.0, 0.0), domain_hi=(2.0, 2.0), beta="new", muscl=True,
                       nu=1e-3, body_force=(0.5, 0.0), collect_beta_stats=True)
    return Solver(cfg, x, np.zeros_like(x), np.full(n * n, 1000.0), kind)


def test_every_position_text_is_taichi_own(monkeypatch):
    """Every source-position text built while a MUSCL solver with walls compiles, memoised or
    not, equals the one Taichi's get_pos_info builds; and the memo is used."""
    from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
    assert frontend_cache.enable()
    memoised = ASTTransformerContext.get_pos_info
    original = memoised.__wrapped__
    seen, differ = [], []

    def checked(self, node):
        text = memoised(self, node)
        seen.append(text)
        if text != original(self, node):
            differ.append((self.file, getattr(node, "lineno", None)))
        return text
    monkeypatch.setattr(ASTTransformerContext, "get_pos_info", checked)
    solver = _muscl_solver_with_walls()
    solver.initialize()
    assert len(seen) > 1000  # the kernels were compiled here, through the memo
    assert len(set(seen)) < len(seen)  # ti.funcs inlined at several call sites: the same texts again
    assert differ == []


def test_source_lines_and_fill_are_inspect_and_textwrap_own():
    from taichi.lang import kernel_impl
    assert frontend_cache.enable()
    fn = _muscl_solver_with_walls
    lines, start = kernel_impl.getsourcelines(fn)
    assert (lines, start) == inspect.getsourcelines(fn)
    lines.append("changed by a caller")  # each caller gets its own list
    assert kernel_impl.getsourcelines(fn) == inspect.getsourcelines(fn)
    assert kernel_impl.getsourcefile(fn) == inspect.getsourcefile(fn)
    line = "\tx = y  +\tz   # a comment " + "w" * 100
    for _ in range(2):  # computed, then memoised
        assert kernel_impl.textwrap.fill(line, tabsize=4, width=9999) == textwrap.fill(line, tabsize=4, width=9999)
        assert kernel_impl.textwrap.fill(line, width=30) == textwrap.fill(line, width=30)
    assert kernel_impl.textwrap.dedent is textwrap.dedent


def _plus_one(x):
    return x + 1


def _times_thousand(x):
    return x * 1000


def test_a_function_whose_code_is_swapped_is_read_again():
    """IPython's autoreload swaps a function's code in place: its source is read again."""
    from taichi.lang import kernel_impl
    assert frontend_cache.enable()
    fn = lambda x: x  # noqa: E731 - a function of its own, to swap the code of
    fn.__code__ = _plus_one.__code__
    assert "x + 1" in "".join(kernel_impl.getsourcelines(fn)[0])
    fn.__code__ = _times_thousand.__code__
    assert "x * 1000" in "".join(kernel_impl.getsourcelines(fn)[0])
    assert kernel_impl.getsourcelines(fn) == inspect.getsourcelines(_times_thousand)


# That the memoised frontend builds the IR of Taichi's own (every kernel of a scheme compiled
# without the memos comes from the offline cache with them): tests/test_compile_once.py,
# test_the_memoised_frontend_leaves_the_offline_cache_keys_unchanged, on the compilation that
# file makes anyway.


def test_the_internals_are_those_it_was_written_for():
    """Fails when Taichi's frontend changes what the memos stand in for: its version, the
    source of get_pos_info, or how kernel_impl reads and fills a kernel's source lines."""
    import hashlib

    import taichi
    from taichi.lang import kernel_impl
    from taichi.lang.ast import ast_transformer_utils as utils
    assert frontend_cache.supported_taichi() and tuple(taichi.__version__)[:2] == frontend_cache.WRITTEN_FOR
    src = inspect.getsource(utils.ASTTransformerContext.get_pos_info)
    assert hashlib.sha1(src.encode()).hexdigest() == frontend_cache.INTERNALS_SHA1["ASTTransformerContext.get_pos_info"]
    text = inspect.getsource(kernel_impl)
    assert "from taichi.lang._wrap_inspect import getsourcefile, getsourcelines" in text
    assert "src = [textwrap.fill(line, tabsize=4, width=9999) for line in src]" in text


def test_another_taichi_version_gets_no_memos(monkeypatch):
    import taichi
    monkeypatch.setattr(frontend_cache, "_enabled", False)
    monkeypatch.setattr(taichi, "__version__", (1, 8, 0))
    assert not frontend_cache.supported_taichi()
    assert frontend_cache.enable() is False
