# Where can arm 2's base go for the paper task? The iiwa's base over a 5 x 5 grid in x and y
# around its place in configs/scenarios/paper.yaml (0.797 m in front of the Panda, facing it),
# same start joints, same relative trajectory, case obstacle+limits (obstacle and joint-limit
# avoidance on). The summary marks the cells where the run completes with no collision and no
# joint limit violated (the table's `success` column). Outcome: 18 of the 25 placements
# succeed; the other 7 collide (y = 0.2 m at every x, y = 0.1 m with x up to 0.725 m).
#
#   coopik sweep configs/sweeps/base_placement.yaml --out out/base_placement
#   coopik sweep configs/sweeps/base_placement.yaml --out out/bp --limit 4   # a quick look
description: "paper task, obstacle+limits: arm 2's base over x and y"
scenario: ../scenarios/paper.yaml
case: obstacle+limits
parameters:
  - path: robots[1].base.position[0]
    name: base_x
    linspace: {start: 0.65, stop: 0.95, num: 5}
  - path: robots[1].base.position[1]
    name: base_y
    linspace: {start: -0.2, stop: 0.2, num: 5}
metrics:
  - completed
  - collided
  - joint_limits_violated
  - min_obstacle_distance
  - min_joint_limit_margin
  - max_position_error
summary: {metric: success}
