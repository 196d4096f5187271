# How coni's quantities sit in PX4's MAVLink messages (docs/vehicle.md): PX4's modes and
# commands, and the conversions between coni's frames (N, B, W: FLU, z up) and the wire's
# (FRD, NED), shared by the onboard runtime and the vehicle simulator so that both sides of a
# link convert one way.
coni_add_library(px4
  SOURCES src/modes.cpp src/wire_frames.cpp
  PUBLIC_DEPS coni_mavlink coni_mpc coni_common)
