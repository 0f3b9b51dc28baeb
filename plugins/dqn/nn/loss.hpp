// Losses on a residual r = prediction - target: the mean squared error and
// the Huber loss (Huber, "Robust estimation of a location parameter", 1964).
#ifndef MRTA_NN_LOSS_HPP
#define MRTA_NN_LOSS_HPP

#include "eigen.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mrta::nn {

enum class LossKind { Mse, Huber };

inline LossKind parse_loss(const std::string& name) {
  if (name == "mse") {
    return LossKind::Mse;
  }
  if (name == "huber") {
    return LossKind::Huber;
  }
  throw std::invalid_argument("loss must be \"mse\" or \"huber\", not \"" + name + "\"");
}

template <class T>
struct Loss {
  LossKind kind = LossKind::Mse;
  T delta = T(1);  // Huber: quadratic for |r| <= delta, linear beyond

  // The loss of one residual: r^2 (MSE), or Huber's
  // r^2 / 2 for |r| <= delta, delta (|r| - delta / 2) beyond.
  [[nodiscard]] T value(T r) const {
    if (kind == LossKind::Mse) {
      return r * r;
    }
    const T a = std::abs(r);
    return a <= delta ? T(0.5) * r * r : delta * (a - T(0.5) * delta);
  }
  // Its derivative with respect to the prediction.
  [[nodiscard]] T derivative(T r) const {
    if (kind == LossKind::Mse) {
      return T(2) * r;
    }
    return r > delta ? delta : (r < -delta ? -delta : r);
  }
};

// Regression on every output: the mean of loss(prediction - target) over all
// entries, and its gradient with respect to the prediction in dout (resized).
template <class T, class Pred, class Target>
T regression_loss(const Loss<T>& loss, const Eigen::MatrixBase<Pred>& prediction,
                  const Eigen::MatrixBase<Target>& target,
                  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& dout) {
  if (prediction.rows() != target.rows() || prediction.cols() != target.cols()) {
    throw std::invalid_argument("regression_loss: prediction and target differ in shape");
  }
  dout.resize(prediction.rows(), prediction.cols());
  const T count = static_cast<T>(prediction.size());
  T total = T(0);
  for (Eigen::Index j = 0; j < prediction.cols(); ++j) {
    for (Eigen::Index i = 0; i < prediction.rows(); ++i) {
      const T r = prediction(i, j) - target(i, j);
      total += loss.value(r);
      dout(i, j) = loss.derivative(r) / count;
    }
  }
  return total / count;
}

}  // namespace mrta::nn

#endif  // MRTA_NN_LOSS_HPP
