"""The one way benchmark figures are written (layout, resolution, the line the benchmark prints)."""
from __future__ import annotations


def save_figure(fig, path, dpi: int = 110) -> None:
    """Tight layout, write ``path`` and print where it went."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    print(f"# figure: {path}")
