"""How a scene's fields read as text: a field's unit from its name's suffix, a pydantic field's allowed range, and
a value as one-line YAML for a ``dotted.key=value`` override.  Shared by the scene's error messages, the Excel
case tables and the reports."""
from __future__ import annotations

import math

import yaml

_UNITS = [
    ("_N_per_m", "N/m"), ("_J_per_m", "J/m"), ("_kgm3", "kg/m^3"), ("_mps2", "m/s^2"), ("_mps", "m/s"),
    ("_m2s", "m^2/s"), ("_m2", "m^2"), ("_deg", "deg"), ("_Pa", "Pa"), ("_s", "s"), ("_m", "m"),
]

def unit_of(name: str) -> str:
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def bounds_text(metadata) -> str:
    low = high = ""
    extra = []
    for item in metadata:
        for attr, sign in (("ge", "<="), ("gt", "<")):
            if getattr(item, attr, None) is not None:
                low = f"{getattr(item, attr):g} {sign} "
        for attr, sign in (("le", "<="), ("lt", "<")):
            if getattr(item, attr, None) is not None:
                high = f" {sign} {getattr(item, attr):g}"
        if getattr(item, "min_length", None) is not None:
            extra.append(f"at least {item.min_length} entries")
        if getattr(item, "max_length", None) is not None:
            extra.append(f"at most {item.max_length} characters")
        if getattr(item, "pattern", None) is not None:
            extra.append(f"matching {item.pattern}")
    parts = [f"{low}value{high}"] if (low or high) else []
    return ", ".join(parts + extra)


def yaml_value(value) -> str:
    """A value as one-line YAML that ``yaml.safe_load`` reads back exactly (for ``dotted.key=value``)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=math.inf, allow_unicode=True).strip()
    if text.endswith("\n..."):
        text = text[:-4].strip()
    elif text.endswith("..."):
        text = text[:-3].strip()
    return text
