name: "x: y"
start: {position: [-2, 0, 1]}
goal: {position: [0, 0, 0.3]}
waypoints: [[-1, 0.5, 1]]
time: {mode: fixed, durations_s: [2, 2]}
limits: {max_speed_mps: 2}
yaw: {mode: face-point, point_N_m: [0, 0, 0]}
