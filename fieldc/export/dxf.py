"""DXF drawings written with ezdxf: one layer per field (FIELD_00, FIELD_01, ...), each a
closed LWPOLYLINE in millimetres, the scanner at the origin, the frame stated in a TEXT
entity on layer FRAME. Fixed metadata (ezdxf's testing option) so that the same build
gives the same bytes."""

from __future__ import annotations

import io

import numpy as np

from fieldc.export.frame import frame_lines

FILE = "fields.dxf"


def layer(index: int) -> str:
    return f"FIELD_{index:02d}"


def render(polygons: list[tuple[int, np.ndarray]], model: str) -> bytes:
    """polygons: (field index, (n, 2) vertices in mm) each."""
    import ezdxf
    from ezdxf import units

    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        doc = ezdxf.new("R2010")
        doc.units = units.MM
        doc.header["$INSUNITS"] = units.MM
        msp = doc.modelspace()
        doc.layers.add("FRAME")
        for k, vertices in polygons:
            doc.layers.add(layer(k))
            points = [(float(x), float(y)) for x, y in vertices]
            msp.add_lwpolyline(points, close=True, dxfattribs={"layer": layer(k)})
        for row, line in enumerate(frame_lines(model)):
            msp.add_text(line, height=50.0, dxfattribs={"layer": "FRAME"}).set_placement(
                (0.0, -200.0 - 80.0 * row)
            )
        stream = io.StringIO()
        doc.write(stream)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed
    return stream.getvalue().encode("utf-8")


def read(data: bytes) -> dict[str, list[np.ndarray]]:
    """Closed LWPOLYLINEs per layer, vertices (n, 2) mm. Raises ValueError on a file
    ezdxf cannot read."""
    import ezdxf

    try:
        doc = ezdxf.read(io.StringIO(data.decode("utf-8")))
    except (ezdxf.DXFError, UnicodeDecodeError) as exc:
        raise ValueError(f"not a readable DXF file ({exc})") from None
    out: dict[str, list[np.ndarray]] = {}
    for e in doc.modelspace().query("LWPOLYLINE"):
        if not getattr(e, "closed", False):
            continue
        pts = np.array([(p[0], p[1]) for p in e.get_points("xy")], dtype=np.float64)  # type: ignore[attr-defined]
        out.setdefault(e.dxf.layer, []).append(pts)
    return out
