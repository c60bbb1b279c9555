"""Bounded allocation: the config's `source` limits, checked against what a file's header claims before decoding.

open_source(uri, limits=cfg.source) makes the limits current while the reader opens; each reader keeps the limits
it opened with (`current()` at construction) and checks every frame's header against them, so a damaged header
(a 100 000 x 100 000 PNG, an ONI record of gigabytes) is refused with a message naming the config key, before
any memory is allocated for it.
"""

from __future__ import annotations

import contextlib
import io
import re
import contextvars
import warnings
from pathlib import Path
from typing import Iterator, Optional, Union

from ..config import SourceConfig
from ..errors import FrameError

_CURRENT: contextvars.ContextVar[Optional[SourceConfig]] = contextvars.ContextVar("hpt4m_source_limits", default=None)


def current() -> SourceConfig:
    """The limits a reader opening now must keep (the config's defaults unless open_source was given others)."""
    lim = _CURRENT.get()
    return lim if lim is not None else SourceConfig()


@contextlib.contextmanager
def using(limits: Optional[SourceConfig]) -> Iterator[None]:
    """Make `limits` current for the readers opened inside the block (None: leave them as they are)."""
    if limits is None:
        yield
        return
    token = _CURRENT.set(limits)
    try:
        yield
    finally:
        _CURRENT.reset(token)


def check_pixels(width: int, height: int, limits: SourceConfig, where: str) -> None:
    """FrameError unless a width x height image is positive and within source.max_image_pixels."""
    if width <= 0 or height <= 0:
        raise FrameError(f"{where}: the header claims a {width}x{height} image; expected a positive size (corrupt file?)")
    if width * height > limits.max_image_pixels:
        raise FrameError(f"{where}: the header claims a {width}x{height} image ({width * height:,} pixels), more than "
                         f"source.max_image_pixels = {limits.max_image_pixels:,}; the file is damaged, or raise "
                         "source.max_image_pixels in --config if it really is that large")


def check_record_bytes(size: int, limits: SourceConfig, where: str) -> None:
    """FrameError when one record or message claims more than source.max_record_bytes."""
    if size > limits.max_record_bytes:
        raise FrameError(f"{where}: a record claims {size:,} bytes, more than source.max_record_bytes = "
                         f"{limits.max_record_bytes:,}; the file is damaged, or raise source.max_record_bytes in "
                         "--config if its frames really are that large")


def check_image_file(path: Union[Path, io.BytesIO], limits: SourceConfig, where: str = "") -> None:
    """FrameError when an image file's header claims more than source.max_image_pixels, read without decoding the
    pixels. A header Pillow cannot read is left to the decoder, which then says the file is corrupt.

    Pillow parses only the header at open (OpenCV has no header-only read). Its own decompression-bomb guard
    refuses beyond twice Image.MAX_IMAGE_PIXELS, giving the pixel count but not the size.
    """
    import struct

    from PIL import Image, UnidentifiedImageError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # the config's limit applies, not Pillow's
        try:
            with Image.open(path) as im:
                width, height = int(im.size[0]), int(im.size[1])
        except Image.DecompressionBombError as e:
            # Pillow's message gives the pixel count: "Image size (N pixels) exceeds limit of M pixels, ..."
            found = re.search(r"\((\d+) pixels\)", str(e))
            pixels = int(found.group(1)) if found else 2 * int(Image.MAX_IMAGE_PIXELS or 0)
            if pixels > limits.max_image_pixels:
                raise FrameError(f"{where or path}: the header claims an image of {pixels:,} pixels, more than "
                                 f"source.max_image_pixels = {limits.max_image_pixels:,}; the file is damaged, or "
                                 "raise source.max_image_pixels in --config if it really is that large") from None
            return
        except (UnidentifiedImageError, OSError, ValueError, SyntaxError, EOFError, IndexError, struct.error):
            return
    check_pixels(width, height, limits, where or str(path))


def check_image_bytes(data: bytes, limits: SourceConfig, where: str) -> None:
    """check_image_file for an encoded image in memory (a JPEG frame inside a recording)."""
    check_image_file(io.BytesIO(data), limits, where)
