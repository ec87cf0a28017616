"""A pinhole camera looking at the scene, and the body-to-world rotation of the vehicle.

World points are NED (the simulator's frame); the camera works in ENU (east, north, up) so that "up"
is up on the screen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def ned_to_enu(points: np.ndarray) -> np.ndarray:
    """(..., 3) NED -> ENU: (north, east, down) -> (east, north, up)."""
    p = np.asarray(points, dtype=np.float64)
    return np.stack([p[..., 1], p[..., 0], -p[..., 2]], axis=-1)


def body_to_world(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi), mapping FRD body vectors to NED world vectors."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])


@dataclass
class Camera:
    """Perspective projection of ENU points into a panel of the frame.

    ``center``: the ENU point looked at; ``azimuth``: direction from which the camera looks, degrees
    clockwise from north (90: from the east, so north is to the right); ``elevation``: degrees above
    the horizon; ``distance``: m from ``center``; ``focal``: pixels; ``origin``: the pixel ``center``
    projects to.
    """

    center: np.ndarray
    azimuth: float
    elevation: float
    distance: float
    focal: float
    origin: tuple[float, float]

    def __post_init__(self) -> None:
        az, el = np.radians(self.azimuth), np.radians(self.elevation)
        back = np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])  # center -> eye
        self.eye = np.asarray(self.center, dtype=np.float64) + self.distance * back
        forward = -back
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        self._rows = np.stack([right, up, forward])

    def project(self, enu: np.ndarray) -> np.ndarray:
        """(..., 3) ENU -> (..., 2) pixels (x right, y down); points behind the camera give NaN."""
        cam = (np.asarray(enu, dtype=np.float64) - self.eye) @ self._rows.T
        depth = cam[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(depth > 1e-3, self.focal / depth, np.nan)
        return np.stack([self.origin[0] + cam[..., 0] * scale, self.origin[1] - cam[..., 1] * scale], axis=-1)
