# Writers for other tools' formats (docs/foxglove.md): an MCAP writer of our own and a flight
# mapped onto Foxglove's published schemas. readback/ holds the test-only npm pins (@mcap/core)
# of the test that reads an export back with an independent reader (readback/readback_test.mjs).
coni_add_library(export
  SOURCES src/mcap_writer.cpp src/foxglove.cpp
  PUBLIC_DEPS coni_common coni_geometry
  PRIVATE_DEPS coni_sim coni_mpc)
