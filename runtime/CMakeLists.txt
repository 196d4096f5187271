# What runs on the companion computer (docs/onboard-runtime.md): `coni onboard`'s mission, its
# input mapping and time layer, and the real-time loop that flies OnboardController over
# MAVLink. coni_sim only for the flight-log writer.
coni_add_library(runtime
  SOURCES src/runtime_config.cpp src/mission.cpp src/input_mapping.cpp src/guidance_windows.cpp src/runtime.cpp
  PUBLIC_DEPS coni_onboard coni_px4 coni_link coni_sim coni_mavlink coni_common)
