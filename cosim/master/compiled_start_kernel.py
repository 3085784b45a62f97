"""numba kernel of cosim.master.compiled_start: a prepared run's start in compiled code, the calls the Python path
makes in the same order (cosim.master.prepared_run, FMI 2.0 co-simulation): per component fmi2SetupExperiment,
fmi2EnterInitializationMode and its start values one fmi2Set* call each; the signals at the start time
(InputSignals.apply(initial=True)); per component in the initialization order its connected inputs
(Coupling.pull) and fmi2ExitInitializationMode; the first row (Recorder.sample). Imported only where the compiled
loop runs (it needs numba); cached in the user's cache folder as compiled_kernel is."""
from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from cosim.master.compiled_kernel import _call_real_access, _fail, _pull, _record, _set_signals
from cosim.master.compiled_layout import START_FAILED
from cosim.platform.numba_cache import in_user_cache

njit = in_user_cache(njit)

# columns of the start calls array (cosim.master.fmu_interface.NativeStartCalls, in its order)
SETUP, ENTER, EXIT, SET_INTEGER, SET_BOOLEAN = range(5)
REAL, INTEGER, BOOLEAN = range(3)  # the kinds of start values


@intrinsic
def _call_setup(typingctx, function, component, start_time):
    """fmi2SetupExperiment(component, toleranceDefined = 0, tolerance = 0.0, startTime, stopTimeDefined = 0,
    stopTime = 0.0), as fmpy's setupExperiment(None, startTime) calls it."""
    signature = types.int32(types.int64, types.int64, types.float64)

    def codegen(context, builder, sig, args):
        i64, f64, i32 = ir.IntType(64), ir.DoubleType(), ir.IntType(32)
        pointer = builder.inttoptr(args[0], ir.FunctionType(i32, [i64, i32, f64, f64, i32, f64]).as_pointer())
        zero, none = ir.Constant(f64, 0.0), ir.Constant(i32, 0)
        return builder.call(pointer, [args[1], none, zero, args[2], none, zero])

    return signature, codegen


@intrinsic
def _call_component(typingctx, function, component):
    """int32 f(component): fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset."""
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
    comps, set_fn, get_fn, abi, fresh, err, slave_time = a.comps, a.set_fn, a.get_fn, a.abi, a.fresh, a.err, a.slave_time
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
                status = _call_real_access(set_fn[i], comps[i], sv_vr.ctypes.data + 4 * k, 1, sv_real.ctypes.data + 8 * k)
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
