"""The project's own FMUs: building them (pythonfmu and C twins, with the per-user build cache), choosing which a
run gets, the standard closed loop they form, and signals as SignalSource FMUs."""
