"""numba kernel of cosim.master.compiled_loop: one chunk of macro steps, mirroring cosim.master.coupling.Coupling
(outputs_of, pull, gather, send), cosim.master.algorithms (Gauss-Seidel, Jacobi),
cosim.master.manipulators.InputSignals.apply and cosim.master.observers.Recorder.sample call for call, through the
components' NativeCalls (cosim.master.fmu_interface). Imported only when the compiled loop runs (it needs numba).

The run's fixed arrays come as one record (cosim.master.compiled_layout.KernelArrays, `a` below). Compiled without
numba's reference counting (_nrt=False): every array is owned by the caller and nothing is allocated here, and the
counting of the array views passed between these functions cost about 1 us per macro step (20x the loop's own
work with trivial FMUs)."""
from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from cosim.master.compiled_layout import (ERR_CODE, ERR_COMPONENT, ERR_INDEX, ERR_STATUS, ERR_STEP, ERR_STEPPING,
                                          GET_FAILED, NAN_OUTPUT, SET_FAILED, SIGNAL_SET_FAILED, STEP_FAILED, STOPPED)


@intrinsic
def _call_real_access(typingctx, function, component, vrs, n, values):
    """NativeCalls.get_real / set_real(component, vrs, n, values) through the function's address (64-bit args)."""
    signature = types.int32(types.int64, types.int64, types.int64, types.int64, types.int64)

    def codegen(context, builder, sig, args):
        i64 = ir.IntType(64)
        pointer = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(32), [i64] * 4).as_pointer())
        return builder.call(pointer, args[1:])

    return signature, codegen


@intrinsic
def _call_do_step(typingctx, function, component, t, h, no_set_prior):
    """NativeCalls.do_step(component, t, h, no state restore before t) through the function's address."""
    signature = types.int32(types.int64, types.int64, types.float64, types.float64, types.int32)

    def codegen(context, builder, sig, args):
        i64, f64, i32 = ir.IntType(64), ir.DoubleType(), ir.IntType(32)
        pointer = builder.inttoptr(args[0], ir.FunctionType(i32, [i64, f64, f64, i32]).as_pointer())
        return builder.call(pointer, args[1:])

    return signature, codegen


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _fail(err, code, n, i, status, index):
    err[ERR_CODE], err[ERR_STEP], err[ERR_COMPONENT], err[ERR_STATUS], err[ERR_INDEX] = code, n, i, status, index
    return False


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _outputs_of(i, n, a):
    """Coupling.outputs_of: read component i's published values unless they are fresh; refuse a NaN."""
    if a.fresh[i]:
        return True
    count = a.out_len[i]
    if count:
        s = a.out_start[i]
        status = _call_real_access(a.get_fn[i], a.comps[i], a.out_vr.ctypes.data + 4 * s, count,
                                   a.out_vals.ctypes.data + 8 * s)
        if status > 1:
            return _fail(a.err, GET_FAILED, n, i, status, 0)
        for k in range(count):
            if a.out_vals[s + k] != a.out_vals[s + k]:
                return _fail(a.err, NAN_OUTPUT, n, i, 0, k)
    a.fresh[i] = 1
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _gather(i, n, a):
    """Compute component i's connected inputs (gain * source output + offset) into in_vals (Coupling.gather)."""
    for w in range(a.w_start[i], a.w_start[i] + a.w_len[i]):
        src = a.w_src[w]
        if not _outputs_of(src, n, a):
            return False
        a.in_vals[a.in_start[i] + a.w_j[w]] = a.w_gain[w] * a.out_vals[a.out_start[src] + a.w_slot[w]] + a.w_off[w]
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _send(i, n, a):
    """Set component i's inputs from in_vals (Coupling.send)."""
    if a.w_len[i]:
        status = _call_real_access(a.set_fn[i], a.comps[i], a.in_vr.ctypes.data + 4 * a.in_start[i], a.in_len[i],
                                   a.in_vals.ctypes.data + 8 * a.in_start[i])
        if status > 1:
            return _fail(a.err, SET_FAILED, n, i, status, 0)
    a.fresh[i] = 0
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _pull(i, n, a):
    """Coupling.pull: set component i's connected inputs to gain * source output + offset."""
    if a.w_len[i] == 0:
        return True
    return _gather(i, n, a) and _send(i, n, a)


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _step(i, n, t, a):
    """do_step of component i from t [s] by its step_multiple * h [s] (FmuInstance.do_step + mark_stepped):
    slave_time[i] is t while it runs (errors name it) and t + step after; err[ERR_STEPPING] = i (the timeout
    names it)."""
    a.err[ERR_STEPPING] = i
    a.slave_time[i] = t
    step = a.multiples[i] * a.h
    status = _call_do_step(a.step_fn[i], a.comps[i], t, step, 1)
    if status > 1:
        return _fail(a.err, STEP_FAILED, n, i, status, 0)
    a.slave_time[i] = t + step
    a.fresh[i] = 0
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _grid(n, n0, times, tick0, tick_step, denominator):
    """t_n [s]: TimeGrid's (tick0 + n*tick_step) / denominator, in float64 when every integer is below 2**53
    (converted exactly, divided with correct rounding: Python's int / int), else from times[n - n0]."""
    if denominator:
        return float(tick0 + n * tick_step) / float(denominator)
    return times[n - n0]


