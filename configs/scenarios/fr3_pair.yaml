# Two Franka Research 3 arms side by side, as franky-sim places them (`add_robot(position=...)`
# takes a translation only): arm 2 0.6 m to arm 1's left (+y), both facing +x. The URDF is
# franky-sim's own fr3.urdf with its meshes, read from the installed package (the `franka`
# extra: pip install -e ".[franka]"); nothing is fetched. `coopik drive --backend franky-sim`
# runs this file against franky-sim, `--backend franky --hosts H1 H2` against two real FR3s
# placed the same way (docs/franka.md).
#   avoidance   obstacle avoidance on every arm link: tracks the relative task (coopik run:
#               within 0.2 mm), links stay apart (closest pair 0.110 m), every joint 0.26 rad
#               or more inside its range;
#   min-norm    secondary tasks off: tracks the same task and drives a link of each arm into
#               the other (closest pair -0.045 m on the capsules).
# The start and the target are sample 64 of configs/scenarios/search_fr3_pair.py --samples
# 300 --seed 0 (each arm leaning towards the other, hand 2 turned to face hand 1).
#
# Limits (Franka's "Robot and interface specifications", FR3 table,
# frankaemika.github.io/docs/control_parameters.html): joint velocities 2.62, 2.62, 2.62, 2.62,
# 5.26, 4.18, 5.26 rad/s (the URDF's, what `joint_velocities` scales); accelerations 10 rad/s^2
# per joint (coopik.robots.acceleration); jerks 5000 rad/s^3 per joint (coopik's constraints have
# no jerk row: franky's ruckig shapes every command within the jerk limit it applies). franky
# applies the Panda's figures to an FR3 too (2.175 rad/s on joints 1-4, 2.61 on 5-7; 15, 7.5,
# 10, 12.5, 15, 20, 20 rad/s^2; 7500, 3750, 5000, 6250, 7500, 10000, 10000 rad/s^3), below the
# FR3's on joints 1-4 (speed) and 2 (acceleration, jerk): avoidance's commands use at most 0.29
# of the velocity limits and 0.44 of the acceleration limits (coopik run), inside both.
description: >
  Two FR3 arms side by side (franky-sim's placement); hand 2 is commanded to face hand 1.
  Minimum norm brings two links together; obstacle avoidance keeps them apart.

robots:
  - urdf: installed:franky_sim/assets/fr3.urdf
    hand: fr3_hand_tcp
    q0: [0.747, 0.244, 0.212, -2.573, -1.005, 2.08, 0.33]
  - urdf: installed:franky_sim/assets/fr3.urdf
    hand: fr3_hand_tcp
    base: {position: [0.0, 0.6, 0.0]}
    q0: [-0.282, 0.564, 0.682, -2.141, 0.064, 2.812, 0.609]

# Every arm link carries a sensor; the hands and fingers none (the task brings them together).
sensors:
  links: [arm1_fr3_link1, arm1_fr3_link2, arm1_fr3_link3, arm1_fr3_link4, arm1_fr3_link5,
          arm1_fr3_link6, arm1_fr3_link7, arm2_fr3_link1, arm2_fr3_link2, arm2_fr3_link3,
          arm2_fr3_link4, arm2_fr3_link5, arm2_fr3_link6, arm2_fr3_link7]

task:
  mode: cooperative
  waypoints:
    - {time: 0.0, current: true}
    # Hands facing: hand 2's origin 0.164 m along hand 1's approach (z) axis (and 0.11 m
    # aside), its z axis turned back towards hand 1 (roll pi), turned by 2.037 rad about it.
    - {time: 3.0, position: [-0.059, 0.093, 0.164], rpy: [3.141592653589793, 0.0, 2.037]}
  gain: {position: 20.0, orientation: 20.0}

secondary:
  obstacles:
    activation_distance: 0.15
    gain: 0.15
    rows: normal
    weight: {weight: 1.0, start: 0.15, full: 0.075}

solver:
  name: closed-form
  damping: 0.05
dt: 0.005
duration: 3.5

cases:
  avoidance: {}
  min-norm:
    secondary: {obstacles: {enabled: false}}
