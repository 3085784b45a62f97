"""numba kernel of cosim.master.compiled_loop: one chunk of macro steps, mirroring cosim.master.coupling.Coupling
(outputs_of, pull, gather, send), cosim.master.algorithms (Gauss-Seidel, both Jacobis),
cosim.master.manipulators.InputSignals.apply and cosim.master.observers.Recorder.sample call for call, through the
components' NativeCalls (cosim.master.fmu_interface): FMI 2.0's or FMI 3.0's functions (NativeCalls.abi, per
component: FMI 3.0's get/set take nValues, its do step writes flags the kernel reads). Imported only when the
compiled loop runs (it needs numba);
numba caches it in the user's cache folder (cosim.platform.numba_cache). `start_run` (at the end) starts a prepared
run in compiled code (cosim.master.compiled_start).

The run's fixed arrays come as one record (cosim.master.compiled_layout.KernelArrays), unpacked once per chunk
into the helpers' arguments: passing the record itself to the inlined helpers made the first compilation take
about 1.7 s of CPU more (4.9 s instead of 3.2 s). Compiled without numba's reference counting (_nrt=False): every
array is owned by the caller and nothing is allocated here, and the counting of the array views passed between
these functions cost about 1 us per macro step (20x the loop's own work with trivial FMUs)."""
from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from cosim.master.compiled_layout import (ERR_CODE, ERR_COMPONENT, ERR_INDEX, ERR_STATUS, ERR_STEP, ERR_STEPPING,
                                          GET_DISCRETE_FAILED, GET_FAILED, NAN_OUTPUT, SET_FAILED, SIGNAL_SET_FAILED,
                                          START_FAILED, STEP_FAILED, STOPPED)
from cosim.platform.numba_cache import in_user_cache

njit = in_user_cache(njit)  # the cache files in the user's cache folder, not beside the package


@intrinsic
def _call_real_access(typingctx, function, component, vrs, n, values):
    """NativeCalls.get_real / set_real / get_integer / get_boolean(component, vrs, n, values) through the function's
    address (64-bit args: the values' address whatever their type)."""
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


@intrinsic
def _call_access3(typingctx, function, component, vrs, n, values):
    """FMI 3.0's get/set of scalars, f(instance, vrs, nvr, values, nValues) with nValues = nvr, through the
    function's address (NativeCalls.abi == 3)."""
    signature = types.int32(types.int64, types.int64, types.int64, types.int64, types.int64)

    def codegen(context, builder, sig, args):
        i64 = ir.IntType(64)
        pointer = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(32), [i64] * 5).as_pointer())
        return builder.call(pointer, [args[1], args[2], args[3], args[4], args[3]])

    return signature, codegen


@intrinsic
def _call_do_step3(typingctx, function, component, t, h, out):
    """FMI 3.0's do step, f(instance, t, h, noSetFMUStatePriorToCurrentPoint = true, &eventHandlingNeeded,
    &terminateSimulation, &earlyReturn, &lastSuccessfulTime), its outputs at out + 0, 1, 2 (bools) and out + 8
    (a double): NativeCalls.step_out, the adapter's own buffer."""
    signature = types.int32(types.int64, types.int64, types.float64, types.float64, types.int64)

    def codegen(context, builder, sig, args):
        i64, f64, i32 = ir.IntType(64), ir.DoubleType(), ir.IntType(32)
        pointer = builder.inttoptr(args[0], ir.FunctionType(i32, [i64, f64, f64, i32, i64, i64, i64, i64])
                                   .as_pointer())
        out = args[4]
        flags = [builder.add(out, ir.Constant(i64, k)) for k in (0, 1, 2, 8)]
        return builder.call(pointer, [args[1], args[2], args[3], ir.Constant(i32, 1), *flags])

    return signature, codegen


