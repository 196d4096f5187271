# Writers for other tools' formats (docs/foxglove.md): an MCAP writer of our own.
coni_add_library(export
  SOURCES src/mcap_writer.cpp
  PUBLIC_DEPS coni_common)
