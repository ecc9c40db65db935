"""A user's photo of the home view: the cell's calibration, and the pipeline from the photo to a checked path."""

from deburr_env._lazy import lazy_exports

__all__ = ["CellCalibration", "PhotoPlan", "SoleCad", "load_calibration", "plan_from_photo", "read_photo"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "CellCalibration": "calibration",
    "PhotoPlan": "plan",
    "SoleCad": "plan",
    "load_calibration": "calibration",
    "plan_from_photo": "plan",
    "read_photo": "photo_file",
})