@njit(cache=True, _nrt=False, nogil=True, error_model="numpy")
def run_chunk(a, n0, n1, times, tick0, tick_step, denominator, sig_vals, rows):
    """Macro steps n0 .. n1-1 of the run whose arrays are `a` (KernelArrays) at t_n = (tick0 + n*tick_step) /
    denominator, or, with denominator 0, at times[n - n0] (times[-1] the end); sig_vals[k] the signals' values at
    step n0 + k; returns the rows recorded into `rows`. Before each step, a.stop[0] = 1 (a signal or the timeout,
    see cosim.platform.interrupts.StopFlag.mirror) ends the chunk there with the code STOPPED. On a failure a.err
    holds the code, step, component, status and index (compiled_layout.ERR_*) and the rows so far are returned."""
    n_slaves = a.comps.shape[0]
    n_signals = a.sig_slave.shape[0]
    done = 0
    every = a.every
    record_at = (n0 // every + 1) * every - 1  # the next n with (n + 1) % every == 0: Recorder.sample(t_next)
    for n in range(n0, n1):
        if a.stop[0]:
            _fail(a.err, STOPPED, n, 0, 0, 0)
            return done
        k = n - n0
        t = _grid(n, n0, times, tick0, tick_step, denominator)
        for g in range(n_signals):  # signals (InputSignals.apply): set the driven inputs to their values at t
            i = a.sig_slave[g]
            s = a.sig_start[g]
            status = _call_real_access(a.set_fn[i], a.comps[i], a.sig_vr.ctypes.data + 4 * s, a.sig_len[g],
                                       sig_vals.ctypes.data + 8 * (k * sig_vals.shape[1] + s))
            if status > 1:
                _fail(a.err, SIGNAL_SET_FAILED, n, i, status, 0)
                return done
            a.fresh[i] = 0
        everyone = True
        if not a.single_rate:
            for i in range(n_slaves):
                a.due[i] = 1 if n % a.multiples[i] == 0 else 0
                everyone = everyone and a.due[i] == 1
        if a.jacobi:
            for i in range(n_slaves):  # gather: every connected output is read before any input is set
                if a.due[i] and not _gather(i, n, a):
                    return done
            for i in range(n_slaves):  # send
                if a.due[i] and not _send(i, n, a):
                    return done
            for i in range(n_slaves):
                if a.due[i] and not _step(i, n, t, a):
                    return done
        else:
            for p in range(a.order.shape[0]):
                i = a.order[p]
                if a.due[i]:
                    if not _pull(i, n, a):
                        return done
                    if not _step(i, n, t, a):
                        return done
            if everyone:
                for p in range(a.settle.shape[0]):
                    if not _pull(a.settle[p], n, a):
                        return done
        if n == record_at:
            record_at += every
            for c in range(a.rec_comp.shape[0]):
                if not _outputs_of(a.rec_comp[c], n, a):
                    return done
            rows[done, 0] = _grid(n + 1, n0, times, tick0, tick_step, denominator)
            for c in range(a.rec_comp.shape[0]):
                rows[done, c + 1] = a.out_vals[a.out_start[a.rec_comp[c]] + a.rec_slot[c]]
            done += 1
    return done
