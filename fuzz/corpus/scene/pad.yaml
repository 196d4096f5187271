name: deck
boxes:
  - {name: pad, centre_N_m: [0, 0, -0.05], size_m: [1, 1, 0.1], rotation_N_rad: [0, 0, 0.3]}
body: {size_m: [0.2, 0.2, 0.08]}
margin_m: 0.1
