# The URDF loader (src/urdf_loader.cpp) parses robot descriptions with urdfdom.
find_package(urdfdom REQUIRED)
target_link_libraries(hdc_core PRIVATE urdfdom::urdfdom_model)
