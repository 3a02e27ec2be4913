# Finds every system library d2f builds against (Debian 12 packages, installed by
# scripts/bootstrap.sh). A missing one stops the configure step with the package that provides it.

macro(d2f_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR
      "d2f: ${what} was not found. Install the Debian package '${package}' "
      "(run scripts/bootstrap.sh, or `make` which calls it).")
  endif()
endmacro()

find_package(Eigen3 3.3 QUIET NO_MODULE)
d2f_require(Eigen3_FOUND "Eigen 3" libeigen3-dev)

find_package(orocos_kdl QUIET)
d2f_require(orocos_kdl_FOUND "Orocos KDL" liborocos-kdl-dev)
find_library(D2F_OROCOS_KDL_LIBRARY NAMES orocos-kdl)
d2f_require(D2F_OROCOS_KDL_LIBRARY "Orocos KDL library" liborocos-kdl-dev)

# Debian's kdl_parser ships a catkin config that drags in rosconsole; link the library directly.
find_path(D2F_KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp)
find_library(D2F_KDL_PARSER_LIBRARY NAMES kdl_parser)
d2f_require(D2F_KDL_PARSER_LIBRARY "kdl_parser" libkdl-parser-dev)
d2f_require(D2F_KDL_PARSER_INCLUDE_DIR "kdl_parser headers" libkdl-parser-dev)

find_package(urdfdom QUIET)
d2f_require(urdfdom_FOUND "urdfdom" liburdfdom-dev)
find_package(urdfdom_headers QUIET)
d2f_require(urdfdom_headers_FOUND "urdfdom headers" liburdfdom-headers-dev)

find_package(TinyXML2 QUIET)
find_library(D2F_TINYXML2_LIBRARY NAMES tinyxml2)
d2f_require(D2F_TINYXML2_LIBRARY "tinyxml2" libtinyxml2-dev)

# Found now so a missing package fails at configure time; linked by the areas that use them.
find_package(NLopt QUIET CONFIG)
d2f_require(NLopt_FOUND "NLopt" libnlopt-cxx-dev)

find_package(Bullet QUIET)
d2f_require(BULLET_FOUND "Bullet physics" "libbullet-dev libbullet-extras-dev")

find_package(yaml-cpp QUIET)
d2f_require(yaml-cpp_FOUND "yaml-cpp (scene files)" libyaml-cpp-dev)

find_package(PCL 1.10 QUIET COMPONENTS common kdtree search features filters sample_consensus segmentation)
d2f_require(PCL_FOUND "PCL (common, kdtree, search, features, filters, sample_consensus, segmentation)" libpcl-dev)

if(D2F_BUILD_TESTS)
  find_package(GTest QUIET)
  d2f_require(GTest_FOUND "GoogleTest" libgtest-dev)
endif()

# kin: URDF → KDL. One imported target hides the pieces.
add_library(d2f_kdl INTERFACE)
target_include_directories(d2f_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS} ${D2F_KDL_PARSER_INCLUDE_DIR}
  ${urdfdom_INCLUDE_DIRS} ${urdfdom_headers_INCLUDE_DIRS})
target_link_libraries(d2f_kdl INTERFACE ${D2F_KDL_PARSER_LIBRARY} ${D2F_OROCOS_KDL_LIBRARY}
  ${urdfdom_LIBRARIES} ${D2F_TINYXML2_LIBRARY} Eigen3::Eigen)
