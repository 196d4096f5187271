# CGAL stays in src/clearance.cpp: the public headers include none of it, so nothing else
# pays its compile time.
coni_add_library(geometry SOURCES src/scene.cpp src/clearance.cpp src/failures.cpp src/contact.cpp PUBLIC_DEPS coni_common PRIVATE_DEPS CGAL::CGAL)
