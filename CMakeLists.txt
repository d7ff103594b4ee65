cmake_minimum_required(VERSION 3.0.2)
project(assisted_living)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)

catkin_python_setup()

# Every msg/*.msg and srv/*.srv is generated; adding one needs no edit here.
file(GLOB MSG_FILES CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/msg ${PROJECT_SOURCE_DIR}/msg/*.msg)
add_message_files(FILES ${MSG_FILES})
file(GLOB SRV_FILES CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/srv ${PROJECT_SOURCE_DIR}/srv/*.srv)
if(SRV_FILES)
  add_service_files(FILES ${SRV_FILES})
endif()
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# files only: a test that imports a node leaves nodes/__pycache__/
file(GLOB NODE_SCRIPTS LIST_DIRECTORIES false CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/nodes/*)
catkin_install_python(PROGRAMS ${NODE_SCRIPTS} scripts/assisted-living
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config models msg
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB ROSTEST_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/*.test)
  foreach(T ${ROSTEST_FILES})
    add_rostest(${T})
  endforeach()
endif()
