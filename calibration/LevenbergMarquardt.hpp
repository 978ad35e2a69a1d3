#pragma once
/// \file LevenbergMarquardt.hpp
/// Internal to rangenav_calibration: the member types that Eigen's (unsupported) MINPACK
/// Levenberg-Marquardt expects of a functor with dynamic sizes. A functor derives from this and
/// adds inputs(), values(), operator()(x, f) and df(x, J).
#include <Eigen/Dense>
#include <unsupported/Eigen/NonLinearOptimization>

namespace rangenav::calibration_detail {

struct DynamicLmFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
};

}  // namespace rangenav::calibration_detail
