# Two UR5 arms from example-robot-data (pip install -e ".[robots]"), robots coopik does not
# ship, with the URDF's own mesh collision geometry (fitted capsules, coopik.shapes). The
# URDF and its meshes are read from the installed package; nothing is fetched.
#   min-norm    secondary tasks off: tracks the relative task and drives a link of each arm
#               into the other (coopik run: closest pair -0.093 m, capsules);
#   avoidance   obstacle avoidance on every link, the wrists included: tracks the same task
#               (within 1.8 mm and 4.9 mrad), links stay apart (coopik run: 0.069 m;
#               coopik run --sim: MuJoCo sees no contact either).
# tests/test_any_robot.py checks both outcomes with coal on the UR5's own collision meshes.
# The start and the target are sample 34 of configs/scenarios/search_ur5_pair.py
# --samples 150 --seed 1 (arm 1 leaning over arm 2, hands facing at the end).
description: >
  Two UR5s facing each other; hand 2 is commanded to face hand 1. Minimum norm brings two
  links into contact; obstacle avoidance keeps them apart.

robots:
  - urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
    hand: tool0
    q0: [0.264, -1.025, 1.483, -1.245, -1.096, -1.623]
  - urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
    hand: tool0
    base: {position: [0.9, 0.0, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}
    q0: [0.49, -1.494, 0.637, -0.444, -0.799, 0.543]

# The hands meet on purpose: in min-norm the wrists and tools carry no sensor.
sensors:
  links: [arm1_base_link, arm1_shoulder_link, arm1_upper_arm_link, arm1_forearm_link,
          arm2_base_link, arm2_shoulder_link, arm2_upper_arm_link, arm2_forearm_link]

task:
  mode: cooperative
  waypoints:
    - {time: 0.0, current: true}
    - {time: 3.0, position: [-0.029, -0.057, 0.126], rpy: [3.141592653589793, 0.0, -2.696]}
  gain: {position: 20.0, orientation: 20.0}

secondary:
  obstacles:
    activation_distance: 0.15
    gain: 0.15
    rows: normal
    weight: {weight: 1.0, start: 0.15, full: 0.075}

# The UR5's links are 9 to 12 cm thick: capsules holding them reach 19 to 45 mm beyond their
# meshes (coopik inspect), above the 2 cm past which a scenario measures a link exactly (coal)
# by default (proximity.geometry: auto). This example keeps capsules on every link
# (geometry: capsule), so that the compiled step runs it: avoidance starts 15 cm out, far
# beyond the slack.
proximity:
  geometry: capsule

solver:
  name: closed-form
  damping: 0.05
dt: 0.005
duration: 3.5

cases:
  min-norm:
    secondary: {obstacles: {enabled: false}}
  # Every link watched: with min-norm's sensors (no wrist), avoidance kept those links apart
  # while arm 2's wrist 3 ran into arm 1's forearm (capsules -0.011 m at 2.08 s; MuJoCo saw it
  # from 1.955 s). The wrists are pushed away from the other arm's links; the two wrist-3
  # links, brought together on purpose, stay 0.087 m apart at their closest.
  avoidance:
    sensors:
      links: [arm1_base_link, arm1_shoulder_link, arm1_upper_arm_link, arm1_forearm_link,
              arm1_wrist_1_link, arm1_wrist_2_link, arm1_wrist_3_link, arm1_ee_link,
              arm2_base_link, arm2_shoulder_link, arm2_upper_arm_link, arm2_forearm_link,
              arm2_wrist_1_link, arm2_wrist_2_link, arm2_wrist_3_link, arm2_ee_link]
