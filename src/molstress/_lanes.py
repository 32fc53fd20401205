"""Four-lane masks and their compression, which numba cannot write and LLVM does not vectorise
from a loop: keeping the entries of a row that pass a test, in order (AVX-512's vcompresspd and
vpcompressq, one instruction for four entries; LLVM expands them on other machines), and the
test of four points against one neighbour candidate (the list builds' gather).

In compiled code each function is a few LLVM instructions (``numba.extending.intrinsic``,
written with llvmlite, numba's own code generator); with numba off (``NUMBA_DISABLE_JIT``) the
same name runs a Python twin. Arrays are 1-D and C-contiguous, float64 or int64; offsets are
not checked against the arrays' lengths: the callers' loops keep them inside.
"""

import numba as nb
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

#: entries per mask: four float64 fill the 256-bit vectors the compiled loops use (eight, in
#: 512-bit registers, made the WCSPH density pass slower, not faster)
LANES = 4

_I64 = ir.IntType(64)


def _address(context, builder, arytype, ary, offset):
    """The address of entry ``offset`` of a 1-D array."""
    return builder.gep(context.make_array(arytype)(context, builder, ary).data, [offset])


def _vector_at(context, builder, arytype, ary, offset):
    """The LANES entries of a 1-D array from ``offset`` as an LLVM vector."""
    vty = ir.VectorType(context.get_data_type(arytype.dtype), LANES)
    ptr = _address(context, builder, arytype, ary, offset)
    return builder.load(builder.bitcast(ptr, vty.as_pointer()), align=8)


def _splat(builder, value, lane_type):
    vty = ir.VectorType(lane_type, LANES)
    v = builder.insert_element(ir.Constant(vty, ir.Undefined), value,
                               ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(ir.IntType(32), LANES),
                                                    [0] * LANES))


def _row_arrays(*arys):
    return all(isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C" for a in arys)


@intrinsic
def _inside_bits(typingctx, r2, q, H2, idx, iq, i):
    if not (_row_arrays(r2, idx) and r2.dtype == types.float64 and idx.dtype == types.int64):
        return None
    sig = types.uint64(r2, q, H2, idx, iq, i)

    def codegen(context, builder, signature, args):
        r2_v, q_v, H2_v, idx_v, iq_v, i_v = args
        d = _vector_at(context, builder, signature.args[0], r2_v, q_v)
        j = _vector_at(context, builder, signature.args[3], idx_v, iq_v)
        H2_d = context.cast(builder, H2_v, signature.args[2], types.float64)
        i_d = context.cast(builder, i_v, signature.args[5], types.int64)
        inside = builder.fcmp_ordered("<", d, _splat(builder, H2_d, ir.DoubleType()))
        pair = builder.icmp_signed("!=", j, _splat(builder, i_d, _I64))
        bits = builder.bitcast(builder.and_(inside, pair), ir.IntType(LANES))
        return builder.zext(bits, _I64)

    return sig, codegen


@intrinsic
def _near_bits(typingctx, p0, p1, x0, x1, wrap0, wrap1, H2):
    if not (_row_arrays(p0, p1, H2)
            and p0.dtype == p1.dtype == H2.dtype == types.float64):
        return None
    sig = types.uint64(p0, p1, x0, x1, wrap0, wrap1, H2)

    def codegen(context, builder, signature, args):
        dty = ir.DoubleType()
        start = ir.Constant(_I64, 0)
        r2 = None
        for axis in (0, 1):
            p = _vector_at(context, builder, signature.args[axis], args[axis], start)
            x = context.cast(builder, args[2 + axis], signature.args[2 + axis], types.float64)
            L = context.cast(builder, args[4 + axis], signature.args[4 + axis], types.float64)
            L_v = _splat(builder, L, dty)
            half = _splat(builder, builder.fmul(ir.Constant(dty, 0.5), L), dty)
            # neighbors._cells.min_image, lane by lane: the same bits
            d = builder.fsub(p, _splat(builder, x, dty))
            d = builder.select(builder.fcmp_ordered(">", d, half), builder.fsub(d, L_v), d)
            d = builder.select(builder.fcmp_ordered("<", d, builder.fneg(half)),
                               builder.fadd(d, L_v), d)
            d2 = builder.fmul(d, d)
            r2 = d2 if r2 is None else builder.fadd(r2, d2)
        H2_v = _vector_at(context, builder, signature.args[6], args[6], start)
        bits = builder.bitcast(builder.fcmp_ordered("<", r2, H2_v), ir.IntType(LANES))
        return builder.zext(bits, _I64)

    return sig, codegen


@intrinsic
def _compress(typingctx, src, s, bits, dst, d):
    if not (_row_arrays(src, dst) and src.dtype == dst.dtype
            and src.dtype in (types.float64, types.int64)):
        return None
    sig = types.void(src, s, bits, dst, d)

    def codegen(context, builder, signature, args):
        src_v, s_v, bits_v, dst_v, d_v = args
        v = _vector_at(context, builder, signature.args[0], src_v, s_v)
        mask = builder.bitcast(builder.trunc(bits_v, ir.IntType(LANES)),
                               ir.VectorType(ir.IntType(1), LANES))
        ptr = _address(context, builder, signature.args[3], dst_v, d_v)
        suffix = f"v{LANES}{'f64' if signature.args[0].dtype == types.float64 else 'i64'}"
        fnty = ir.FunctionType(v.type, [v.type, mask.type, v.type])
        # the register form (LLVM 19 on), then a whole store: as fast here as the store form
        # (llvm.masked.compressstore, vcompresspd to memory), which keeps only the kept
        # entries but is microcoded on some AMD machines (not measured here)
        fn = cgutils.get_or_insert_function(builder.module, fnty,
                                            f"llvm.experimental.vector.compress.{suffix}")
        kept = builder.call(fn, [v, mask, ir.Constant(v.type, ir.Undefined)])
        builder.store(kept, builder.bitcast(ptr, v.type.as_pointer()), align=8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _popcount(typingctx, bits):
    sig = types.uint64(bits)

    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_I64, [_I64]),
                                            "llvm.ctpop.i64")
        return builder.call(fn, [args[0]])

    return sig, codegen


