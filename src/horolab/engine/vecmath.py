"""Branch-free elementary functions that the compiler can vectorise across clocks.

numba calls the C library for ``math.sin``, ``math.log`` and ``math.exp``; a call
stops LLVM from vectorising the loop over clocks in :mod:`horolab.engine.lanes`.
These versions are straight-line code (range reduction by bit manipulation or
rounding, then a fixed polynomial, selects instead of branches), so the loop
becomes SIMD. Accuracy, tested against numpy on dense grids and random points:

* :func:`exp_neg` — relative error ≤ 10⁻¹⁵ on [−708, 0], exactly 0 below;
* :func:`sin_poly` — absolute error ≤ 3·10⁻¹⁶ for |x| ≤ 10 (Cody–Waite reduction
  by π; it degrades like |x|·10⁻¹⁷ for larger arguments);
* :func:`sin_small` — the same for |x| ≤ 1 without the reduction (fewer operations),
  and :func:`sin_lane`, which picks one of the two by |x|.

Every function is compiled with ``error_model="numpy"`` (no Python-style
zero-division checks, which would also block vectorisation) and without
fast-math, so the vector and scalar versions of a loop give identical bits; fused
multiply-adds are explicit (:func:`fma`, correctly rounded in both versions).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

LN2_HI = 6.93147180369123816490e-01  # ln 2 split for exact k·ln2 (fdlibm)
LN2_LO = 1.90821492927058770002e-10
INV_LN2 = 1.0 / math.log(2.0)
PI_HI = 3.141592653589793116  # π = PI_HI + PI_LO to ~1e-32
PI_LO = 1.2246467991473532e-16
INV_PI = 1.0 / math.pi
ROUND_MAGIC = 1.5 * 2.0**52  # x + this rounds x (|x| < 2⁵¹) to an integer, held in the low bits

_FLAGS = {"cache": True, "nogil": True, "inline": "always", "error_model": "numpy"}


@intrinsic
def bits_of(typingctx, x):
    """The IEEE-754 bits of a float64, as an int64 (a bit cast, no conversion)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def float_of(typingctx, x):
    """The float64 whose IEEE-754 bits are the int64 ``x`` (inverse of :func:`bits_of`)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


#: the bits of 2⁵²: OR-ed onto an unsigned integer below 2⁵², the bits of 2⁵² + u
EXP52_BITS = np.uint64(0x4330000000000000)


@njit(**_FLAGS)
def biased_float(u):
    """2⁵² + u as a double, exactly, for an unsigned integer u < 2⁵²: the bits of 2⁵²
    with u in the mantissa. Subtracting a constant then gives u's value, without an
    integer-to-float conversion (AVX2 has none for 64-bit lanes, so the compiler would
    convert lane by lane)."""
    return float_of(np.int64(u | EXP52_BITS))


@intrinsic
def fma(typingctx, a, b, c):
    """a·b + c with one rounding (LLVM's fma intrinsic; one instruction, SIMD-able)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(d, [d, d, d]), "llvm.fma.f64"
        )
        return builder.call(fn, args)

    return sig, codegen


def _host_has_avx512() -> bool:
    from llvmlite import binding

    try:
        return bool(binding.get_host_cpu_features().get("avx512f", False))
    except RuntimeError:  # a host LLVM cannot describe
        return False


@intrinsic
def prefer_wide_vectors(typingctx):
    """Let the loop vectoriser use the widest registers in the calling function.

    LLVM's x86 tuning prefers 256-bit vectors even where AVX-512 exists (clang's
    ``-mprefer-vector-width``); this sets the function's ``prefer-vector-width``
    attribute to 512 on an AVX-512 host, so a loop over lanes runs 8 doubles per
    instruction. Only this function's code generation changes (no other numba
    function in the process, and no result: lanes are independent).
    """
    sig = types.none()

    def codegen(context, builder, signature, args):
        if _host_has_avx512():
            # llvmlite's attribute set admits only flag attributes; a string
            # attribute is written into the function header as it stands
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return sig, codegen


