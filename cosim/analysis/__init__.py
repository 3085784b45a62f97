"""Paper knowledge: predictions of the paper's equations and measurements on simulated results.

matching: eqs. (4)-(13); step_response: overshoot, peak time, damped frequency, settling time;
frequency_response: describing functions (eq. 15), eq. (24), H1 FRF with coherence."""
from cosim.analysis.frequency_response import complex_stiffness_impedance, describing_function, first_harmonic, h1_frf
from cosim.analysis.matching import (Match, beta_matching_overshoot, k_phd_matching_frequency, match_pd,
                                     pd_damped_frequency, pd_damping_ratio, pd_overshoot_pct, phd_damped_frequency,
                                     phd_damped_frequency_from_stiffnesses, phd_overshoot_pct, phd_peak_ratio,
                                     phd_stiffnesses)
from cosim.analysis.step_response import StepMetrics, step_metrics

__all__ = ["Match", "StepMetrics", "beta_matching_overshoot", "complex_stiffness_impedance", "describing_function",
           "first_harmonic", "h1_frf", "k_phd_matching_frequency", "match_pd", "pd_damped_frequency",
           "pd_damping_ratio", "pd_overshoot_pct", "phd_damped_frequency", "phd_damped_frequency_from_stiffnesses",
           "phd_overshoot_pct", "phd_peak_ratio", "phd_stiffnesses", "step_metrics"]
