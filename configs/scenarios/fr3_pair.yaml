# Two Franka Research 3 arms side by side, as franky-sim places them (`add_robot(position=...)`
# takes a translation only): arm 2 0.6 m to arm 1's left (+y), both facing +x. The URDF is
# franky-sim's own fr3.urdf with its meshes, read from the installed package (the `franka`
# extra: pip install -e ".[franka]"); nothing is fetched. `coopik drive --backend franky-sim`
# runs this file against franky-sim, `--backend franky --hosts H1 H2` against two real FR3s
# placed the same way (docs/franka.md).
#   avoidance   obstacle avoidance on every arm link: tracks the relative task (coopik run:
#               within 0.12 mm), links stay apart (closest pair 0.038 m on the capsules), every
#               joint 0.10 rad or more inside its range;
#   min-norm    secondary tasks off: tracks the same task (within 0.09 mm) and drives a link of
#               each arm into the other (closest pair -0.055 m on the capsules), every joint
#               0.21 rad or more inside its range.
# Every moving link stays 0.108 m or more above franky-sim's floor (z = 0) in both cases.
# The start and the target are sample 108, the only one of 150 to pass, of
# configs/scenarios/search_fr3_pair.py --samples 150 --seed 1 (each arm leaning towards the
# other, hand 2 turned to face hand 1).
#
# The floor. franky-sim has a ground plane at z = 0 (the bases' plane); coopik's model has none.
# Over both cases every moving link stays 0.119 m or more above it (arm 1's link1, whose height
# no joint changes), the hands and fingers 0.26 m or more: the search checks it on the capsules
# along the recorded q. The previous start (sample 64 of --seed 0) put arm 2's left finger
# 7 mm into franky-sim's floor at t = 1.07 s: pushed back, the closed loop's error grew to 47 mm
# and its command on joint 6 to 2.63 rad/s, which franky refused (a control fault). A floor as a
# box obstacle would not have helped: obstacles act on the sensor links only, and the hands and
# fingers, the parts that reached the floor, carry none (the task brings them together), and
# min-norm runs without obstacles; so the floor stays out of the file and in the search.
#
# On franky-sim (coopik drive configs/scenarios/fr3_pair.yaml --backend franky-sim --out DIR,
# on a loaded 2-core machine; docs/franka.md): avoidance ends the trajectory with no fault, a
# measured relative error of 1.1-1.3 mm and 3.1-3.7 mrad (franky's jerk-limited following lags
# the command), commands at most 0.58 of the velocity limits and 0.73 of the acceleration
# limits (the lower of the FR3's and franky's, which the drive plans within). min-norm drives
# the links into each other: from
# about 0.8 s, when the meshes meet, franky-sim pushes them apart (it simulates contact, no
# reflexes), the measured error grows past 150 mm by t = 1.1 s, coopik's command reaches
# 2.6-2.8 rad/s on arm 1's joint 5 and franky refuses it: stopped (fault), exit 5.
#
# Limits (Franka's "Robot and interface specifications", FR3 table,
# frankaemika.github.io/docs/control_parameters.html): joint velocities 2.62, 2.62, 2.62, 2.62,
# 5.26, 4.18, 5.26 rad/s (the URDF's, what `joint_velocities` scales); accelerations 10 rad/s^2
# per joint (coopik.robots.acceleration); jerks 5000 rad/s^3 per joint (coopik's constraints have
# no jerk row: franky's ruckig shapes every command within the jerk limit it applies). franky
# applies the Panda's figures to an FR3 too (2.175 rad/s on joints 1-4, 2.61 on 5-7; 15, 7.5,
# 10, 12.5, 15, 20, 20 rad/s^2; 7500, 3750, 5000, 6250, 7500, 10000, 10000 rad/s^3), below the
# FR3's on joints 1-4 (speed) and 2 (acceleration, jerk): avoidance's commands use at most 0.35
# of the velocity limits and 0.60 of the acceleration limits (coopik run; 6.0 rad/s^2 on arm 2's
# joint 6, where franky allows 20; 1.7 on a joint 2, where it allows 7.5), inside both.
description: >
  Two FR3 arms side by side (franky-sim's placement); hand 2 is commanded to face hand 1.
  Minimum norm brings two links together; obstacle avoidance keeps them apart.

robots:
  - urdf: installed:franky_sim/assets/fr3.urdf
    hand: fr3_hand_tcp
    q0: [0.802, -0.095, 0.351, -1.343, -1.376, 2.774, 0.961]
  - urdf: installed:franky_sim/assets/fr3.urdf
    hand: fr3_hand_tcp
    base: {position: [0.0, 0.6, 0.0]}
    q0: [-0.243, 0.457, -0.945, -1.837, -1.257, 2.152, -1.269]

# Every arm link carries a sensor; the hands and fingers none (the task brings them together).
sensors:
  links: [arm1_fr3_link1, arm1_fr3_link2, arm1_fr3_link3, arm1_fr3_link4, arm1_fr3_link5,
          arm1_fr3_link6, arm1_fr3_link7, arm2_fr3_link1, arm2_fr3_link2, arm2_fr3_link3,
          arm2_fr3_link4, arm2_fr3_link5, arm2_fr3_link6, arm2_fr3_link7]

task:
  mode: cooperative
  waypoints:
    - {time: 0.0, current: true}
    # Hands facing: hand 2's origin 0.225 m along hand 1's approach (z) axis (and 0.125 m
    # aside), its z axis turned back towards hand 1 (roll pi), turned by 1.085 rad about it.
    - {time: 3.0, position: [-0.082, 0.094, 0.225], rpy: [3.141592653589793, 0.0, 1.085]}
  gain: {position: 20.0, orientation: 20.0}

secondary:
  obstacles:
    activation_distance: 0.15
    gain: 0.15
    rows: normal
    weight: {weight: 1.0, start: 0.15, full: 0.075}

# The FR3's links are thick: some capsules holding them reach more than 2 cm beyond the meshes,
# past which a scenario measures a link exactly (coal) by default (proximity.geometry: auto),
# and the compiled step declines: about 2 ms a step here against 0.05 ms, too slow a loop for
# franky's 5 ms periods (on franky-sim the tracking error grew from 1 mm to 7 mm). Capsules on
# every link keep the compiled step; they are conservative (never inside the meshes).
proximity:
  geometry: capsule

solver:
  name: closed-form
  damping: 0.05
  # Half a second from rest (the default 0.25 s): the arms start 4 cm apart, inside the
  # avoidance's reach, and with the default the push took arm 1's joint 7 to 1.04 times its
  # acceleration limit at t = 0.09 s; with 0.5 s, 0.60 at most, and every joint stays 0.10 rad
  # inside its range (0.09 rad with the default): the search's conditions hold.
  ramp_in: 0.5
dt: 0.005
duration: 3.5

cases:
  avoidance: {}
  min-norm:
    secondary: {obstacles: {enabled: false}}
