# The link room (docs/link.md): MAVLink links over UDP and serial lines (Linux/POSIX), the
# endpoint that frames and parses on them, and the clocks that map a remote stamp onto the
# local monotonic clock; for `coni onboard` and `coni vehicle-sim`.
coni_add_library(link SOURCES src/url.cpp src/link.cpp src/endpoint.cpp src/clock.cpp PUBLIC_DEPS coni_mavlink coni_common)