@njit(**_FLAGS)
def exp_neg(x):
    """e^x for x ≤ 0 (x = k·ln2 + r, |r| ≤ ln2/2, Taylor to r^13); 0 below −708."""
    xc = max(x, -708.0)
    k = math.floor(xc * INV_LN2 + 0.5)
    kf = float(k)
    r = fma(-kf, LN2_LO, fma(-kf, LN2_HI, xc))
    p = 1.0 / 6227020800.0
    p = fma(p, r, 1.0 / 479001600.0)
    p = fma(p, r, 1.0 / 39916800.0)
    p = fma(p, r, 1.0 / 3628800.0)
    p = fma(p, r, 1.0 / 362880.0)
    p = fma(p, r, 1.0 / 40320.0)
    p = fma(p, r, 1.0 / 5040.0)
    p = fma(p, r, 1.0 / 720.0)
    p = fma(p, r, 1.0 / 120.0)
    p = fma(p, r, 1.0 / 24.0)
    p = fma(p, r, 1.0 / 6.0)
    p = fma(p, r, 0.5)
    p = 1.0 + fma(r * r, p, r)
    scale = float_of((np.int64(k) + 1023) << 52)
    return p * scale if x >= -708.0 else 0.0


# Taylor coefficients of sin r / r in powers of r², c0..c11 (1/(2i+1)! with signs)
_S = [(-1.0) ** i / math.factorial(2 * i + 1) for i in range(12)]
S0, S1, S2, S3, S4, S5, S6, S7, S8, S9, S10, S11 = _S


@njit(**_FLAGS)
def _sin_terms(r):
    """The pieces of sin r / r − 1 = Σ c_i x^i (x = r²) by Estrin's scheme (a tree of
    fused multiply-adds, depth 4 instead of Horner's 11: sin α sits on the dependency
    chain from one step to the next): x, x², x⁸, the sum through x^7 (c1..c7) and
    c8 + c9·x."""
    x = r * r
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    a0 = S1 * x  # the series less its leading 1 (added back exactly at the end)
    a1 = fma(S3, x, S2)
    a2 = fma(S5, x, S4)
    a3 = fma(S7, x, S6)
    a4 = fma(S9, x, S8)
    b0 = fma(a1, x2, a0)
    b1 = fma(a3, x2, a2)
    lo = fma(b1, x4, b0)  # −x/6 + … through x^7
    return x, x2, x8, lo, a4


@njit(**_FLAGS)
def _sin_reduced(r):
    """sin r for |r| ≤ π/2: Taylor series to r^23 (truncation < 2e-19)."""
    x, x2, x8, lo, a4 = _sin_terms(r)
    b2 = fma(fma(S11, x, S10), x2, a4)
    # sin r = r·(1 + lo + x^8·b2), with the leading 1 exact: r + r·(lo + x^8·b2)
    return fma(r, fma(b2, x8, lo), r)


@njit(**_FLAGS)
def sin_poly(x):
    """sin x: x = kπ + r with |r| ≤ π/2 (two-part π), sin x = (−1)^k sin r.

    k = x/π rounded to the nearest integer by adding 1.5·2⁵² (the sum's last bits
    are k; valid for |x| < 2⁵¹π): two operations where floor and two conversions
    would take five, and sin α is on the step-to-step dependency chain.
    """
    t = fma(x, INV_PI, ROUND_MAGIC)
    kf = t - ROUND_MAGIC
    r = fma(-kf, PI_LO, fma(-kf, PI_HI, x))
    s = _sin_reduced(r)
    return -s if (bits_of(t) & 1) else s


#: |x| up to which :func:`sin_small` holds
SIN_SMALL_MAX = 1.0


@njit(**_FLAGS)
def sin_small(x):
    """sin x for |x| ≤ SIN_SMALL_MAX = 1 (57°): the series to x^17 (truncation
    < 1/19! = 8·10⁻¹⁸, a tenth of the last bit), with no range reduction.

    A clock's pendulum swings far inside this range; the lane kernel flags a step
    whose angle leaves it, and that step is redone with :func:`sin_lane`.
    """
    _, _, x8, lo, _ = _sin_terms(x)
    return fma(x, fma(S8, x8, lo), x)


@njit(**_FLAGS)
def sin_lane(x):
    """sin x as the lane kernel defines it: :func:`sin_small` where |x| ≤ 1, else
    :func:`sin_poly` (both within 1.5 ulp; this fixes which bits a lane gets)."""
    return sin_small(x) if abs(x) <= SIN_SMALL_MAX else sin_poly(x)
