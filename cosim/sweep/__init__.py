"""Sweeps: a sweep file read into a plan of runs, run serially or on dask.distributed, rows streamed to a store."""