@intrinsic
def _load_byte(typingctx, address):
    """The byte at `address` (an FMI 3.0 bool the FMU wrote)."""
    signature = types.int32(types.int64)

    def codegen(context, builder, sig, args):
        byte = builder.load(builder.inttoptr(args[0], ir.IntType(8).as_pointer()))
        return builder.zext(byte, ir.IntType(32))

    return signature, codegen


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _access(abi, function, component, vrs, n, values):
    """A get or set of n values through NativeCalls of FMI version `abi` (2 or 3)."""
    if abi == 3:
        return _call_access3(function, component, vrs, n, values)
    return _call_real_access(function, component, vrs, n, values)


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _fail(err, code, n, i, status, index):
    err[ERR_CODE], err[ERR_STEP], err[ERR_COMPONENT], err[ERR_STATUS], err[ERR_INDEX] = code, n, i, status, index
    return False


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _outputs_of(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, err):
    """Coupling.outputs_of: read component i's published values unless they are fresh; refuse a NaN."""
    if fresh[i]:
        return True
    count = out_len[i]
    if count:
        s = out_start[i]
        status = _access(abi[i], get_fn[i], comps[i], out_vr.ctypes.data + 4 * s, count, out_vals.ctypes.data + 8 * s)
        if status > 1:
            return _fail(err, GET_FAILED, n, i, status, 0)
        for k in range(count):
            if out_vals[s + k] != out_vals[s + k]:
                return _fail(err, NAN_OUTPUT, n, i, 0, k)
    fresh[i] = 1
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _step(i, n, t, h, multiples, abi, comps, step_fn, step_out, slave_time, fresh, err):
    """do_step of component i from t [s] by its step_multiple * h [s] (FmuInstance.do_step + mark_stepped):
    slave_time[i] is t while it runs (errors name it) and t + step after; err[ERR_STEPPING] = i (the timeout
    names it). FMI 3.0: a step that sets any of its flags (terminateSimulation, ...) ends the chunk as a failure
    with its status, which the adapter's native_failed reads with the flags."""
    err[ERR_STEPPING] = i
    slave_time[i] = t
    step = multiples[i] * h
    if abi[i] == 3:
        out = step_out[i]
        status = _call_do_step3(step_fn[i], comps[i], t, step, out)
        if status <= 2 and (_load_byte(out) or _load_byte(out + 1) or _load_byte(out + 2)):
            return _fail(err, STEP_FAILED, n, i, status, 0)
    else:
        status = _call_do_step(step_fn[i], comps[i], t, step, 1)
    if status > 1:
        return _fail(err, STEP_FAILED, n, i, status, 0)
    slave_time[i] = t + step
    fresh[i] = 0
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _grid(n, n0, times, tick0, tick_step, denominator):
    """t_n [s]: TimeGrid's (tick0 + n*tick_step) / denominator, in float64 when every integer is below 2**53
    (converted exactly, divided with correct rounding: Python's int / int), else from times[n - n0]."""
    if denominator:
        return float(tick0 + n * tick_step) / float(denominator)
    return times[n - n0]


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _set_signals(k, n, n_signals, sig_slave, sig_start, sig_len, sig_vr, sig_vals, abi, comps, set_fn, fresh, err):
    """InputSignals.apply: set the driven inputs to their values in row k of sig_vals."""
    for g in range(n_signals):
        i = sig_slave[g]
        s = sig_start[g]
        status = _access(abi[i], set_fn[i], comps[i], sig_vr.ctypes.data + 4 * s, sig_len[g],
                         sig_vals.ctypes.data + 8 * (k * sig_vals.shape[1] + s))
        if status > 1:
            return _fail(err, SIGNAL_SET_FAILED, n, i, status, 0)
        fresh[i] = 0
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _gather(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, in_start, in_vals, w_start, w_len,
            w_j, w_src, w_slot, w_gain, w_off, err):
    """Coupling.gather: compute component i's connected inputs without setting them."""
    for w in range(w_start[i], w_start[i] + w_len[i]):
        src = w_src[w]
        if not _outputs_of(src, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, err):
            return False
        in_vals[in_start[i] + w_j[w]] = w_gain[w] * out_vals[out_start[src] + w_slot[w]] + w_off[w]
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _send(i, n, abi, comps, set_fn, in_vr, in_start, in_len, in_vals, w_len, fresh, err):
    """Coupling.send: set component i's inputs computed by _gather."""
    if w_len[i]:
        status = _access(abi[i], set_fn[i], comps[i], in_vr.ctypes.data + 4 * in_start[i], in_len[i],
                         in_vals.ctypes.data + 8 * in_start[i])
        if status > 1:
            return _fail(err, SET_FAILED, n, i, status, 0)
    fresh[i] = 0
    return True


