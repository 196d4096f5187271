solver: sqp
sqp_max_iterations: 5
weights: {position: [10, 10, 20]}
