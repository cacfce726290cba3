"""numba's inliner, without its repeated front end: compile time, not code, changes.

A function compiled with ``inline="always"`` is inlined into its caller as numba IR.
For every call site, numba (0.59–0.68 at least) runs the callee's whole untyped
pipeline again — bytecode analysis, its own inlining of *its* callees, and so on down
— although the result does not depend on the call site (untyped passes see no
argument types) and the inliner copies the IR before it changes it
(``InlineWorker.inline_ir``). The lane kernel's loops call small helpers (an index,
a step, a sine) at dozens of sites, nested several deep, so this front end was most
of its compile time: 87 of the 116 s one dynamics loop took. Most of that went
into deep copies: the inliner copies the callee block by block, and every block's
variables drag the whole scope of the function along, so the scope was copied once
per block.

:func:`install` memoises the callee's untyped IR per process, keyed by the function
and everything the untyped passes read (the SSA flag, the compiler's flags and
locals, the pipeline class), lets the inliner's block copies share one memo, and
spares the second copy of the callee that the untyped pass discards
(:class:`_SharedMemoCopy`). The IR inlined is the same, so is the machine code; only
the redundant work goes. If numba's inliner does not look as expected, nothing is
changed.
"""

from __future__ import annotations

import functools


@functools.cache
def install() -> None:
    """Memoise ``InlineWorker.run_untyped_passes`` (once per process)."""
    try:
        from numba.core.inline_closurecall import InlineWorker
    except ImportError:  # pragma: no cover - another numba layout
        return
    original = getattr(InlineWorker, "run_untyped_passes", None)
    if original is None or getattr(original, "_horolab_memo", False):  # pragma: no cover
        return
    memo: dict = {}

    @functools.wraps(original)
    def run_untyped_passes(self, func, enable_ssa=False):
        try:
            key = (
                func,
                func.__code__,
                enable_ssa,
                type(self.pipeline),
                self.typingctx,
                self.targetctx,
                repr(sorted(self.flags.values().items())),
                repr(sorted((self.locals or {}).items())),
            )
            hash(key)
        except Exception:  # an unhashable part: compile as numba would
            return original(self, func, enable_ssa)
        ir = memo.get(key)
        if ir is None:
            ir = memo[key] = original(self, func, enable_ssa)
        else:
            # the side effect the original has on the caller's flags
            self.flags.enable_ssa = enable_ssa
        return ir

    run_untyped_passes._horolab_memo = True
    InlineWorker.run_untyped_passes = run_untyped_passes

    import copy

    from numba.core import inline_closurecall as icc

    if getattr(icc, "copy", None) is not copy or not hasattr(InlineWorker, "inline_ir"):
        return  # pragma: no cover - another numba layout
    inline_ir = InlineWorker.inline_ir

    @functools.wraps(inline_ir)
    def inline_ir_shared_memo(self, *args, **kwargs):
        icc.copy = _SharedMemoCopy(getattr(self, "_horolab_untyped", False))
        try:
            return inline_ir(self, *args, **kwargs)
        finally:
            icc.copy = copy

    InlineWorker.inline_ir = inline_ir_shared_memo

    inline_function = getattr(InlineWorker, "inline_function", None)
    if inline_function is None:  # pragma: no cover - another numba layout
        return

    @functools.wraps(inline_function)
    def inline_function_once(self, *args, **kwargs):
        # the untyped pass's route (``inline="always"``): its caller drops the copy
        # ``inline_ir`` returns of the callee as it was before inlining
        self._horolab_untyped = True
        try:
            return inline_function(self, *args, **kwargs)
        finally:
            self._horolab_untyped = False

    InlineWorker.inline_function = inline_function_once


class _SharedMemoCopy:
    """The ``copy`` module as ``inline_ir`` sees it during one call: its deep copies of
    the callee's blocks share one memo, so the callee's scope (every variable of the
    function, which each block's variables point to) is copied once per inlining
    rather than once per block; the blocks come out as one consistent copy.

    ``inline_ir`` copies the callee twice: the copy it inlines, and a copy of that
    copy, "unmutated", which it returns beside the new blocks. The untyped inlining
    pass (``InlineInlinables``, through ``inline_function``) discards that second
    copy, so on its route (``untyped``) a block this object has made is handed back
    as it is rather than copied again: about a fifth of a lane kernel's compile time
    went into these copies, half of it into the discarded one."""

    def __init__(self, untyped: bool = False) -> None:
        import copy

        self._copy = copy
        self._memo: dict = {}
        self._untyped = untyped
        self._made: set[int] = set()

    def deepcopy(self, x, memo=None):
        if memo is not None:
            return self._copy.deepcopy(x, memo)
        if self._untyped and id(x) in self._made:
            return x
        y = self._copy.deepcopy(x, self._memo)
        self._made.add(id(y))
        return y

    def __getattr__(self, name):
        return getattr(self._copy, name)
