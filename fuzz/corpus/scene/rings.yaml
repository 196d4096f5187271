# The paper's ring-crossing setup: four rings of 420 mm opening (20 mm tube) fixed to the four
# sides of the vehicle, 1.0 m above the pad, each on a post, matching trajectories/figure8.yaml.
# N's origin is the pad's centre on the vehicle's top; the vehicle is 1.0 x 0.7 x 0.4 m.
name: rings
margin_m: 0.05
rings:
  - {name: front, centre_N_m: [1.3, 0.0, 1.0], normal_N: [1, 0, 0]}
  - {name: back, centre_N_m: [-1.3, 0.0, 1.0], normal_N: [1, 0, 0]}
  - {name: left, centre_N_m: [0.0, 1.0, 1.0], normal_N: [0, 1, 0]}
  - {name: right, centre_N_m: [0.0, -1.0, 1.0], normal_N: [0, 1, 0]}
boxes:
  - {name: vehicle, centre_N_m: [0.0, 0.0, -0.2], size_m: [1.0, 0.7, 0.4]}
  - {name: pad, centre_N_m: [0.0, 0.0, 0.005], size_m: [0.5, 0.5, 0.01]}
  # Posts from the vehicle's base plate (0.4 m below the pad) to each ring's bottom (0.77 m).
  - {name: front post, centre_N_m: [1.3, 0.0, 0.185], size_m: [0.03, 0.03, 1.17]}
  - {name: back post, centre_N_m: [-1.3, 0.0, 0.185], size_m: [0.03, 0.03, 1.17]}
  - {name: left post, centre_N_m: [0.0, 1.0, 0.185], size_m: [0.03, 0.03, 1.17]}
  - {name: right post, centre_N_m: [0.0, -1.0, 0.185], size_m: [0.03, 0.03, 1.17]}
body:
  size_m: [0.2039, 0.1975, 0.08]
