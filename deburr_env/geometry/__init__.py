"""Simulator-free geometry: outlines, burrs, workpieces, meshes, rasters (SI inside, mm at the edges)."""

from deburr_env._lazy import lazy_exports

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

__getattr__, __dir__ = lazy_exports(__name__, {
    "FAMILIES": "outline",
    "Burr": "burrs",
    "SoleRaster": "raster",
    "Workpiece": "workpiece",
    "WorkpieceConfig": "workpiece",
    "load_outline": "polygon",
    "make_outline": "outline",
    "make_workpiece": "workpiece",
    "rasterize_polygons": "raster",
    "sole_length_mm": "outline",
    "validate_outline": "polygon",
})
