# The paper's experiment (Lewis & Maciejewski, section V, Figures 2-4) on the shipped robots.
#
# Two seven-joint arms start in an awkward configuration, one over the other, and hand 2 is
# commanded along a relative trajectory (in hand 1's frame) that ends with the two hands facing
# each other. Three cases, as in the paper:
#   min-norm         secondary tasks off: tracks the trajectory and the arms collide;
#   obstacle         obstacle avoidance on: no collision, but a joint passes its limit
#                    (here iiwa joint 4, by 0.56 rad; the paper's Cybotech broke its sixth);
#   obstacle+limits  both on: no collision and no limit violated.
# A fourth case, beyond the paper, makes the limits hard QP inequalities:
#   qp-hard          joint position, velocity and acceleration limits and collision velocity
#                    dampers on every link, hands included, with the obstacle wish kept,
#                    solved by daqp-direct: no collision and no limit violated either.
# All four track the relative trajectory within 1 mm and 1 mrad.
#
# The start, the trajectory and the gains were found by configs/scenarios/search_paper.py
# (sample 2214 of `--samples 4000 --seed 12`), then rounded: it samples starts where the arms
# lean towards each other with a Panda link right above an iiwa link, hands-facing targets and
# gains, runs the three cases and keeps the candidates that show all three outcomes.
description: >
  Paper experiment: Panda and iiwa 14, one arm over the other, relative trajectory ending with
  the hands facing each other; min-norm collides, obstacle avoidance breaks a joint limit,
  obstacle plus joint-limit avoidance does neither.