@njit(cache=True, _nrt=False, nogil=True, error_model="numpy")
def run_chunk(a, n0, n1, times, tick0, tick_step, denominator, sig_vals, rows):
    """Macro steps n0 .. n1-1 of the run whose arrays are `a` (KernelArrays) at t_n = (tick0 + n*tick_step) /
    denominator, or, with denominator 0, at times[n - n0] (times[-1] the end); sig_vals[k] the signals' values at
    step n0 + k (at t_{n+1} for exchange_after, else at t_n); returns the rows recorded into `rows`. Before each
    step, a.stop[0] = 1 (a signal or the timeout, see cosim.platform.interrupts.StopFlag.mirror) ends the chunk
    there with the code STOPPED. single_rate: every
    multiple is 1 and `due` is all ones (the multiples are then not looked at). On a failure a.err holds the code,
    step, component, status and index (compiled_layout.ERR_*) and the rows so far are returned."""
    h, jacobi, exchange_after, order, settle, multiples, single_rate, comps, get_fn, set_fn, step_fn = (
        a.h, a.jacobi, a.exchange_after, a.order, a.settle, a.multiples, a.single_rate, a.comps, a.get_fn, a.set_fn,
        a.step_fn)
    out_vr, out_start, out_len, out_vals, fresh, in_vr, in_start, in_len, in_vals = (
        a.out_vr, a.out_start, a.out_len, a.out_vals, a.fresh, a.in_vr, a.in_start, a.in_len, a.in_vals)
    w_start, w_len, w_j, w_src, w_slot, w_gain, w_off = a.w_start, a.w_len, a.w_j, a.w_src, a.w_slot, a.w_gain, a.w_off
    sig_slave, sig_start, sig_len, sig_vr, rec_comp, rec_slot, every = (
        a.sig_slave, a.sig_start, a.sig_len, a.sig_vr, a.rec_comp, a.rec_slot, a.every)
    slave_time, due, stop, err = a.slave_time, a.due, a.stop, a.err
    abi, step_out = a.abi, a.step_out
    drec_comp, drec_fn, drec_start, drec_len, drec_vr, drec_vals = (
        a.drec_comp, a.drec_fn, a.drec_start, a.drec_len, a.drec_vr, a.drec_vals)
    n_slaves = comps.shape[0]
    n_signals = sig_slave.shape[0]
    done = 0
    record_at = (n0 // every + 1) * every - 1  # the next n with (n + 1) % every == 0: Recorder.sample(t_next)
    for n in range(n0, n1):
        if stop[0]:
            _fail(err, STOPPED, n, 0, 0, 0)
            return done
        k = n - n0
        t = _grid(n, n0, times, tick0, tick_step, denominator)
        if not exchange_after and not _set_signals(k, n, n_signals, sig_slave, sig_start, sig_len, sig_vr, sig_vals,
                                                   abi, comps, set_fn, fresh, err):
            return done
        everyone = True
        if not single_rate:
            for i in range(n_slaves):
                due[i] = 1 if n % multiples[i] == 0 else 0
                everyone = everyone and due[i] == 1
        if exchange_after:  # jacobi-exchange-after-step: step, exchange every input, then the signals at t_{n+1}
            for i in range(n_slaves):
                if due[i] and not _step(i, n, t, h, multiples, abi, comps, step_fn, step_out, slave_time, fresh,
                                        err):
                    return done
            for i in range(n_slaves):  # gather: every connected output is read before any input is set
                if not _gather(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, in_start,
                               in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain, w_off, err):
                    return done
            for i in range(n_slaves):  # send
                if not _send(i, n, abi, comps, set_fn, in_vr, in_start, in_len, in_vals, w_len, fresh, err):
                    return done
            if not _set_signals(k, n, n_signals, sig_slave, sig_start, sig_len, sig_vr, sig_vals, abi, comps,
                                set_fn, fresh, err):
                return done
        elif jacobi:
            for i in range(n_slaves):  # gather: every connected output is read before any input is set
                if due[i] and not _gather(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh,
                                          in_start, in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain, w_off, err):
                    return done
            for i in range(n_slaves):  # send
                if due[i] and not _send(i, n, abi, comps, set_fn, in_vr, in_start, in_len, in_vals, w_len, fresh,
                                        err):
                    return done
            for i in range(n_slaves):
                if due[i] and not _step(i, n, t, h, multiples, abi, comps, step_fn, step_out, slave_time, fresh,
                                        err):
                    return done
        else:
            for p in range(order.shape[0]):
                i = order[p]
                if due[i]:
                    if not _pull(i, n, abi, comps, get_fn, set_fn, out_vr, out_start, out_len, out_vals, fresh,
                                 in_vr, in_start, in_len, in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain, w_off,
                                 err):
                        return done
                    if not _step(i, n, t, h, multiples, abi, comps, step_fn, step_out, slave_time, fresh, err):
                        return done
            if everyone:
                for p in range(settle.shape[0]):
                    if not _pull(settle[p], n, abi, comps, get_fn, set_fn, out_vr, out_start, out_len, out_vals,
                                 fresh, in_vr, in_start, in_len, in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain,
                                 w_off, err):
                        return done
        if n == record_at:  # Recorder.sample: the Integers and Booleans, then the Reals
            record_at += every
            if not _record(n, _grid(n + 1, n0, times, tick0, tick_step, denominator), rows, done, abi, comps, get_fn,
                           out_vr, out_start, out_len, out_vals, fresh, rec_comp, rec_slot, drec_comp, drec_fn,
                           drec_start, drec_len, drec_vr, drec_vals, err):
                return done
            done += 1
    return done


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _record(n, t, rows, done, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, rec_comp, rec_slot,
            drec_comp, drec_fn, drec_start, drec_len, drec_vr, drec_vals, err):
    """Recorder.sample(t) into rows[done]: the Integers and Booleans read, then the Reals (published values, read
    unless fresh); False on a failed read (err set, the row not written)."""
    for g in range(drec_comp.shape[0]):
        i = drec_comp[g]
        s = drec_start[g]
        status = _access(abi[i], drec_fn[g], comps[i], drec_vr.ctypes.data + 4 * s, drec_len[g],
                         drec_vals.ctypes.data + 4 * s)
        if status > 1:
            return _fail(err, GET_DISCRETE_FAILED, n, i, status, g)
    for c in range(rec_comp.shape[0]):
        i = rec_comp[c]
        if i >= 0 and not _outputs_of(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, err):
            return False
    rows[done, 0] = t
    for c in range(rec_comp.shape[0]):
        i = rec_comp[c]
        rows[done, c + 1] = out_vals[out_start[i] + rec_slot[c]] if i >= 0 else float(drec_vals[rec_slot[c]])
    return True


@njit(cache=True, _nrt=False, nogil=True, inline="always", error_model="numpy")
def _pull(i, n, abi, comps, get_fn, set_fn, out_vr, out_start, out_len, out_vals, fresh, in_vr, in_start, in_len,
          in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain, w_off, err):
    """Coupling.pull: set component i's connected inputs to gain * source output + offset (_gather, then _send)."""
    if w_len[i] == 0:
        return True
    if not _gather(i, n, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, in_start, in_vals, w_start,
                   w_len, w_j, w_src, w_slot, w_gain, w_off, err):
        return False
    return _send(i, n, abi, comps, set_fn, in_vr, in_start, in_len, in_vals, w_len, fresh, err)


# ---- a prepared run's start (cosim.master.compiled_start): in this file, so that numba's cache, which notices
# changes of the file a function is in but not of the functions it inlines from others, never keeps a stale one

# columns of the start calls array (cosim.master.fmu_interface.NativeStartCalls, in its order)
SETUP, ENTER, EXIT, SET_INTEGER, SET_BOOLEAN = range(5)
REAL, INTEGER, BOOLEAN = range(3)  # the kinds of start values


@intrinsic
def _call_setup(typingctx, function, component, start_time):
    """NativeStartCalls.setup(component, tolerance defined = 0, tolerance = 0.0, start_time, stop time defined = 0,
    stop time = 0.0): no tolerance and no stop time, as the Python start sets up the experiment."""
    signature = types.int32(types.int64, types.int64, types.float64)

    def codegen(context, builder, sig, args):
        i64, f64, i32 = ir.IntType(64), ir.DoubleType(), ir.IntType(32)
        pointer = builder.inttoptr(args[0], ir.FunctionType(i32, [i64, i32, f64, f64, i32, f64]).as_pointer())
        zero, none = ir.Constant(f64, 0.0), ir.Constant(i32, 0)
        return builder.call(pointer, [args[1], none, zero, args[2], none, zero])

    return signature, codegen


@intrinsic
def _call_component(typingctx, function, component):
    """int32 f(component): NativeStartCalls.enter, exit, terminate or reset."""
    signature = types.int32(types.int64, types.int64)

    def codegen(context, builder, sig, args):
        pointer = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(32), [ir.IntType(64)]).as_pointer())
        return builder.call(pointer, [args[1]])

    return signature, codegen


