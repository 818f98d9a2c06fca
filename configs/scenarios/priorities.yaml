# priorities.yaml: strict priority levels (`coopik.solvers.hierarchy`): the order of the levels decides.
#
# Story. The motion of hold_orientation.yaml: the iiwa's tool (hand 2) slides 10 cm along the
# Panda's hand (hand 1) and tilts by 0.4 rad relative to it; that relative task is level 0.
# Two secondary tasks now want both hands to keep their world orientations (3 rows each). The
# relative tilt makes them conflict: one hand, or both, must turn by 0.4 rad in the world.
# With one weighted level (eq. 15, e.g. `run_case(case, solver="closed-form")`, which ignores
# `priority`) the tilt is shared: each hand turns by 0.200 rad. With `priority:` each task is a
# strict level below the primary one, and a lower level never disturbs a higher one:
#   tray-first: [hand1_orientation, hand2_orientation]: the Panda's hand stays level and the
#               iiwa's tool takes the whole tilt (recursive null-space projection);
#   tool-first: [hand2_orientation, hand1_orientation]: the tool keeps its world orientation
#               and the Panda's hand takes the tilt (the cascade of QPs, daqp).
# Measured with `run_case(case)` (dt 0.01, 3 s), drift = the largest |log3(R(t) R(0)^T)|:
#   tray-first: hand-1 drift 6.8e-6 rad, hand-2 drift 0.400 rad;
#   tool-first: hand-1 drift 0.400 rad, hand-2 drift 6.2e-6 rad;
# the relative errors stay below 5e-5 m / 2e-4 rad in both, every step is solved, and each
# case takes well under 1 s of wall time.

description: >-
  Cooperative tilt with both hands asked to hold their world orientation as strict priority
  levels; the case's priority order decides which hand stays level.

robots:
  # Panda at the world origin. q0 is the usual "ready" pose with the elbow bent a little more:
  # the hand (panda_hand_tcp) is at (0.46, 0, 0.40) pointing straight down, so "level" means
  # the gripper axis stays vertical. All joints are at least 0.87 rad from their limits.
  - urdf: panda
    q0: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
  # iiwa 14 facing the Panda. Why 1.45 m: the iiwa is the bigger arm (0.42 + 0.40 m links). Its
  # wrist (0.23 m behind the tool tip) must stay at least about 0.41 m from its shoulder, which
  # is what its elbow can fold to (|q4| <= 120 deg). At 1.45 m, q0 puts the tool (iiwa_tool)
  # at (0.63, 0, 0.425), pointing at the Panda's hand (10 deg above horizontal), with the
  # elbow 0.59 rad from its limit (q4 = -1.5). The same tool pose needs q4 = -1.98 (0.11 rad
  # from the limit) with the base at 1.3 m, and is out of reach at 1.2 m (found by IK).
  - urdf: iiwa14
    base:
      position: [1.45, 0.0, 0.0]
      rpy: [0.0, 0.0, 3.141592653589793]
    q0: [0.0, 0.8, 0.0, -1.5, 0.0, -0.9, 0.0]

# Sensors on the arm links only (the hands and tool do the work and come closest by design).
# No obstacle task runs here. The pairs are still watched, so the metrics report the arm-arm
# distance, which must stay positive. At q0 the closest pair is 0.20 m apart.
sensors:
  links: [panda_link1, panda_link2, panda_link3, panda_link4, panda_link5, panda_link6, panda_link7,
          iiwa_link_1, iiwa_link_2, iiwa_link_3, iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7]

sensors:
  links: [panda_link1, panda_link2, panda_link3, panda_link4, panda_link5, panda_link6, panda_link7,
          iiwa_link_1, iiwa_link_2, iiwa_link_3, iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7]

task:
  mode: cooperative
  # Hand 2's pose in hand 1's frame. Hand 1's axes at q0: x = world +x (towards the iiwa),
  # y = world -y, z = world down. At q0 the tool sits 16.4 cm along hand 1's x and 2.2 cm above
  # it. Relative to hand 1 it is turned by -1.742 rad about hand 1's y (a pure y rotation).
  # The goal slides it 10 cm along hand 1's y and turns it by another +0.4 rad about y
  # (-1.742 + 0.4 = -1.342). Rest-to-rest in 2.5 s, then 0.5 s of holding, to check that it
  # settles.
  waypoints:
    - {time: 0.0, current: true}
    - {time: 2.5, position: [0.1642, 0.1001, -0.0217], rpy: [0.0, -1.3416, 0.0]}
  # 10/s: the feedback on the relative pose error corrects the Euler drift of q += qdot dt. The
  # error stays below 1e-4 m and 3e-4 rad (the tolerance is 1e-3). A larger gain buys little
  # at dt = 0.01 (the loop's stability limit is K dt < 2).
  gain: {position: 10.0, orientation: 10.0}

secondary:
  # Both hands' world orientations, held at their q0 values (target None), gain 10/s.
  hand_pose:
    - {hand: 1, orientation: true, position: false, gain: {orientation: 10.0}}
    - {hand: 2, orientation: true, position: false, gain: {orientation: 10.0}}

solver:
  # With `priority`, `hierarchy` says how the levels are solved; `name` is unused. The damping
  # (of every level but the primary) is the one of hold_orientation.yaml: it leaves the levels
  # all but exact, and it makes the flat problem every step records (what `coopik bench`
  # replays to the flat solvers) have one minimiser, so those solvers agree on it.
  hierarchy: null-space
  damping: 0.01

dt: 0.01
duration: 3.0

cases:
  tray-first:
    priority: [hand1_orientation, hand2_orientation]
  tool-first:
    priority: [hand2_orientation, hand1_orientation]
    solver: {hierarchy: qp-cascade, options: {backend: daqp}}