robots:
  # Arm 1: the Panda at the world origin, leaning forward at the shoulder (joint 2 at 0.68 rad)
  # with its forearm stretched out over the iiwa: "one arm over the other", the closest pair at
  # the start is a Panda link above an iiwa link.
  - urdf: panda
    q0: [0.067, 0.682, 0.266, -0.946, 1.157, 1.535, 1.717]
  # Arm 2: the iiwa 14 0.80 m in front of the Panda, turned to face it. At that distance the two
  # workspaces overlap widely, so the hands meet between the bases and the links get in each
  # other's way. It leans forward further (joint 2 at 0.92 rad), under the Panda's forearm.
  - urdf: iiwa14
    base: {position: [0.797, 0.0, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}
    q0: [0.575, 0.918, 0.885, -1.32, -1.992, -1.072, -0.415]

# Proximity sensors on every arm link (the paper's "links that contain proximity sensors").
# The hands and the iiwa's tool carry none: the task brings them together on purpose.
sensors:
  links: [panda_link1, panda_link2, panda_link3, panda_link4, panda_link5, panda_link6,
          panda_link7, iiwa_link_1, iiwa_link_2, iiwa_link_3, iiwa_link_4, iiwa_link_5,
          iiwa_link_6, iiwa_link_7]

task:
  mode: cooperative
  waypoints:
    - {time: 0.0, current: true}
    # Hands facing: hand 2's origin 0.19 m along hand 1's approach (z) axis, its z axis turned
    # back towards hand 1 (roll pi) and turned by -1.04 rad about the approach axis.
    - {time: 3.9, position: [0.0, 0.0, 0.194], rpy: [3.141592653589793, 0.0, -1.041]}
  # Feedback on the relative pose error (1/s): with dt 0.005 a gain of 20 corrects 10% of the
  # integration error every step, which keeps the tracking error well under 1 mm / 1 mrad.
  gain: {position: 20.0, orientation: 20.0}

secondary:
  obstacles:
    # Pairs closer than 0.167 m get a row; the push alpha(d) = 0.162 (0.167/d - 1) m/s.
    activation_distance: 0.1665
    gain: 0.1622
    # One row per pair along the normal (the tangential motion stays free for the primary
    # task); the paper's three rows per point fight the relative motion near contact.
    rows: normal
    # Dynamic priority: a row's weight rises from 0 at the activation distance to 1 at half of
    # it, so rows enter the problem continuously and the joint rates stay smooth.
    weight: {weight: 1.0, start: 0.1665, full: 0.0833}
  joint_limits:
    # Joints within 0.43 rad of a limit get eq. 11's row, target 0.29 sgn(mid - q) / d_L.
    margin: 0.4256
    gain: 0.2907
    weight: {weight: 1.0, start: 0.4256, full: 0.1419}

solver:
  name: closed-form
  # Damped least squares in the null space: bounds the joint rates near the algorithmic
  # singularities of eq. 15 (where a secondary row turns parallel to the primary task) without
  # touching the primary task, which stays an exact equality.
  damping: 0.0628
dt: 0.005
duration: 5.5

cases:
  min-norm:
    secondary: {obstacles: {enabled: false}, joint_limits: {enabled: false}}
  obstacle:
    secondary: {joint_limits: {enabled: false}}
  obstacle+limits: {}
  # The joint-limit wish off, hard inequalities on instead: the QP keeps every limit exactly.
  # Every link that can touch is watched, the hands included: the dampers guarantee the
  # distance, the obstacle wish (the QP's secondary objective) steers the arms apart so that
  # the dampers need not stop an approach the task cannot go round. Dampers alone, without the
  # wish, stop the case as infeasible at 1.515 s: they only brake, and the Panda's hand and
  # link 7 close in on iiwa links 3 and 2 until the relative task, the dampers and the joint
  # bounds admit no rate (a relaxed primary task there misses the trajectory by 0.21 m).
  # Outcome (on the full 5.5 s): closest pair 0.066 m (the Panda's hand and iiwa link 3),
  # joint margin 0.050 rad (held at the margin), tracking within 1.0e-4 m / 1.4e-4 rad, every
  # step solved; an obstacle row is active on 450 of the 1100 steps, a damper on 10, a joint
  # position bound on 429, an acceleration bound on 36; the largest command change is 1.00 of
  # a joint acceleration limit. MuJoCo (coopik run --sim) sees no contact.
  qp-hard:
    # The paper's sensors and the two hands (the hand pair itself stays far apart: 0.12 m
    # at its closest here, the task holding the hands 0.19 m apart).
    sensors:
      links: [panda_link1, panda_link2, panda_link3, panda_link4, panda_link5, panda_link6,
              panda_link7, panda_hand, iiwa_link_1, iiwa_link_2, iiwa_link_3, iiwa_link_4,
              iiwa_link_5, iiwa_link_6, iiwa_link_7, iiwa_tool]
    # The obstacle wish acts closer than the paper cases' (from 0.10 m, full at 0.05 m), inside
    # the dampers' influence distance, so the dampers still brake first.
    secondary:
      joint_limits: {enabled: false}
      obstacles: {activation_distance: 0.1, weight: {weight: 1.0, start: 0.1, full: 0.05}}
    constraints:
      # q + qdot dt stays 0.05 rad inside each limit; a joint covers at most half of its
      # remaining distance to the margin per step (gain 0.5), so it slows down smoothly, and
      # approaches no faster than it can stop there at a quarter of its acceleration limit
      # (braking 0.25), which keeps these bounds compatible with the acceleration limits.
      joint_positions: {enabled: true, margin: 0.05, gain: 0.5, braking: 0.25}
      # |qdot| within the URDF velocity limits (the fastest joint here reaches 0.98 rad/s).
      joint_velocities: {enabled: true}
      # |qdot - qdot_prev| <= a_max dt, a_max the makers' published joint accelerations
      # (coopik.robots.acceleration): every command is one the robots' controllers accept.
      joint_accelerations: {enabled: true}
      # Pairs closer than 0.15 m (about the obstacle task's activation distance) may approach
      # at most at 0.5 (d - 0.02) / 0.13 m/s: free at 0.15 m, stopped at 0.02 m. The safety
      # distance of 2 cm keeps the Euler step's overshoot (under 1 mm at dt 0.005) clear of
      # contact; a larger influence distance only slows the approach earlier.
      collision_dampers: {enabled: true, influence_distance: 0.15, safety_distance: 0.02, xi: 0.5}
    # The fastest QP here (daqp through its own API, warm-started); the closed forms refuse
    # problems with inequalities.
    solver: {name: daqp-direct}
