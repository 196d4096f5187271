solver: rti  # rti (one SQP iteration per step), sqp (iterated to convergence) or ipopt
horizon_s: 2  # prediction horizon
step_s: 0.1  # shooting interval
substeps: 1  # RK4 steps per shooting interval
weights:   # cost weights (the paper's authors' values by default)
  position: [500, 500, 500]  # on p - p_ref, per axis
  velocity: [10, 10, 10]  # on v - v_ref, per axis
  attitude: [50, 50, 50]  # on the attitude error 2 vec(q_ref^-1 q), per axis
  thrust: 1  # on T - T_ref
  rate_xy: 10  # on wx and wy
  rate_z: 10  # on wz
  terminal_scale: 1  # terminal weight = this * state weight
feedforward: false  # input reference from the reference's flatness T, w (else hover)
qp_max_iterations: 100  # active-set iterations per QP
sqp_max_iterations: 50  # solver sqp: iterations per step
sqp_tolerance: 1e-09  # solver sqp: stop when a step moves no variable more than this
