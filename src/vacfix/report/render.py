"""A figure to files: drawn once by Agg at print resolution, written as the print PNG, a small PNG for
report.html and, for the vector figures, a PDF with no creation date (so the same plan gives the same bytes)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PRINT_DPI = 300
"""Resolution of every PNG (print quality)."""
POINT_DPI = 300
"""Resolution of the rasterised point clouds inside a PDF."""

PNG_INFO = {"Software": "vacfix (matplotlib Agg)"}
"""Text chunks of every print PNG."""


def rasterize(fig: Figure, dpi: int = PRINT_DPI) -> Any:
    """fig drawn once by Agg at dpi, as an RGB PIL image."""
    from PIL import Image

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    w, h = canvas.get_width_height()
    return Image.frombuffer("RGBA", (w, h), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")


def encode_png(img: Any, path: Path, dpi: int = PRINT_DPI) -> bytes:
    """Write img to path as the print PNG; return a half-size 256-colour PNG of it for report.html.

    Pure PIL work, which releases the GIL: it runs on a worker thread while the next figure is drawn.
    """
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for k, v in PNG_INFO.items():
        info.add_text(k, v)
    img.save(path, format="PNG", dpi=(dpi, dpi), pnginfo=info)
    small = img.reduce(2).quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    small.save(buf, format="PNG")
    return buf.getvalue()


def save_pdf(fig: Figure, path: Path) -> None:
    """fig as a vector PDF (no creation date, so the same plan gives the same bytes)."""
    fig.savefig(path, format="pdf", dpi=POINT_DPI, metadata={"CreationDate": None, "Creator": "vacfix", "Producer": None})
