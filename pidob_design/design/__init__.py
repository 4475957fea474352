"""Design files: schema, loading, validation and overrides (the bottom layer)."""

from pidob_design.design.expression import SafeExpression, parse_expression
from pidob_design.design.laws import scaled_gains
from pidob_design.design.loader import available_presets, design_from_dict, load_design
from pidob_design.design.schema import AXES, Design

__all__ = [
    "AXES",
    "Design",
    "SafeExpression",
    "available_presets",
    "design_from_dict",
    "load_design",
    "parse_expression",
    "scaled_gains",
]
