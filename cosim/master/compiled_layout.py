"""What cosim.master.compiled_loop and its numba kernel (cosim.master.compiled_kernel) share, without numba (so
that importing the compiled loop stays cheap): the outcome codes, the slots of the error array, and the record of
the arrays one run's kernel works on.

numba freezes these integers into the kernel it caches on disk and does not notice a change here: after changing
one, delete the cache of compiled_kernel (__pycache__/compiled_kernel.*.nbi and .nbc beside it).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

# err[ERR_CODE]: how the chunk ended
OK_CODE, GET_FAILED, SET_FAILED, STEP_FAILED, NAN_OUTPUT, SIGNAL_SET_FAILED, STOPPED, GET_DISCRETE_FAILED = range(8)
START_FAILED = 8  # a run's start in compiled code (compiled_kernel.start_run): a set-up, start value or exit failed
# the slots of the error array: the code, the macro step n, the component, the status the call returned, the index
# of the NaN output among the component's published values (GET_DISCRETE_FAILED: of the record group), and the
# component in (or last in) do_step (-1: none)
ERR_CODE, ERR_STEP, ERR_COMPONENT, ERR_STATUS, ERR_INDEX, ERR_STEPPING = range(6)
ERR_SLOTS = 6


def new_error_array() -> np.ndarray:
    err = np.zeros(ERR_SLOTS, dtype=np.int64)
    err[ERR_CODE], err[ERR_STEPPING] = OK_CODE, -1
    return err


class KernelArrays(NamedTuple):
    """One run's fixed arrays, built once (cosim.master.compiled_loop.CompiledLoop) and passed to every chunk as one
    argument. Components are indexed as in the Coupling; "flat" arrays hold every component's entries one after
    another, component i's at [start[i], start[i] + len[i])."""

    h: float                # macro step [s]
    jacobi: bool            # jacobi-exchange-before-step (else Gauss-Seidel, unless exchange_after)
    exchange_after: bool    # jacobi-exchange-after-step: step, then exchange every input, then the signals
    order: np.ndarray       # Gauss-Seidel's step order (component indices)
    settle: np.ndarray      # components whose inputs are set again after a full macro step
    multiples: np.ndarray   # step_multiple per component
    single_rate: bool       # every multiple is 1 (`due` stays all ones)
    comps: np.ndarray       # NativeCalls.component per component
    get_fn: np.ndarray      # NativeCalls.get_real per component
    set_fn: np.ndarray      # NativeCalls.set_real per component
    step_fn: np.ndarray     # NativeCalls.do_step per component
    abi: np.ndarray         # NativeCalls.abi per component (2: FMI 2.0 calls, 3: FMI 3.0 calls)
    step_out: np.ndarray    # NativeCalls.step_out per component (FMI 3.0: where its do step writes its flags)
    out_vr: np.ndarray      # flat uint32 value references of the published Reals
    out_start: np.ndarray
    out_len: np.ndarray
    out_vals: np.ndarray    # flat published values (valid where fresh)
    fresh: np.ndarray       # int8 per component: out_vals read since it last stepped or its inputs changed
    in_vr: np.ndarray       # flat uint32 value references of the connected inputs
    in_start: np.ndarray
    in_len: np.ndarray
    in_vals: np.ndarray     # flat input values being set
    w_start: np.ndarray     # per target component, its wires in w_*
    w_len: np.ndarray
    w_j: np.ndarray         # per wire: slot among the target's inputs
    w_src: np.ndarray       # source component
    w_slot: np.ndarray      # slot among the source's published values
    w_gain: np.ndarray
    w_off: np.ndarray
    sig_slave: np.ndarray   # per signal group: the driven component
    sig_start: np.ndarray   # its columns in the chunk's signal values, and its value references in sig_vr
    sig_len: np.ndarray
    sig_vr: np.ndarray
    rec_comp: np.ndarray    # per recorded column: component and slot among its published values, or, for an
    rec_slot: np.ndarray    # Integer or Boolean, -1 and its slot in drec_vals
    drec_comp: np.ndarray   # per record group (Coupling.record_groups): component, get_integer or get_boolean,
    drec_fn: np.ndarray     # and its value references in drec_vr (int32 values in drec_vals) at [start, start+len)
    drec_start: np.ndarray
    drec_len: np.ndarray
    drec_vr: np.ndarray
    drec_vals: np.ndarray
    every: int              # record every n-th macro step
    slave_time: np.ndarray  # per component, its time [s]: t while it steps from t, then t + step
    due: np.ndarray         # per component: 1 when it steps at the current macro step
    stop: np.ndarray        # int8[1], StopFlag.mirror: 1 stops before the next step
    err: np.ndarray         # int64[ERR_SLOTS], see ERR_*
