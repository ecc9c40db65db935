"""Read a user's photo: its size from the header first, so an image too large to be a camera frame
(a decompression bomb among them) is refused before a pixel is decoded."""

from __future__ import annotations

from pathlib import Path

from deburr_env.exceptions import InputError

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_PHOTO_BYTES", "MAX_PHOTO_PIXELS", "read_photo"]

#: Largest photo read [pixels]: 4096 x 4096, above every RealSense colour mode (1920 x 1080).
MAX_PHOTO_PIXELS = 4096 * 4096
#: Largest photo file read [bytes].
MAX_PHOTO_BYTES = 64 * 2**20


def read_photo(path: str | Path) -> NDArray[np.uint8]:
    """The photo at ``path`` as an ``(H, W, 3)`` uint8 RGB array.

    Raises:
        FileNotFoundError: No file at ``path``.
        InputError: Not a PNG or JPEG, larger than :data:`MAX_PHOTO_PIXELS` or :data:`MAX_PHOTO_BYTES`
            (read from the file's header, before decoding), or not decodable.
    """
    import cv2
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no photo at {path}" + (" (it is a folder)" if path.is_dir() else ""))
    if path.stat().st_size > MAX_PHOTO_BYTES:
        raise InputError(f"{path} is {path.stat().st_size / 2**20:.0f} MiB, larger than any camera frame "
                         f"({MAX_PHOTO_BYTES // 2**20} MiB at most): give the wrist camera's photo")
    try:
        with Image.open(path) as im:  # reads the header only
            fmt, (w, h) = im.format, im.size
    except Image.DecompressionBombError as exc:  # Pillow's own limit, checked on the header as well
        raise InputError(f"{path} is larger than any camera frame by its header ({exc}): it was not decoded") from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InputError(f"{path} is not an image OpenCV can read (PNG or JPEG): {exc}") from None
    if fmt not in ("PNG", "JPEG"):
        raise InputError(f"{path} is a {fmt} image, not a PNG or JPEG")
    if w * h > MAX_PHOTO_PIXELS:
        raise InputError(f"{path} is {w}x{h} pixels by its header, larger than any camera frame "
                         f"({MAX_PHOTO_PIXELS} pixels at most): it was not decoded")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"{path} is not an image OpenCV can read (PNG or JPEG): its data is corrupt")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
