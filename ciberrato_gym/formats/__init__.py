"""The official CiberRato file formats: Lab, Grid and Parameters XML (spec §6–7)."""

from .errors import FormatError, FormatWarning
from .grid import Grid, Position, check_grid_in_lab, grid_to_xml, parse_grid
from .lab import Beacon, Lab, Row, Target, Wall, decode_row, lab_to_xml, parse_lab
from .params import SimParams, params_to_xml, parse_params, require_finite_run

__all__ = [
    "Beacon", "FormatError", "FormatWarning", "Grid", "Lab", "Position", "Row", "SimParams", "Target", "Wall",
    "check_grid_in_lab", "decode_row", "grid_to_xml", "lab_to_xml", "params_to_xml", "parse_grid", "parse_lab",
    "parse_params", "require_finite_run",
]  # fmt: skip
