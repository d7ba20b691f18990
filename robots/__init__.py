"""Robot models, contact sites, site kinematics and effective mass. SI units throughout.

>>> import numpy as np, robots
>>> robot = robots.ur5()                       # CB3 UR5 with the paper's sites A, B, C
>>> sorted(robot.sites)
['A', 'B', 'C']
>>> q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
>>> m = robots.effective_mass(robot, q, "C", [1.0, 0.0, 0.0])   # kg, direction in the world frame
>>> bool(m > 0)
True

Modules: :mod:`robots.model` (Robot, from_urdf, continuous joints, assumptions), :mod:`robots.ur` (built-in
CB3 UR5/UR3 and their sources), :mod:`robots.ur_eseries` (UR3e, UR5e, UR10e, UR16e, UR20), :mod:`robots.franka`
(Panda, FR3), :mod:`robots.kuka` (LBR iiwa 7 / 14), :mod:`robots.sites` (contact sites), :mod:`robots.kinematics`
(site kinematics, effective mass), :mod:`robots.paths` (Cartesian lines by IK), :mod:`robots.example_robots`
(example-robot-data).
"""

from .example_robots import EXAMPLE_ROBOTS, example_robot
from .franka import fr3, panda
from .kinematics import (MODES, JointStates, SiteKinematics, SiteLayout, effective_mass, joint_states, local_jacobians,
                         site_energy, site_jacobians, site_joints, site_kinematics, site_layout)
from .kuka import iiwa7, iiwa14
from .model import (DEFAULT_ACCELERATION_LIMIT, DEFAULT_LINK_RADIUS, Assumption, PositionVelocityLimit, Robot, Segment,
                    Site, from_model, from_urdf, urdf_link_radii, with_armature, with_payload)
from .paths import JointPath, cartesian_line, cartesian_path, frame_pose, solve_ik
from .sites import MAX_SAMPLED_SITES, add_site, add_sites, sample_sites
from .targets import Target, TargetStates, segment_names, target, target_states, targets_of, worst_energy
from .bounds import ChainConstants, chain_constants, energy_bound, speed_bound
from .ur import PAPER_LINK_RADIUS, UR_GEAR_RATIO, UR_ROTOR_INERTIA, ur3, ur5, ur_armature
from .ur_eseries import ur3e, ur5e, ur10e, ur16e, ur20, ur_e_armature

__all__ = [
    "DEFAULT_ACCELERATION_LIMIT", "DEFAULT_LINK_RADIUS", "EXAMPLE_ROBOTS", "MAX_SAMPLED_SITES", "Assumption",
    "JointPath", "JointStates", "MODES", "PAPER_LINK_RADIUS", "PositionVelocityLimit", "Robot", "Segment", "Site",
    "SiteKinematics", "SiteLayout", "UR_GEAR_RATIO", "UR_ROTOR_INERTIA", "add_site", "add_sites", "cartesian_line",
    "cartesian_path", "effective_mass", "example_robot", "fr3", "frame_pose", "from_model", "from_urdf", "iiwa7",
    "iiwa14", "joint_states", "local_jacobians", "panda", "sample_sites", "site_energy", "site_jacobians",
    "site_joints", "site_kinematics", "site_layout", "solve_ik", "ur3", "ur3e", "ur5", "ur5e", "ur10e", "ur16e", "ur20",
    "ur_armature", "ur_e_armature", "urdf_link_radii", "with_armature", "with_payload",
    "ChainConstants", "Target", "TargetStates", "chain_constants", "energy_bound", "segment_names", "speed_bound", "target",
    "target_states", "targets_of", "worst_energy",
]
