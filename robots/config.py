"""Which robot to load: :class:`RobotConfig` entries, one per biped, and the registry ``ROBOT_CONFIGS``.

A new biped needs only a new :class:`RobotConfig`; nothing else in ``robots`` (and nothing in
``controller`` or ``reference``) knows about Talos, iCub or the G1. A URDF with box collision soles and an
SRDF posture (Talos) is read as it is; a URDF without box soles gets its sole rectangle from
:class:`SoleRectangle`, and one without an SRDF its posture from joint values (``posture_joints_rad``).
"""

from __future__ import annotations

from dataclasses import dataclass

from reference.bos import check_bos_exponent
from reference.errors import InvalidParameterError
from reference.request import SWING_LAWS
from reference.validation import check_finite, check_positive, check_real

__all__ = ["ROBOT_CONFIGS", "GaitDefaults", "RobotConfig", "SoleRectangle"]


@dataclass(frozen=True)
class SoleRectangle:
    """A flat rectangular sole given in the config, for URDFs whose feet have no box collision.

    The loader adds a sole frame on each foot (named by :attr:`RobotConfig.left_sole_frame` /
    ``right_sole_frame``) at the centre of the rectangle, on its contact plane, with the parent frame's
    axes (x forward, z up out of the sole: the parent frame must be oriented so); the MuJoCo test bed
    gets a box of this footprint whose bottom is that plane, in place of the foot's own collision geoms.
    A box rather than the URDF's contact points (the G1's four spheres): the whole-body QP's wrench cone
    is that of a rectangle, and one geom per sole is what the contact reader measures.

    Attributes:
        left_parent_frame / right_parent_frame: existing frames on the feet (URDF links or frames).
        center_in_parent_m: (x, y, z) of the left rectangle's centre on the contact plane, in the left
            parent frame [m]; the right one is the mirror image (y negated).
        length_m / width_m: rectangle extents along the sole x / y axes [m].
        thickness_m: height of the MuJoCo box above the contact plane [m] (inside the foot).
    """

    left_parent_frame: str
    right_parent_frame: str
    center_in_parent_m: tuple[float, float, float]
    length_m: float
    width_m: float
    thickness_m: float = 0.01

    def __post_init__(self) -> None:
        check_finite("center_in_parent_m", self.center_in_parent_m)
        if len(self.center_in_parent_m) != 3:
            raise InvalidParameterError("center_in_parent_m", self.center_in_parent_m, "an (x, y, z) in m")
        for name in ("length_m", "width_m", "thickness_m"):
            check_positive(name, getattr(self, name))


