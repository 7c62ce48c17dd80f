"""tamp.motion.world_kinematics: IK of a world's arm keeps a margin inside the joint bounds."""

import numpy as np

from robots.kinematics import tcp_transform
from scenes.layout_sim import scene_from_categories
from scenes.world import World
from tamp.motion.world_kinematics import IK_LIMIT_MARGIN, WorldKinematics


def test_a_pose_reached_at_joint_7s_bound_is_solved_a_margin_inside_it():
    with World(scene_from_categories(["cup"], 0, "wk")) as w:
        kin = WorldKinematics(w)
        lim = w.config.arm
        q = np.array(w.config.home, dtype=float)
        q[6] = lim.position_max[6]  # 2.8973: a solution from this seed would be the seed itself
        pose = tcp_transform(q, w.robot.base_pose())
        got = kin.ik(pose, [q], None)
        assert got is not None
        assert np.all(got >= lim.position_min + IK_LIMIT_MARGIN - 1e-12)
        assert np.all(got <= lim.position_max - IK_LIMIT_MARGIN + 1e-12)
        reached = tcp_transform(got, w.robot.base_pose())
        assert np.linalg.norm(reached[:3, 3] - pose[:3, 3]) < 1e-3  # the same pose, other joints taking the turn
        assert np.allclose(reached[:3, :3], pose[:3, :3], atol=1e-2)
