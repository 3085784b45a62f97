"""The runs of a sweep as parameter columns, in parameter order: a full grid (first parameter slowest), zipped
lists, and random or Latin-hypercube samples, combined as a product grid x zip x sample."""
from __future__ import annotations

import numpy as np


def axis_values(spec) -> list:
    """One grid or zip axis: a list, {values: [...]}, {linspace: {from, to, count}} or {logspace: {from, to,
    count}} (from/to are the end values, log-spaced between them); the mapping forms may carry `scale` (a factor
    on every value, e.g. 2 pi to give Hz to a variable in rad/s)."""
    if isinstance(spec, list):
        values = list(spec)
    elif "values" in spec:
        values = list(spec["values"])
    elif "linspace" in spec:
        s = spec["linspace"]
        values = np.linspace(s["from"], s["to"], s["count"]).tolist()
    else:
        s = spec["logspace"]
        values = np.geomspace(s["from"], s["to"], s["count"]).tolist()
    scale = spec.get("scale") if isinstance(spec, dict) else None
    if scale is not None:
        values = [v * scale for v in values]
    return values


def samples(spec: dict) -> dict[str, np.ndarray]:
    """count samples of each range ([low, high] or {from, to, log: true}) by `method` random or lhs (Latin
    hypercube: each range cut in count equal strata, one sample per stratum), reproducible from `seed`."""
    names = list(spec["ranges"])
    count, rng = spec["count"], np.random.default_rng(spec.get("seed", 0))
    if spec["method"] == "lhs":
        strata = np.stack([rng.permutation(count) for _ in names], axis=1)
        unit = (strata + rng.random((count, len(names)))) / count
    else:
        unit = rng.random((count, len(names)))
    columns = {}
    for j, name in enumerate(names):
        low, high, log = _range(spec["ranges"][name])
        if log:
            columns[name] = np.exp(np.log(low) + unit[:, j] * (np.log(high) - np.log(low)))
        else:
            columns[name] = low + unit[:, j] * (high - low)
    return columns


def _range(r) -> tuple[float, float, bool]:
    if isinstance(r, list):
        return float(r[0]), float(r[1]), False
    return float(r["from"]), float(r["to"]), bool(r.get("log", False))


def parameter_columns(parameters: dict) -> dict[str, np.ndarray]:
    """{name: value of every run} as arrays (float, or str for names): the product of the grid axes, the zipped
    group and the samples, the first block varying slowest."""
    blocks: list[dict[str, np.ndarray]] = []
    for name, axis in parameters.get("grid", {}).items():
        blocks.append({name: _array(axis_values(axis))})
    if parameters.get("zip"):
        blocks.append({name: _array(axis_values(axis)) for name, axis in parameters["zip"].items()})
    for method in ("random", "lhs"):
        if method in parameters:
            blocks.append(samples({**parameters[method], "method": method}))
    total = 1
    for block in blocks:
        total *= len(next(iter(block.values())))
    columns: dict[str, np.ndarray] = {}
    repeat = total
    for block in blocks:
        length = len(next(iter(block.values())))
        repeat //= length
        for name, values in block.items():
            columns[name] = np.tile(np.repeat(values, repeat), total // (length * repeat))
    return columns


def _array(values: list) -> np.ndarray:
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=str)
    return np.array(values, dtype=float)


def run_count(columns: dict[str, np.ndarray]) -> int:
    return len(next(iter(columns.values()))) if columns else 1
