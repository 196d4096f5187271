# CGAL stays in src/clearance.cpp: the public headers include none of it, so nothing else
# pays its compile time.
add_library(coni_geometry src/scene.cpp src/clearance.cpp)
target_include_directories(coni_geometry PUBLIC include)
target_link_libraries(coni_geometry PUBLIC coni_common PRIVATE CGAL::CGAL)