@dataclass(frozen=True)
class GaitDefaults:
    """Default gait numbers of a robot, scaled by its leg (CoM height l) through dynamic similarity.

    Talos is the reference (l = 0.88 m): 0.4 m/s in 0.25 m steps at 1.6 steps/s, 5 cm swing height.
    Another robot keeps the Froude number v^2 / (g l), the dimensionless cadence f / sqrt(g / l), and
    step length and swing height in proportion to l (:func:`robots.gait.default_gait`).

    Attributes:
        froude_number: v^2 / (g l) of the default speed [-] (0.0185 is Talos' 0.4 m/s).
        speed_mps: the default speed [m/s] when set; ``None`` = from ``froude_number``.
        cadence_per_root_g_over_l: step frequency / sqrt(g / l) [-] (Talos: 1.6 / sqrt(9.81 / 0.88)).
        step_length_range_per_l: (min, max) default step length / l [-] (Talos: 0.10 and 0.30 m).
        swing_height_per_l: swing clearance / l [-] (Talos: 0.05 m).
        step_width_m: lateral distance between the soles [m]; ``None`` = the nominal foot separation.
        ramp_steps: steps of the start's speed-up and of the stop's slow-down (the request's
            ``ramp_up_steps`` / ``ramp_down_steps``): a robot whose sole cannot give the CoM acceleration of
            a one-step start at speed needs more.
        ramp_down_steps: the stop's own number of steps when set (the request's ``ramp_down_steps``);
            ``None`` = ``ramp_steps``.
        swing_law: the request's ``swing_law`` (``"eq7"`` or ``"minimum_jerk"``).
        start_liftoff_mos_m: the request's ``start_liftoff_mos_m`` [m]: the eq. (9) MoS of the plan's XCoM at
            the first lift-off, given by leaning the CoM forward in the initial double support; ``None`` =
            the start from rest, with no lean (the G1 and iCub, whose walks were tuned before the lean).
        step_adaptation_from_froude: walks at this Froude number v^2 / (g l) or above adapt their footsteps
            by default (``saddlewalk walk`` without ``--[no-]step-adaptation``,
            :func:`robots.gait.default_step_adaptation`); ``None``: fixed footsteps at every speed.
    """

    froude_number: float = 0.02
    speed_mps: float | None = None
    cadence_per_root_g_over_l: float = 0.479
    step_length_range_per_l: tuple[float, float] = (0.114, 0.341)
    swing_height_per_l: float = 0.057
    step_width_m: float | None = None
    ramp_steps: int = 1
    ramp_down_steps: int | None = None
    swing_law: str = "eq7"
    start_liftoff_mos_m: float | None = None
    step_adaptation_from_froude: float | None = None

    def __post_init__(self) -> None:
        check_positive("froude_number", self.froude_number)
        if self.step_adaptation_from_froude is not None:
            check_positive("step_adaptation_from_froude", self.step_adaptation_from_froude)
        if self.start_liftoff_mos_m is not None:
            check_real("start_liftoff_mos_m", self.start_liftoff_mos_m)
        if not isinstance(self.ramp_steps, int) or isinstance(self.ramp_steps, bool) or self.ramp_steps < 1:
            raise InvalidParameterError("ramp_steps", self.ramp_steps, "an integer >= 1")
        down = self.ramp_down_steps
        if down is not None and (not isinstance(down, int) or isinstance(down, bool) or down < 1):
            raise InvalidParameterError("ramp_down_steps", down, "an integer >= 1 or None")
        if self.swing_law not in SWING_LAWS:
            raise InvalidParameterError("swing_law", self.swing_law, f"one of {SWING_LAWS}")
        if self.speed_mps is not None:
            check_positive("speed_mps", self.speed_mps)
        check_positive("cadence_per_root_g_over_l", self.cadence_per_root_g_over_l)
        lo, hi = self.step_length_range_per_l
        check_positive("step_length_range_per_l", lo)
        if hi < lo:
            raise InvalidParameterError("step_length_range_per_l", self.step_length_range_per_l, "min <= max")
        check_positive("swing_height_per_l", self.swing_height_per_l, allow_zero=True)
        if self.step_width_m is not None:
            check_positive("step_width_m", self.step_width_m)


