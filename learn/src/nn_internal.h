// Helpers shared by the layer families of nn (private to learn).
#pragma once

#include <string>
#include <stdexcept>

#include "learn/nn.h"

namespace learn::detail {

[[noreturn]] inline void shape_error(const std::string& who, const std::string& what, Eigen::Index got,
                                     Eigen::Index want) {
  throw std::invalid_argument(who + ": " + what + " is " + std::to_string(got) + ", expected " +
                              std::to_string(want));
}
template <class S>
Param<S> make_param(const std::string& name, int rows, int cols) {
  return Param<S>{name, Mat<S>::Zero(rows, cols), Mat<S>::Zero(rows, cols)};
}

}  // namespace learn::detail
