// The third-party and standard headers that nearly every unit of the project includes, compiled
// once per build (CMake's precompiled header, IDENTIFY_PCH) instead of parsed again by each unit:
// Eigen/Core, nlohmann/json and fmt alone take about 3.5 s a unit. Only headers that change
// nothing by being included belong here: no Eigen decompositions, Ceres or NLopt (their units
// include them), none of the project's own headers (a change there would rebuild everything).
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>