@dataclass(frozen=True)
class RobotConfig:
    """Files and names that describe one biped, and what must differ per robot.

    Attributes:
        name: registry key, e.g. ``"talos"``.
        urdf_file: URDF for the Pinocchio model and visualisers, relative to ``package_dir`` (or absolute).
        box_urdf_file: the same robot with box collision soles, for MuJoCo and the sole rectangles;
            ``None`` = ``urdf_file``, with the soles of ``sole``.
        srdf_file: SRDF with the nominal posture (``group_state``); ``None``: the posture is the URDF's zero
            configuration with ``posture_joints_rad`` applied.
        posture_name: name of the SRDF ``group_state`` used as ``q_nominal`` (e.g. ``"half_sitting"``).
        left_sole_frame: Pinocchio frame on the left sole (z up, origin near the sole plane); with
            ``sole`` set, the name of the frame the loader creates.
        right_sole_frame: Pinocchio frame on the right sole.
        locked_joints: joints frozen at the nominal posture (``pin.buildReducedModel``; welded in MuJoCo).
        package_dir: directory the relative paths are resolved against; ``None`` means the
            example-robot-data ``robots`` directory found through the ``example_robot_data`` package.
        left_hand_frame: a frame on the left hand (tests, visualisers); optional.
        right_hand_frame: a frame on the right hand; optional.
        torso_frame: the frame whose orientation the whole-body QP's torso task controls; ``None`` = the
            floating base (a robot without a torso joint).
        pelvis_frame: the frame whose orientation the whole-body QP's pelvis task controls; ``None`` = the
            floating base's own frame (a robot whose base frame is not x forward, z up at the nominal
            posture names an ``upright_frames`` frame on it: iCub's root_link has x backward).
        sole: the sole rectangles, for a URDF without box soles; ``None`` = boxes from ``box_urdf_file``.
        posture_joints_rad: ``(joint, angle [rad])`` set on top of the SRDF posture (or of zero).
        level_soles: after the posture, move the leg joints (damped least squares) so that both soles
            are flat on the floor at one height, the base upright and the CoM above the soles' midpoint;
            for postures that are not flat as given (the iCub SRDF's soles are pitched 3.6 degrees).
        upright_frames: ``(new frame, parent frame)`` pairs: frames the loader adds on their parents,
            oriented at ``q_nominal`` like the soles' heading (x forward, z up), for the whole-body QP's
            orientation tasks on robots whose link frames point elsewhere (iCub's chest: z sideways).
        joint_armature_kg_m2: reflected rotor inertia of every actuated joint [kg m^2], in the Pinocchio
            model (``model.armature``, so in the whole-body QP's mass matrix) and in MuJoCo alike; URDFs
            leave it out, and without it a light link between two joints (the G1's 0.07 kg ankle pitch
            link) makes a mode too fast for a 1 kHz torque loop.
        contact_time_constant_s: MuJoCo contact time constant of the robot-floor contacts [s] (``solref``
            [0], damping ratio 1); ``None`` = MuJoCo's 0.02 s. A soft contact sinks by about g tc^2 (4 mm at
            0.02 s) and lets a narrow sole rock on its edges (the G1's 5 cm sole rolls 0.07 rad in stance).
        controller_joint_limits_rad: ``(joint, lower, upper)`` [rad] (``None``: the URDF's): the position
            range the controller keeps a joint in (``RobotModel.q_min`` / ``q_max``: the whole-body QP's
            joint-limit dampers, the footstep reach's IK), inside the URDF's; the test bed keeps the URDF's.
            E.g. a knee kept bent: iCub's URDF lets it pass straight into 0.40 rad of hyperextension.
        gait: default gait numbers (:class:`GaitDefaults`).
        min_base_height_m: a base below this height above the floor counts as a fall [m].
        wbc_overrides / mpc_overrides: ``(field, value)`` pairs that replace the whole-body QP's /
            MPC's class defaults for this robot (a field set explicitly by the user is kept).
        adapted_mpc_overrides: ``(field, value)`` pairs that replace or extend ``mpc_overrides`` in a walk
            whose MPC moves the footsteps (``WalkConfig.step_adaptation``), e.g. the eq. 9 rows kept for
            foot placement on a robot whose fixed-footstep walks drop them (iCub).
        step_limits_options: ``(keyword, value)`` pairs for :func:`robots.step_limits` (the reach box of
            the footstep MPC, ``--step-adaptation``), e.g. ``base_follows_pendulum`` for a robot whose
            nominal knee is almost straight (iCub).
        swing_zmp_gain_s2: the swing leg's momentum in the MPC's LIP [s^2]: the effective ZMP is moved by
            this gain times the planned swing foot's horizontal acceleration
            (``controller.walk.swing_zmp``); 0 = the plain LIP. Fitted on walk logs (the ZMP the CoM's
            acceleration implies minus the measured one, against the swing foot's acceleration).
        bos_p: the exponent p of the robot's eq. 9 BoS (``reference.BosParams.p``; a = e = d_h / 2 from its
            sole): 1 the diamond, 2 the ellipse (README, eq. 9). The walk's MPC then has 4 BoS rows for
            p = 1 and :data:`controller.walk.config.BOS_ROWS_ABOVE_DIAMOND` for p > 1 (its inscribed
            polygon), where ``MpcProblemConfig.n_bos_rows`` is left at its default; where the BoS holds
            the soles (``bos_sole_inset_m``, with step adaptation), the hull's 6 whatever p.
        bos_sole_inset_m: where set, the BoS of a walk with step adaptation also holds the robot's soles
            less this inset on every side [m] (``reference.BosParams.sole_length_m``: the hull of eq. 9's
            shape and the soles of its CoP pair; README "the soles' hull"; 6 MPC rows); None (default), and
            with fixed footsteps: eq. 9 alone.
    """

    name: str
    urdf_file: str
    box_urdf_file: str | None
    srdf_file: str | None
    posture_name: str | None
    left_sole_frame: str
    right_sole_frame: str
    locked_joints: tuple[str, ...] = ()
    package_dir: str | None = None
    left_hand_frame: str | None = None
    right_hand_frame: str | None = None
    torso_frame: str | None = None
    pelvis_frame: str | None = None
    sole: SoleRectangle | None = None
    posture_joints_rad: tuple[tuple[str, float], ...] = ()
    level_soles: bool = False
    upright_frames: tuple[tuple[str, str], ...] = ()
    joint_armature_kg_m2: float = 0.0
    contact_time_constant_s: float | None = None
    controller_joint_limits_rad: tuple[tuple[str, float | None, float | None], ...] = ()
    gait: GaitDefaults = GaitDefaults()
    min_base_height_m: float = 0.6
    wbc_overrides: tuple[tuple[str, float], ...] = ()
    mpc_overrides: tuple[tuple[str, float | str], ...] = ()
    adapted_mpc_overrides: tuple[tuple[str, float | str], ...] = ()
    step_limits_options: tuple[tuple[str, bool | float], ...] = ()
    swing_zmp_gain_s2: float = 0.0
    bos_p: float = 1.0
    bos_sole_inset_m: float | None = None

    def __post_init__(self) -> None:
        check_finite("swing_zmp_gain_s2", self.swing_zmp_gain_s2)
        check_bos_exponent("bos_p", self.bos_p)
        if self.bos_sole_inset_m is not None:
            check_positive("bos_sole_inset_m", self.bos_sole_inset_m, allow_zero=True)
        if self.box_urdf_file is None and self.sole is None:
            raise InvalidParameterError(
                "sole", None, f"a SoleRectangle for robot {self.name!r}: it names no box_urdf_file")
        if self.srdf_file is not None and self.posture_name is None:
            raise InvalidParameterError("posture_name", None, f"an SRDF group_state of {self.srdf_file!r}")
        check_positive("min_base_height_m", self.min_base_height_m)
        check_positive("joint_armature_kg_m2", self.joint_armature_kg_m2, allow_zero=True)
        if self.contact_time_constant_s is not None:
            check_positive("contact_time_constant_s", self.contact_time_constant_s)


