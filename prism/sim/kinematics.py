"""Batched forward kinematics of the arm in numpy, read off the compiled model.

The batched env computes the tool-centre point from qpos itself instead of through sensors, because
MuJoCo's sensors are evaluated before integration and would lag one physics step behind the state.
This keeps observations an exact function of the stored state (replays and restores reproduce them).
"""
from __future__ import annotations

import numpy as np

from prism.sim.math3d import quat_to_mat

_CHAIN = ("link1", "link2", "link3", "link4", "link5", "link6", "link7")


class ArmKinematics:
    def __init__(self, model):
        self.offsets_pos = []
        self.offsets_rot = []
        for name in (*_CHAIN, "hand"):
            body = model.body(name)
            self.offsets_pos.append(np.array(body.pos, dtype=np.float64))
            self.offsets_rot.append(quat_to_mat(np.array(body.quat, dtype=np.float64)))
        self.base_pos = np.array(model.body("link0").pos, dtype=np.float64)
        self.tcp_local = np.array(model.site("tcp").pos, dtype=np.float64)

    def tcp_pose(self, arm_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """arm_q (N, 7) -> tcp position (N, 3) and rotation matrix (N, 3, 3), world frame."""
        n = arm_q.shape[0]
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        pos = np.broadcast_to(self.base_pos, (n, 3)).copy()
        c, s = np.cos(arm_q), np.sin(arm_q)
        for i in range(7):
            pos = pos + rot @ self.offsets_pos[i]
            rot = rot @ self.offsets_rot[i]
            rz = np.zeros((n, 3, 3))
            rz[:, 0, 0] = c[:, i]
            rz[:, 0, 1] = -s[:, i]
            rz[:, 1, 0] = s[:, i]
            rz[:, 1, 1] = c[:, i]
            rz[:, 2, 2] = 1.0
            rot = rot @ rz
        pos = pos + rot @ self.offsets_pos[7]
        rot = rot @ self.offsets_rot[7]
        pos = pos + rot @ self.tcp_local
        return pos, rot