def inside_bits(r2, q, H2, idx, iq, i):
    """Bit l (l < LANES) set where r2[q + l] < H2 and idx[iq + l] != i: the candidates of row
    i that are pairs inside the support (r2 [m²] their squared separations, H2 = H²; NaN is
    not inside)."""
    bits = 0
    for lane in range(LANES):
        if r2[q + lane] < H2 and idx[iq + lane] != i:
            bits |= 1 << lane
    return bits


def near_bits(p0, p1, x0, x1, wrap0, wrap1, H2):
    """Bit l (l < LANES) set where the point (p0[l], p1[l]) lies within sqrt(H2[l]) of
    (x0, x1) in the plane: r² = d0² + d1² < H2[l] with d the minimum-image separation p - x
    on axes that wrap at wrap0, wrap1 [m] (inf where one does not), the bits of
    ``neighbors._cells.min_image`` (four points tested against one candidate at once)."""
    bits = 0
    for lane in range(LANES):
        d0 = p0[lane] - x0
        d0 = d0 - wrap0 if d0 > 0.5 * wrap0 else d0
        d0 = d0 + wrap0 if d0 < -(0.5 * wrap0) else d0
        d1 = p1[lane] - x1
        d1 = d1 - wrap1 if d1 > 0.5 * wrap1 else d1
        d1 = d1 + wrap1 if d1 < -(0.5 * wrap1) else d1
        if d0 * d0 + d1 * d1 < H2[lane]:
            bits |= 1 << lane
    return bits


def compress(src, s, bits, dst, d):
    """dst[d:d + popcount(bits)] = the src[s + l] whose bit l is set, in order of l. Compiled,
    all of dst[d:d + LANES] is written (the entries past the kept ones are undefined): those
    slots must exist and may not hold anything still to be read."""
    for lane in range(LANES):
        if bits >> lane & 1:
            dst[d] = src[s + lane]
            d += 1


def popcount(bits):
    """The number of set bits of bits >= 0."""
    return bin(int(bits)).count("1")


@overload(inside_bits)
def _inside_bits_compiled(r2, q, H2, idx, iq, i):
    return lambda r2, q, H2, idx, iq, i: _inside_bits(r2, q, H2, idx, iq, i)


@overload(near_bits)
def _near_bits_compiled(p0, p1, x0, x1, wrap0, wrap1, H2):
    return lambda p0, p1, x0, x1, wrap0, wrap1, H2: _near_bits(p0, p1, x0, x1, wrap0, wrap1,
                                                               H2)


@overload(compress)
def _compress_compiled(src, s, bits, dst, d):
    return lambda src, s, bits, dst, d: _compress(src, s, bits, dst, d)


@overload(popcount)
def _popcount_compiled(bits):
    return lambda bits: _popcount(nb.uint64(bits))