@njit(cache=True, _nrt=False, nogil=True, error_model="numpy")
def start_run(a, t0, calls, sv_start, sv_len, sv_kind, sv_vr, sv_real, sv_int, init_order, sig0, row):
    """The start of a run of the components in `a` (KernelArrays, fresh from CompiledLoop.again) at t0 [s]:
    calls[i] component i's NativeStartCalls; its start values are entries sv_start[i] .. + sv_len[i] of sv_kind
    (REAL, INTEGER, BOOLEAN), sv_vr and sv_real (REAL) or sv_int (the others); sig0[0] the signals' values just
    before t0; init_order the components in the order they leave initialization. Writes the first row (t0, then
    the recorded columns) into row[0]. Returns True, or False with a.err set (the instances are then in doubt)."""
    comps, set_fn, get_fn, abi, fresh, err = a.comps, a.set_fn, a.get_fn, a.abi, a.fresh, a.err
    slave_time = a.slave_time
    out_vr, out_start, out_len, out_vals, in_vr, in_start, in_len, in_vals = (
        a.out_vr, a.out_start, a.out_len, a.out_vals, a.in_vr, a.in_start, a.in_len, a.in_vals)
    w_start, w_len, w_j, w_src, w_slot, w_gain, w_off = a.w_start, a.w_len, a.w_j, a.w_src, a.w_slot, a.w_gain, a.w_off
    for i in range(comps.shape[0]):
        slave_time[i] = t0
        status = _call_setup(calls[i, SETUP], comps[i], t0)
        if status <= 1:
            status = _call_component(calls[i, ENTER], comps[i])
        if status > 1:
            return _fail(err, START_FAILED, 0, i, status, 0)
        for k in range(sv_start[i], sv_start[i] + sv_len[i]):
            kind = sv_kind[k]
            if kind == REAL:
                status = _call_real_access(set_fn[i], comps[i], sv_vr.ctypes.data + 4 * k, 1,
                                           sv_real.ctypes.data + 8 * k)
            else:
                status = _call_real_access(calls[i, SET_INTEGER if kind == INTEGER else SET_BOOLEAN], comps[i],
                                           sv_vr.ctypes.data + 4 * k, 1, sv_int.ctypes.data + 4 * k)
            if status > 1:
                return _fail(err, START_FAILED, 0, i, status, k)
    if not _set_signals(0, 0, a.sig_slave.shape[0], a.sig_slave, a.sig_start, a.sig_len, a.sig_vr, sig0, abi, comps,
                        set_fn, fresh, err):
        return False
    for p in range(init_order.shape[0]):
        i = init_order[p]
        if not _pull(i, 0, abi, comps, get_fn, set_fn, out_vr, out_start, out_len, out_vals, fresh, in_vr, in_start,
                     in_len, in_vals, w_start, w_len, w_j, w_src, w_slot, w_gain, w_off, err):
            return False
        status = _call_component(calls[i, EXIT], comps[i])
        if status > 1:
            return _fail(err, START_FAILED, 0, i, status, 0)
        fresh[i] = 0
    return _record(0, t0, row, 0, abi, comps, get_fn, out_vr, out_start, out_len, out_vals, fresh, a.rec_comp,
                   a.rec_slot, a.drec_comp, a.drec_fn, a.drec_start, a.drec_len, a.drec_vr, a.drec_vals, err)
