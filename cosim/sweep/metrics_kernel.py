"""A sweep run's metrics in one compiled pass over its record (numba, cached on disk): the step metrics
(overshoot and its peak, settling time, the first two crossings), `stable`, the peak |torque| and the energy's
trapezoids, with the same floating-point operations in the same order as the numpy forms in cosim.sweep.metrics,
so the values are equal bit for bit (the trapezoids are summed by numpy there, pairwise as before). Imported only where numba is already loaded (sweeps);
cached in the user's cache folder as the master's kernel (cosim.platform.numba_cache)."""
from __future__ import annotations

import math

import numba

from cosim.platform.numba_cache import in_user_cache

NO_PEAK = -1  # peak index when no step metric was asked for, or the step has size 0
NOT_SETTLED = -1  # settled_at when the response is outside the settling band at the end


@in_user_cache(numba.njit)(cache=True, nogil=True)
def one_pass(t, q, torque, actuator_torque, velocity, trapezoids, target, step_time, settling_band, bound, window,
             step, stable, peak_torque, energy):
    """(overshoot [%], record index of its peak (the first maximum at t >= step_time), start, record index from
    which the response stays within `settling_band` of the step (NOT_SETTLED: outside at the end), crossings of the
    target found (0, 1 or 2), the first two crossing times [s from the step], samples in the settling window, all
    of them within `bound` of the target and finite, max |torque|). Only the parts asked for (step, stable,
    peak_torque, energy) are computed; `trapezoids` (len(t) - 1) receives
    0.5 * (p[i+1] + p[i]) * (t[i+1] - t[i]) of p = |actuator_torque * velocity| when energy is asked for."""
    n = len(t)
    overshoot, peak, start = math.nan, NO_PEAK, math.nan
    settled_at, crossings, first_crossing, second_crossing = NOT_SETTLED, 0, math.nan, math.nan
    if step:
        first = -1
        for i in range(n):
            if t[i] >= step_time:
                first = i
                break
        if first >= 0:
            start = q[first]
            if target != start:
                size = target - start
                best, nan_seen = 0.0, False
                settled_at = first
                previous_time, previous_error = 0.0, 0.0
                for i in range(first, n):
                    if t[i] >= step_time:
                        x = (q[i] - start) / size
                        if not nan_seen:
                            if x != x:  # numpy's argmax: the first NaN
                                best, peak, nan_seen = x, i, True
                            elif peak == NO_PEAK or x > best:
                                best, peak = x, i
                        error = x - 1.0
                        if abs(error) > settling_band:
                            settled_at = NOT_SETTLED
                        elif settled_at == NOT_SETTLED:
                            settled_at = i
                        time = t[i] - step_time
                        if crossings < 2 and i > first and ((previous_error > 0.0 and error < 0.0) or
                                                            (previous_error < 0.0 and error > 0.0)):
                            step_error = error - previous_error
                            crossing = previous_time - previous_error * (time - previous_time) / step_error
                            if crossings == 0:
                                first_crossing = crossing
                            else:
                                second_crossing = crossing
                            crossings += 1
                        previous_time, previous_error = time, error
                overshoot = 100.0 * (best - 1.0)
    count, within = 0, True
    if stable:
        limit = t[n - 1] - window
        for i in range(n):
            if t[i] >= limit:
                count += 1
                e = abs(q[i] - target)
                if not (math.isfinite(e) and e <= bound):
                    within = False
    largest = math.nan
    if peak_torque:
        largest = abs(torque[0])
        for i in range(n):
            a = abs(torque[i])
            if a != a:
                largest = a
                break
            if a > largest:
                largest = a
    if energy:
        before = abs(actuator_torque[0] * velocity[0])
        for i in range(n - 1):
            after = abs(actuator_torque[i + 1] * velocity[i + 1])
            trapezoids[i] = 0.5 * (after + before) * (t[i + 1] - t[i])
            before = after
    return (overshoot, peak, start, settled_at, crossings, first_crossing, second_crossing, count, within,
            largest)

