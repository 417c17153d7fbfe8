"""Sub-pixel tag corners by aligning the tag's known pattern with the image.

A detector's corners come from the tag's outline alone (a few edge pixels per side), which
leaves them a tenth of a pixel or more astray; at 1.5 m a 6 cm tag is 20 pixels wide, so
that is centimetres of depth. Every printed tag36h11 is a known picture, though: the homography
that carries the picture onto the image, fitted by OpenCV's enhanced correlation coefficient
(ECC) over all the tag's pixels, puts the corners within about a hundredth of a pixel on
clean frames. ECC matches brightness and contrast itself, so uneven lighting does not bias it.
The fit runs coarse to fine (a blurred pattern first, which a blurred frame or a poor outline
still pulls in, then a sharp one). A fit that correlates poorly (a hand over the tag) or drifts
far from the outline is refused and the outline's corners kept.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from kgoal.perception.markers import dictionary

CELL = 8  # template pixels per bit of the tag
BITS = 8  # tag36h11's 6 x 6 data bits inside a one-bit black border
MARGIN = 1  # bits of white quiet zone around the black square in the template
# image pixels the template is blurred by: first much (a blurred or badly outlined tag still
# pulls the fit in), then as a camera's optics blur edges
BLURS = (1.5, 0.35)
MIN_CORRELATION = 0.8  # a fit below this is not trusted
# how far a refined corner may move from the outline's: pixels, or this share of the tag's side
# if more (a blurred tag's outline is off by a tenth of its side)
MAX_SHIFT, MAX_SHIFT_SHARE = 1.5, 0.15
ROI_MARGIN = 0.4  # share of the tag's side the image crop extends beyond its corners
ITERATIONS, EPSILON = 50, 1e-6


@lru_cache(maxsize=64)
def _template(marker_id: int) -> np.ndarray:
    import cv2

    side = (BITS + 2 * MARGIN) * CELL
    picture = np.full((side, side), 255, np.uint8)
    start = MARGIN * CELL
    picture[start:start + BITS * CELL, start:start + BITS * CELL] = \
        cv2.aruco.generateImageMarker(dictionary(), marker_id, BITS * CELL)
    return picture.astype(np.float32)


# the black square's corners in template coordinates (pixel centres at integers):
# top left, top right, bottom right, bottom left, as the detectors order them
_LOW, _HIGH = MARGIN * CELL - 0.5, (MARGIN + BITS) * CELL - 0.5
_CORNERS = np.array([[_LOW, _LOW], [_HIGH, _LOW], [_HIGH, _HIGH], [_LOW, _HIGH]], np.float32)


def refine_corners(grey: np.ndarray, marker_id: int, corners: np.ndarray) -> np.ndarray:
    """The tag's four corners (4 x 2 pixels) refined by pattern alignment, or `corners` as
    given when the alignment fails or is not to be trusted."""
    import cv2

    side = float(np.linalg.norm(corners[1] - corners[0]) + np.linalg.norm(corners[2] - corners[1])) / 2
    if not np.isfinite(side) or side < 4:
        return corners
    low = np.maximum(np.floor(corners.min(axis=0) - ROI_MARGIN * side), 0).astype(int)
    high = np.minimum(np.ceil(corners.max(axis=0) + ROI_MARGIN * side),
                      (grey.shape[1], grey.shape[0])).astype(int)
    crop = np.ascontiguousarray(grey[low[1]:high[1], low[0]:high[0]], dtype=np.float32)
    scale = side / (BITS * CELL)  # image pixels per template pixel
    warp = cv2.getPerspectiveTransform(_CORNERS, (corners - low).astype(np.float32))
    warp = (warp / warp[2, 2]).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, ITERATIONS, EPSILON)
    fitted = None
    for blur in BLURS:  # coarse to fine: a blurred pattern pulls in from further, a sharp one pins
        template = cv2.GaussianBlur(_template(marker_id), (0, 0), max(blur / scale, 0.1))
        try:
            correlation, found = cv2.findTransformECC(template, crop, warp.copy(), cv2.MOTION_HOMOGRAPHY,
                                                      criteria, None, 1)
        except cv2.error:  # did not converge
            continue
        if correlation >= MIN_CORRELATION:
            warp = fitted = found
    if fitted is None:
        return corners
    refined = cv2.perspectiveTransform(_CORNERS[None].astype(np.float64), fitted.astype(np.float64))[0] + low
    reach = max(MAX_SHIFT, MAX_SHIFT_SHARE * side)
    if not np.isfinite(refined).all() or np.abs(refined - corners).max() > reach:
        return corners
    return refined