_TALOS_UPPER_BODY: tuple[str, ...] = (
    "torso_1_joint",
    "torso_2_joint",
    "head_1_joint",
    "head_2_joint",
    *(f"arm_left_{i}_joint" for i in range(1, 8)),
    *(f"arm_right_{i}_joint" for i in range(1, 8)),
    "gripper_left_joint",
    "gripper_right_joint",
)

_TALOS_COMMON = {
    "srdf_file": "talos_data/srdf/talos.srdf",
    "posture_name": "half_sitting",
    "left_sole_frame": "left_sole_link",
    "right_sole_frame": "right_sole_link",
    "left_hand_frame": "gripper_left_base_link",
    "right_hand_frame": "gripper_right_base_link",
    "torso_frame": "torso_2_link",
    # the plan's XCoM 1 cm inside the first single support's eq. 9 BoS at its lift-off (the plan's BoS, the
    # diamond, which lies inside the walk's ellipse below: conservative) (the MPC's margin,
    # GaitRequest's default): the start from rest has -1.7 cm there at 0.4 m/s (reference.planner.start_lean)
    "gait": GaitDefaults(speed_mps=0.4, start_liftoff_mos_m=0.01),
    # Eq. 9's ellipse (session 15, README "eq. 9"): the diamond is 2.0 cm wide (AP) over a CoP of the
    # side-by-side stance, where the paper builds the BoS from the XCoM's AP range over the foot (d_h / 2 =
    # 5.25 cm); the ellipse keeps 4.1 cm of it. With the diamond no setting kept the undisturbed walks'
    # single-support MoS >= 0 (0.6 m/s: -1.2 cm adapted); with the ellipse (8 MPC rows) all five do
    "bos_p": 2.0,
    # The soles' hull (session 16, README "the soles' hull"): with step adaptation the BoS holds both soles
    # of its CoP pair less 1 cm, where eq. 9 alone is 4 cm wide over a CoP against a 13 x 21 cm sole (its
    # ellipse lies inside the soles' hull: a = e = 5.25 cm < 5.5 cm)
    "bos_sole_inset_m": 0.01,
}

