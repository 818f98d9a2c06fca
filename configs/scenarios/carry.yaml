# carry.yaml: both hands carry a box along a path; the physics check (`coopik run ... --sim`)
# measures how hard the hands squeeze or pull it.
#
# Story. The Panda and the iiwa 14 face each other 1.0 m apart. Each hand points down and
# grips one end of the top face of a 1 kg box (0.36 x 0.08 x 0.06 m), 0.30 m apart. In 3 s the
# box is lifted 0.15 m, moved 0.20 m sideways and turned 0.3 rad about the vertical, then held
# for 0.5 s. Two ways to command that motion:
#   cooperative  the primary task holds the hands' relative pose (hand 2 in hand 1's frame, as
#                at the start) and the secondary task `absolute` moves the frame halfway
#                between the hands (the object's, `coopik.AbsoluteTask`) along the path;
#   independent  each hand follows its own world path (`mode: independent`), planned
#                separately: the object's end pose carried to each hand's grasp and written
#                out to 1 mm and 1 mrad, the precision a separate planner hands over. The two
#                end poses then disagree with the grip by 0.7 mm and 1.6 mrad, and nothing in
#                the run knows the hands hold one object.
# Both track their tasks in coopik's kinematic run; only the simulation, where the box is
# welded to both hands, shows what the disagreement costs: the numbers are in the README
# ("Physics check"), from `coopik run configs/scenarios/carry.yaml --sim --out out/carry`.
#
# How the start was found: damped least squares on both hands' poses from the Panda's
# "ready" pose (hand 1 at (0.35, 0, 0.45) pointing down, hand 2 0.30 m further along x with
# the same orientation), rounded to 1e-4 rad. The grasps are the object in each hand's frame at
# that start (hand 2's computed from the rounded q0, so the two agree to 1e-6 m).
description: >-
  Carry a 1 kg box with both hands: relative pose held plus the object's path (cooperative)
  against each hand on its own separately planned world path (independent).

robots:
  - urdf: panda
    q0: [-0.165, -0.6698, 0.1234, -2.3748, 0.0771, 1.7081, 0.7057]
  - urdf: iiwa14
    base: {position: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}
    q0: [0.0, -0.0872, 0.0, -1.9169, 0.0, 1.3125, 0.0]

# The box, for the physics check: each grasp is the box's pose in that hand's frame (its centre
# 0.15 m along the hand's x axis and 0.03 m below the hand, along the hand's approach axis z).
object:
  size: [0.36, 0.08, 0.06]
  mass: 1.0
  grasp1: {position: [0.15, 0.0, 0.03], rpy: [3.141592653589793, 0.0, 0.0]}
  grasp2: {position: [-0.149987, -0.000476, 0.029959], rpy: [3.14149, -0.000822, -0.001037]}

solver:
  name: closed-form
  damping: 0.01

dt: 0.005
duration: 3.5

cases:
  cooperative:
    task:
      mode: cooperative
      waypoints:
        - {time: 0.0, current: true}  # hold the relative pose the grip fixes
      gain: {position: 20.0, orientation: 20.0}
    secondary:
      absolute:
        waypoints:
          - {time: 0.0, current: true}
          - {time: 3.0, position: [0.5, 0.2, 0.6], rpy: [3.141592653589793, 0.0, 0.3]}
        gain: {position: 20.0, orientation: 20.0}
  independent:
    task:
      mode: independent
      hand1:
        waypoints:
          - {time: 0.0, current: true}
          - {time: 3.0, position: [0.357, 0.156, 0.6], rpy: [3.142, 0.0, 0.301]}
        gain: {position: 20.0, orientation: 20.0}
      hand2:
        waypoints:
          - {time: 0.0, current: true}
          - {time: 3.0, position: [0.643, 0.244, 0.6], rpy: [-3.142, 0.0, 0.299]}
        gain: {position: 20.0, orientation: 20.0}
