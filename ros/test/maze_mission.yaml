# The mission of map_plan.test: the maze of the mission set 'maze' (docs/navigation.md),
# whose map (data/maps/maze.yaml) the launch gives apf_node as ~map. A map and no
# planner: key: the global planner runs.
version: 1
name: maze
start: {x_m: 0, y_m: 0, psi_rad: 1.5707963267948966}
goal: {x_m: 6, y_m: 0}
obstacles: []
goal_tolerance_m: 0.1
timeout_s: 300
sample_time_s: 0.1
