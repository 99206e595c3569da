"""Ground-truth column estimates by ray casting, without rendering a frame.

The segmentation rendering (:meth:`~evorob.vision.render.HallwayRenderer.ground_mask`)
names the geom each pixel sees; the lowest non-ground pixel of a column is its
truth. Casting MuJoCo rays through the pixel centres of the twelve columns
only gives the same rows (the pinhole camera's rays, :meth:`Camera.rays`)
for a fraction of the cost, and needs no GL context: long ground-truth
studies use it (``truth = "rays"`` in the drive config; ``"render"`` keeps
the segmentation rendering).
"""

from __future__ import annotations

import numpy as np

from evorob.vision.drive.world import World
from evorob.vision.labels import GROUND_TO_TOP
from evorob.vision.render import import_mujoco

__all__ = ["RayTruth"]


class RayTruth:
    """Per-column truth of a world from ray casts.

    Args:
        world: the world (its hallway's model and camera).

    Raises:
        ImportError: MuJoCo is missing.
    """

    def __init__(self, world: World) -> None:
        mj = import_mujoco()
        self._mj = mj
        hallway = world.hallway
        self.camera = hallway.camera
        self.model = mj.MjModel.from_xml_string(hallway.xml, dict(hallway.assets))
        self.data = mj.MjData(self.model)
        ground = np.zeros(self.model.ngeom, bool)
        for name, is_ground in zip(hallway.geom_names, hallway.ground, strict=True):
            ground[mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_GEOM, name)] = is_ground
        self.geom_is_ground = ground
        self._dirty = True

    def move_geoms(self, ids: np.ndarray, positions: np.ndarray) -> None:
        """Place geoms (model order) at ``(k, 3)`` positions (walking people)."""
        self.model.geom_pos[np.asarray(ids, dtype=np.intp)] = positions
        self._dirty = True

    def rows(self, x: float, y: float, yaw: float, columns: np.ndarray) -> np.ndarray:
        """The lowest non-ground row of each column seen from a camera pose.

        Args:
            x, y, yaw: the camera's floor position (metres) and heading (radians).
            columns: ``(n,)`` image columns.

        Returns:
            ``(n,)`` float64 rows (``-1`` where the column sees ground to the top).
        """
        if self._dirty:
            self._mj.mj_kinematics(self.model, self.data)
            self._dirty = False
        cam = self.camera
        h = cam.height
        columns = np.asarray(columns)
        rr = np.tile(np.arange(h, dtype=np.float64), len(columns))
        cc = np.repeat(columns.astype(np.float64), h)
        dirs = np.ascontiguousarray(cam.rays(rr, cc, yaw).reshape(-1))
        n = len(rr)
        geomid = np.zeros(n, np.int32)
        dist = np.zeros(n)
        origin = np.array([x, y, cam.height_m])
        self._mj.mj_multiRay(
            self.model, self.data, origin, dirs, None, 1, -1, geomid, dist, None, n, 1e3
        )
        # Pixels that see nothing are not ground (as in the segmentation rendering).
        ground = (geomid >= 0) & self.geom_is_ground[np.maximum(geomid, 0)]
        non_ground = ~ground.reshape(len(columns), h)
        from_bottom = np.argmax(non_ground[:, ::-1], axis=1)
        out = (h - 1 - from_bottom).astype(np.float64)
        out[~non_ground.any(axis=1)] = GROUND_TO_TOP
        return out
