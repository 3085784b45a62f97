"""matplotlib for the experiments' figures: drawn off-screen (Agg), imported on first use, saved atomically."""
from __future__ import annotations

from pathlib import Path

from cosim.platform.tool_files import output_file


def pyplot():
    """matplotlib.pyplot on the Agg canvas (imported here only, on first use: it costs ~0.3 s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> Path:
    """Write `fig` to `path` (format from its suffix, 110 dpi) atomically, like every output, and close it."""
    fig.tight_layout()
    with output_file(path, "wb") as f:
        fig.savefig(f, format=path.suffix.lstrip(".") or "png", dpi=110)
    pyplot().close(fig)
    return path
