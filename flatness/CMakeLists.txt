coni_add_library(flatness SOURCES src/flatness.cpp PUBLIC_DEPS coni_common)
