# The MAVLink 2 codec and stream parser (docs/mavlink.md): no dependencies, for the onboard
# link and the vehicle simulator. crosscheck/ holds the test-only npm packages (node-mavlink)
# of the cross-check against an independent implementation (mavlink/crosscheck/crosscheck.mjs).
coni_add_library(mavlink SOURCES src/codec.cpp src/parser.cpp)