# iCub (example-robot-data's icub_description: the reduced URDF has the neck fixed, 29 joints left).
# Its feet carry Collada collision meshes, which MuJoCo cannot read: the sole is the bottom face of
# icub_simple_collision_l_foot.dae (Y-up), 0.156 m x 0.061 m, its centre 4.9 cm ahead of the l_sole frame.
_ICUB_ARMS: tuple[str, ...] = tuple(
    f"{side}_{joint}"
    for side in ("l", "r")
    for joint in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch",
                  "wrist_yaw")
)
_ICUB_COMMON = {
    "urdf_file": "icub_description/robots/icub_reduced.urdf",
    "box_urdf_file": None,
    "srdf_file": "icub_description/srdf/icub.srdf",
    "posture_name": "half_sitting",
    "left_sole_frame": "l_sole_centre",
    "right_sole_frame": "r_sole_centre",
    "left_hand_frame": "l_hand",
    "right_hand_frame": "r_hand",
    "torso_frame": "chest_upright",
    "pelvis_frame": "root_upright",
    "upright_frames": (("chest_upright", "chest"), ("root_upright", "root_link")),
    "sole": SoleRectangle(left_parent_frame="l_sole", right_parent_frame="r_sole",
                          center_in_parent_m=(0.049, 0.0, 0.0), length_m=0.156, width_m=0.060),
    # the SRDF stance (0.21 m) narrowed to 0.15 m by the hip roll (the track before the 0.12 m below): started
    # from the SRDF's, the
    # plan's first single support stands on the wide stance and its CoM there needs a ZMP up to 4 cm
    # inside the 6 cm sole's inner edge (LIP ZMP c - c_ddot / omega^2 of the plan); the adapting MPC moved
    # that first footstep 15 cm outward. Narrowed, the adapted 20-step walks complete (README, iCub rows)
    "posture_joints_rad": (("l_hip_roll", 0.022), ("r_hip_roll", 0.022)),
    "level_soles": True,
    # Talos' dimensionless cadence (2.2 steps/s here) saturates iCub's ankles (24 N m pitch, 11 N m roll):
    # 1.7 steps/s at Fr 0.02 in 0.18 m steps, on a 0.15 m track (the SRDF stance is 0.21 m wide). A two-step
    # stop: with one, the adapted 0.05 m/s side-step's CoM was 3 cm behind its plan at the last lift-off
    # (the MPC's ZMP on the stance sole's edge in the step before) and its closing step went 21 cm out to
    # catch it, 14.3 mm slip; with two, 4.5 mm and the closing foot in place (README, iCub rows).
    # Issue 15, Fr 0.06 (0.53 m/s in 0.215 m steps at 2.5 steps/s): the minimum-jerk swing and a 3-step
    # start, with the MPC settings and the swing ZMP shift below. With eq. 7's swing the swing foot lags
    # its reference by up to 36 mm and lands 80-140 ms late (20 steps fall at step 6); with eq. 7 and the
    # foot weight 300 it lands on time but the 30 N m stance knee saturates (step 7). With a 1-step start:
    # step 4 of 20
    # Brisk walks (Fr >= 0.03, 0.374 m/s) adapt their footsteps by default: with the bent knee below they
    # complete at 0.45-0.55 m/s adapted, 20 and 30 steps; with fixed footsteps 0.45-0.55 m/s fall at
    # steps 6-13 (README, iCub rows). A 0.12 m track (0.15 m before): on 0.15 m the 0.074 m/s side-step's
    # plan asks a LIP ZMP up to 6.4 cm inside the stance sole's centre (half width 3 cm) and its fixed
    # footsteps fell at step 9 of 20; on 0.12 m it completes, and so does every iCub row (README)
    "gait": GaitDefaults(cadence_per_root_g_over_l=0.379, step_length_range_per_l=(0.114, 0.45),
                         step_width_m=0.12, ramp_steps=3, ramp_down_steps=2, swing_law="minimum_jerk",
                         step_adaptation_from_froude=0.03),
    # The knees kept 0.05 rad bent (the URDF allows 0.40 rad of hyperextension): the whole-body QP swung
    # the foot forward by straightening the swing knee through 0 to +0.24 rad, where the leg has no
    # vertical authority; the foot rose 8 mm of its 27 mm clearance and landed 60-130 ms late (0.50 m/s
    # adapted, step 8 of 20). Bent, 0.45-0.55 m/s adapted complete; -0.03 / -0.04 / -0.06 rad complete
    # them too, -0.07 / -0.10 fall at 0.55 m/s (README, iCub rows)
    "controller_joint_limits_rad": (("l_knee", None, -0.05), ("r_knee", None, -0.05)),
    "min_base_height_m": 0.35,
    # 3 cm half-width soles: the Talos CoP margin (15 mm) would leave half of it; 4 mm (branch icubpush)
    # raised the adapted sideways push survival 0.10 / 0.10 -> 0.16 / 0.14 m/s but the adapted 0.31 m/s turn
    # then slipped 5.1 mm, above issue 15's 5 mm, so 8 mm stays (README, iCub push). The pelvis task acts
    # on root_upright (root_link has x backward); with the task off (base_weight 0) the pelvis wobbled
    # 5-10 degrees in roll and pitch and the 20-step walk fell at step 7
    "wbc_overrides": (("cop_margin_m", 0.008), ("base_weight", 0.1), ("com_weight", 100.0)),
    # Issue 15, Fr 0.06: the MPC's knots on the contact events (the MPC's default; the 0.081 s double
    # support is shorter than one 0.1 s grid interval) without the eq. 9 rows ("zmp"): with the grid and
    # the rows the MPC diverges on the exact LIP (bench/lip_walk.py --robot icub --speed 0.53 --steps 20: the
    # CoM 0.5 m off the plan 3.2 s into it); contact knots and "zmp" track it to 2.3 / 0.8 cm (with the rows:
    # 5.0 / 1.8 cm, and the walk falls at step 3: the plan's XCoM leaves the small diamond in 771 of 934
    # solves).
    # (Before, the grid: with contact knots and the config before, the 4-step walk's base sank; with this
    # config the 4-step walk completes, tests/test_robots_humanoids.py)
    "mpc_overrides": (("constraint_set", "zmp"),),
    # with step adaptation the eq. 9 rows stay: without them the footstep MPC zig-zags the side-step's
    # footsteps (-84 / +93 mm at steps 6-7 of the 0.05 m/s side-step) and it falls at step 15 of 20
    "adapted_mpc_overrides": (("constraint_set", "zmp+mos"),),
    # the footstep MPC's reach (--step-adaptation): at the nominal height the almost straight knee (0.2 rad)
    # gives 6.9 cm steps (0.18 m planned: the MPC shortened every step and the walk fell at step 3); with
    # the base at eq. 3's height and a step from both legs' reach: 0.275 m, widths 0.111-0.363 m (0.279 m
    # before the knees were kept bent); the base never raised above the nominal: widths 0.045-0.363 m (with
    # 0.111 m the adapted 0.074 m/s side-step, whose plan steps 0.107 m across on the 0.15 m track, fell at
    # step 6 of 20, and on the 0.12 m track, 0.077 m across, the adapted 0.05 m/s side-step at step 6)
    "step_limits_options": (("base_follows_pendulum", True), ("step_from_both_reaches", True),
                            ("base_never_raised", True)),
    # the swing leg's momentum in the MPC's LIP (controller/walk/swing_zmp.py), fitted on iCub's own logs:
    # -4.9 / -5.0 mm per m/s^2 at 0.53 / 0.31 m/s (R^2 0.94 / 0.89); without it 0.53 m/s falls at step 7
    "swing_zmp_gain_s2": -0.005,
}

