"""Short text for numbers and scene settings (ticks, titles, the page,
summary.json)."""
import math

from .results import finite


def fmt(value):
    """Short text for a number (%.3g, integers without a point) or string."""
    if value is None:
        return "–"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value == int(value) and abs(value) < 1e6:
            return str(int(value))
        return f"{value:.3g}"
    return str(value)


def json_number(value):
    value = finite(value)
    if value is not None and value == int(value) and abs(value) < 2 ** 53:
        return int(value)
    return value


def axis_text(axis, value):
    """Short text for a scene-axis value, for titles."""
    if axis == "amplitude":
        return f"amplitude ×{fmt(value)}"
    if axis == "elevation_deg":
        return f"elevation {fmt(value)}°"
    if axis == "frequency":
        return f"frequency ×{fmt(value)}"
    return f"{axis} {fmt(value)}"


def setting_text(setting):
    return ", ".join(axis_text(a, v) for a, v in setting.items())
