"""Fixed frame conversions shared by the dataset readers.

ARKit (and so EgoDex and the raw Vision Pro stream) uses a right-handed world frame with +y up, +x to
the right and +z toward the viewer (backwards). DexTwist's world frame is z up (design §3.1), obtained
exactly as the avp-stream package does it (its ``YUP2ZUP``): a rotation of +90° about the x axis,

    R_zup_from_yup = [[1, 0,  0],
                      [0, 0, -1],
                      [0, 1,  0]]        (x, y, z)_zup = (x, −z, y)_yup

so ARKit's up (+y) becomes +z, ARKit's forward (−z) becomes +y, and x stays. It is a proper rotation
(det = +1), so right-handed frames stay right-handed.
"""

from __future__ import annotations

import numpy as np

#: (3, 3) rotation taking ARKit y-up world coordinates to DexTwist's z-up world (+90° about x).
R_ZUP_FROM_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

#: (4, 4) homogeneous form of :data:`R_ZUP_FROM_YUP`.
T_ZUP_FROM_YUP = np.eye(4)
T_ZUP_FROM_YUP[:3, :3] = R_ZUP_FROM_YUP


def yup_to_zup(T: np.ndarray) -> np.ndarray:
    """(..., 4, 4) poses in the ARKit y-up world → the same poses in the z-up world (left-multiplied)."""
    return np.einsum("ij,...jk->...ik", T_ZUP_FROM_YUP, np.asarray(T, dtype=float))