# Unitree G1 (example-robot-data's g1_description, 29 joints, no SRDF). Each foot carries four 5 mm
# contact spheres at x = -0.05 / 0.12 m, y = +-0.025 (heel) / +-0.03 (toe), z = -0.03 m in the ankle roll
# link: the sole is the rectangle their centres span (the heel's width), on the plane of their bottoms.
_G1_ARMS: tuple[str, ...] = tuple(
    f"{side}_{joint}_joint"
    for side in ("left", "right")
    for joint in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll", "wrist_pitch",
                  "wrist_yaw")
)
_G1_COMMON = {
    "urdf_file": "g1_description/urdf/g1_29dof_rev_1_0.urdf",
    "box_urdf_file": None,
    "srdf_file": None,
    "posture_name": None,
    "left_sole_frame": "left_sole_centre",
    "right_sole_frame": "right_sole_centre",
    "left_hand_frame": "left_wrist_yaw_link",
    "right_hand_frame": "right_wrist_yaw_link",
    "torso_frame": "torso_upright",  # torso_link is pitched 8 mrad in the levelled posture
    "upright_frames": (("torso_upright", "torso_link"),),
    "sole": SoleRectangle(left_parent_frame="left_ankle_roll_link",
                          right_parent_frame="right_ankle_roll_link",
                          center_in_parent_m=(0.035, 0.0, -0.035), length_m=0.17, width_m=0.05),
    # knees bent (the zero posture has them straight), arms off the hips; then levelled
    "posture_joints_rad": (
        *((f"{side}_{joint}_joint", angle) for side in ("left", "right")
          for joint, angle in (("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3))),
        ("left_shoulder_roll_joint", 0.2), ("right_shoulder_roll_joint", -0.2),
        ("left_elbow_joint", 0.6), ("right_elbow_joint", 0.6),
    ),
    "level_soles": True,
    "joint_armature_kg_m2": 0.01,  # the order of Unitree's published rotor inertias (0.004-0.025)
    "contact_time_constant_s": 0.005,
    # as for iCub: 1.44 steps/s at Fr 0.02 in 0.25 m steps (Talos' 0.479 gives 1.8 steps/s and falls at
    # step 3), on a 0.18 m track (the levelled stance is 0.24 m wide on 5 cm wide soles). The minimum-jerk
    # swing (issue 15): with eq. 7's the 20-step side-step at 0.05 m/s fell at step 13 and the 20-step
    # turn at 0.3 rad/s at step 11 (14 with this swing alone; both passed with the knots at t0 + k dt
    # and pass with this round's settings below)
    # 3-step ramps (issue 15, Fr 0.06): from rest to 0.63 m/s in one step needs 2.45 m/s^2, the sole gives 1.3
    "gait": GaitDefaults(cadence_per_root_g_over_l=0.379, step_length_range_per_l=(0.114, 0.45),
                         step_width_m=0.18, swing_law="minimum_jerk", ramp_steps=3),
    "min_base_height_m": 0.45,
    # 2.5 cm half-width soles. The CoM weight 300 (issue 15, Fr 0.06; Talos' 10 before): with 10 the 0.63 m/s
    # walk falls at step 6 of 20, with 300 it walks 20 (with the swing ZMP shift below)
    "wbc_overrides": (("cop_margin_m", 0.005), ("osqp_max_iter", 4000), ("com_weight", 300.0)),
    # with Talos' CoM weight (10) the MPC's CoM falls behind the plan by 1 cm per 2 steps and the walk
    # falls at step 9; 30 holds it (20 steps, 0.0 cm final error).
    # Issue 15, Froude number 0.06 (0.63 m/s in 0.304 m steps at 2.07 steps/s, a 0.097 s double support): the
    # MPC's knots on the contact events (the MPC's default) without the eq. 9 rows ("zmp"). With the knots at
    # t0 + k dt ("relative", before) and the eq. 9 rows the MPC does not walk this plan even on the exact LIP
    # (bench/lip_walk.py: the CoM leaves the plan by 0.5 m within 2.5 s; contact knots without the rows: 2.2 /
    # 0.9 cm). The 20-step turn and side-steps at 0.36 m/s pass with these settings too (README)
    "mpc_overrides": (("w_com_pos", 30.0), ("knot_alignment", "contacts"), ("constraint_set", "zmp")),
    # the swing leg's momentum in the MPC's LIP (controller/walk/swing_zmp.py): on the robot at 0.63 m/s it
    # moved the CoM's effective ZMP 6.8 cm (RMS) from the MPC's; fitted on the logs, -4.7 to -5.6 mm per
    # m/s^2 of swing-foot acceleration (R^2 0.55-0.86); without it the walk falls at step 11 of 20
    "swing_zmp_gain_s2": -0.005,
}

ROBOT_CONFIGS: dict[str, RobotConfig] = {
    "talos": RobotConfig(
        name="talos",
        urdf_file="talos_data/robots/talos_reduced.urdf",
        box_urdf_file="talos_data/robots/talos_reduced_box.urdf",
        **_TALOS_COMMON,
    ),
    "talos_full": RobotConfig(
        name="talos_full",
        urdf_file="talos_data/robots/talos_full_v2.urdf",
        box_urdf_file="talos_data/robots/talos_full_v2_box.urdf",
        **_TALOS_COMMON,
    ),
    "talos_legs": RobotConfig(
        name="talos_legs",
        urdf_file="talos_data/robots/talos_reduced.urdf",
        box_urdf_file="talos_data/robots/talos_reduced_box.urdf",
        locked_joints=_TALOS_UPPER_BODY,
        **_TALOS_COMMON,
    ),
    "icub": RobotConfig(name="icub", locked_joints=_ICUB_ARMS, **_ICUB_COMMON),
    "icub_full": RobotConfig(name="icub_full", **_ICUB_COMMON),
    "g1": RobotConfig(name="g1", locked_joints=_G1_ARMS, **_G1_COMMON),
    "g1_full": RobotConfig(name="g1_full", **_G1_COMMON),
}
"""Registry of known robots, keyed by :attr:`RobotConfig.name`."""
