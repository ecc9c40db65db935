"""Simulator-free geometry: outlines, burrs, workpieces, meshes, rasters (SI inside, mm at the edges)."""

from deburr_env.geometry.burrs import Burr
from deburr_env.geometry.outline import FAMILIES, make_outline, sole_length_mm
from deburr_env.geometry.polygon import load_outline, validate_outline
from deburr_env.geometry.raster import SoleRaster, rasterize_polygons
from deburr_env.geometry.workpiece import Workpiece, WorkpieceConfig, make_workpiece

__all__ = [
    "FAMILIES",
    "Burr",
    "SoleRaster",
    "Workpiece",
    "WorkpieceConfig",
    "load_outline",
    "make_outline",
    "make_workpiece",
    "rasterize_polygons",
    "sole_length_mm",
    "validate_outline",
]
