// A small multilayer perceptron in Eigen: dense layers, ReLU on the hidden
// layers, a linear output layer. Sizes are parameters (the published DQN
// network is 9-32-32-3).
//
// Layout: all parameters live in one contiguous vector, layer after layer;
// layer l (0-based, from sizes[l] inputs to sizes[l+1] outputs) stores its
// weight matrix W_l (sizes[l+1] x sizes[l]) column-major, then its bias b_l
// (sizes[l+1]). Gradients use the same layout, so the optimiser, the target
// network copy and the model file all work on one flat vector.
//
// Every buffer is allocated in the constructor: forward() (one state) and
// forward_batch() / backward() (up to max_batch states) never allocate.
#ifndef MRTA_NN_MLP_HPP
#define MRTA_NN_MLP_HPP

#include "eigen.hpp"

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels.hpp"
#include "random.hpp"

namespace mrta::nn {

template <class T>
class BasicMlp {
 public:
  using Scalar = T;
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  using MatrixMap = Eigen::Map<Matrix>;
  using ConstMatrixMap = Eigen::Map<const Matrix>;
  using VectorMap = Eigen::Map<Vector>;
  using ConstVectorMap = Eigen::Map<const Vector>;

  // sizes = {inputs, hidden..., outputs}, at least two entries, all >= 1.
  explicit BasicMlp(std::vector<int> sizes, int max_batch = 1)
      : sizes_(std::move(sizes)), max_batch_(max_batch) {
    if (sizes_.size() < 2) {
      throw std::invalid_argument("mlp: needs at least an input and an output size");
    }
    if (max_batch_ < 1) {
      throw std::invalid_argument("mlp: max_batch must be >= 1");
    }
    Eigen::Index offset = 0;
    for (std::size_t l = 0; l < sizes_.size(); ++l) {
      if (sizes_[l] < 1) {
        throw std::invalid_argument("mlp: layer sizes must be >= 1");
      }
      if (l + 1 < sizes_.size()) {
        offsets_.push_back(offset);
        offset += static_cast<Eigen::Index>(sizes_[l + 1]) * (sizes_[l] + 1);
      }
    }
    params_ = Vector::Zero(offset);
    for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
      transposed_.push_back(Matrix::Zero(sizes_[l], sizes_[l + 1]));
      grad_t_.push_back(Matrix::Zero(sizes_[l], sizes_[l + 1]));
    }
    for (const int n : sizes_) {
      single_.push_back(Vector::Zero(n));
      acts_.push_back(Matrix::Zero(n, max_batch_));
      deltas_.push_back(Matrix::Zero(n, max_batch_));
    }
  }

  [[nodiscard]] const std::vector<int>& sizes() const { return sizes_; }
  [[nodiscard]] int inputs() const { return sizes_.front(); }
  [[nodiscard]] int outputs() const { return sizes_.back(); }
  // Number of weight layers (sizes().size() - 1).
  [[nodiscard]] int layers() const { return static_cast<int>(sizes_.size()) - 1; }
  [[nodiscard]] int max_batch() const { return max_batch_; }
  [[nodiscard]] Eigen::Index parameter_count() const { return params_.size(); }

  [[nodiscard]] Vector& parameters() { return params_; }
  [[nodiscard]] const Vector& parameters() const { return params_; }

  // Views of layer l in a flat vector of this network's layout (parameters
  // or gradients).
  [[nodiscard]] MatrixMap weights_in(Vector& flat, int l) const {
    return MatrixMap(flat.data() + offsets_[index(l)], sizes_[index(l) + 1], sizes_[index(l)]);
  }
  [[nodiscard]] ConstMatrixMap weights_in(const Vector& flat, int l) const {
    return ConstMatrixMap(flat.data() + offsets_[index(l)], sizes_[index(l) + 1], sizes_[index(l)]);
  }
  [[nodiscard]] VectorMap bias_in(Vector& flat, int l) const {
    return VectorMap(flat.data() + bias_offset(l), sizes_[index(l) + 1]);
  }
  [[nodiscard]] ConstVectorMap bias_in(const Vector& flat, int l) const {
    return ConstVectorMap(flat.data() + bias_offset(l), sizes_[index(l) + 1]);
  }
  [[nodiscard]] MatrixMap weights(int l) { return weights_in(params_, l); }
  [[nodiscard]] ConstMatrixMap weights(int l) const { return weights_in(params_, l); }
  [[nodiscard]] VectorMap bias(int l) { return bias_in(params_, l); }
  [[nodiscard]] ConstVectorMap bias(int l) const { return bias_in(params_, l); }

  // Glorot-uniform weights, zero biases (Glorot & Bengio, "Understanding the
  // difficulty of training deep feedforward neural networks", AISTATS 2010):
  // W ~ U(-a, a) with a = sqrt(6 / (fan_in + fan_out)). Weights are drawn in
  // the flat layout's order, so a seed gives the same network everywhere.
  template <RandomSource R>
  void init_glorot(R& rng) {
    for (int l = 0; l < layers(); ++l) {
      const double limit = std::sqrt(6.0 / (sizes_[index(l)] + sizes_[index(l) + 1]));
      MatrixMap w = weights(l);
      for (Eigen::Index i = 0; i < w.size(); ++i) {
        w.data()[i] = static_cast<T>((2.0 * uniform_unit(rng) - 1.0) * limit);
      }
      bias(l).setZero();
    }
  }

  // One state: in[inputs()] -> out[outputs()]. No heap allocation.
  void forward(const T* in, T* out) {
    const T* previous = in;
    for (int l = 0; l < layers(); ++l) {
      const bool last = l + 1 == layers();
      T* next = last ? out : single_[index(l) + 1].data();
      const Eigen::Index rows = sizes_[index(l) + 1];
      kernel::gemm_nn<T>(rows, 1, sizes_[index(l)], weights(l).data(), rows, previous, 1,
                         sizes_[index(l)], next, rows, bias(l).data(), !last);
      previous = next;
    }
  }

  // A batch: the columns of x (inputs() x n, 1 <= n <= max_batch()). Keeps
  // the activations for backward(). Returns the outputs (outputs() x n), a
  // view valid until the next forward_batch.
  typename Matrix::ColsBlockXpr forward_batch(const Eigen::Ref<const Matrix>& x) {
    const Eigen::Index n = x.cols();
    if (n < 1 || n > max_batch_ || x.rows() != inputs()) {
      throw std::invalid_argument("mlp: batch of the wrong shape");
    }
    acts_[0].leftCols(n) = x;
    forward_inputs(static_cast<int>(n));
    return acts_.back().leftCols(n);
  }

  // The network's own input batch (inputs() x max_batch(), column-major,
  // leading dimension inputs()): fill its first n columns, then call
  // forward_inputs(n), which saves forward_batch's copy.
  [[nodiscard]] T* batch_inputs() { return acts_[0].data(); }

  // forward_batch on the first n columns of batch_inputs(). Returns the
  // outputs (outputs() x n, leading dimension outputs()), valid until the
  // next forward.
  const T* forward_inputs(int n) {
    if (n < 1 || n > max_batch_) {
      throw std::invalid_argument("mlp: batch of the wrong shape");
    }
    batch_ = n;
    for (int l = 0; l < layers(); ++l) {
      const Eigen::Index rows = sizes_[index(l) + 1];
      const Eigen::Index depth = sizes_[index(l)];
      kernel::gemm_nn<T>(rows, n, depth, weights(l).data(), rows, acts_[index(l)].data(), 1, depth,
                         acts_[index(l) + 1].data(), rows, bias(l).data(), l + 1 < layers());
    }
    return acts_.back().data();
  }

  // Backward pass of the last forward_batch, written out: given dL/d(output)
  // (outputs() x n) of its first n columns (n up to the batch: the rest of
  // the batch, e.g. the target network's states, takes no part), writes
  // dL/d(parameters) into grad (resized once to parameter_count()). For layer l with input a_{l-1},
  // pre-activation z_l = W_l a_{l-1} + b_l and delta_l = dL/dz_l:
  //   dL/dW_l = delta_l a_{l-1}^T,  dL/db_l = sum over the batch of delta_l,
  //   delta_{l-1} = (W_l^T delta_l) .* [a_{l-1} > 0]   (ReLU derivative).
  void backward(const Eigen::Ref<const Matrix>& dout, Vector& grad) {
    const Eigen::Index n = dout.cols();
    if (n < 1 || n > batch_ || dout.rows() != outputs()) {
      throw std::invalid_argument("mlp: backward without a matching forward_batch");
    }
    if (grad.size() != params_.size()) {
      grad.resize(params_.size());
    }
    deltas_.back().leftCols(n) = dout;
    for (int l = layers() - 1; l >= 0; --l) {
      const Eigen::Index rows = sizes_[index(l) + 1];
      const Eigen::Index depth = sizes_[index(l)];
      const T* delta = deltas_[index(l) + 1].data();  // rows x n
      const T* input = acts_[index(l)].data();        // depth x n
      if (rows < 8 && depth >= 32) {
        // A short layer (the outputs): dW^T = input delta^T has the tall
        // shape the kernels like; the same products summed in the same
        // order, so the same bits. B(k = sample, j = output) = delta[j + k rows].
        Matrix& gt = grad_t_[index(l)];
        kernel::gemm_nn<T>(depth, rows, n, input, depth, delta, rows, 1, gt.data(), depth);
        kernel::transpose<T>(depth, rows, gt.data(), depth, weights_in(grad, l).data(), rows);
      } else {
        // dW = delta input^T: B(k = sample, j = input unit) = input[j + k depth].
        kernel::gemm_nn<T>(rows, depth, n, delta, rows, input, depth, 1, weights_in(grad, l).data(),
                           rows);
      }
      // db = sum of the delta columns, added in sample order.
      const ConstMatrixMap delta_block(delta, rows, n);
      VectorMap db = bias_in(grad, l);
      db = delta_block.col(0);
      for (Eigen::Index b = 1; b < n; ++b) {
        db += delta_block.col(b);
      }
      if (l > 0) {
        // delta_{l-1} = W^T delta through a transposed copy of W, so the
        // product runs on the same kernel as the others. (Some operand of a
        // layer's backward pass has to be transposed, since dW sums over
        // the batch and W^T delta over the outputs; the copy is made in
        // registers, 8 x 8 at a time.)
        Matrix& wt = transposed_[index(l)];
        kernel::transpose<T>(rows, depth, weights(l).data(), rows, wt.data(), depth);
        T* previous = deltas_[index(l)].data();  // depth x n
        kernel::gemm_nn<T>(depth, n, rows, wt.data(), depth, delta, 1, rows, previous, depth);
        // ReLU derivative, branch-free (the activity pattern is random).
        MatrixMap previous_block(previous, depth, n);
        const ConstMatrixMap input_block(input, depth, n);
        previous_block.array() = (input_block.array() > T(0)).select(previous_block.array(), T(0));
      }
    }
  }

 private:
  [[nodiscard]] static std::size_t index(int l) { return static_cast<std::size_t>(l); }
  [[nodiscard]] Eigen::Index bias_offset(int l) const {
    return offsets_[index(l)] + static_cast<Eigen::Index>(sizes_[index(l) + 1]) * sizes_[index(l)];
  }

  std::vector<int> sizes_;
  int max_batch_;
  std::vector<Eigen::Index> offsets_;  // start of layer l in params_
  Vector params_;
  std::vector<Vector> single_;      // hidden activations of forward(), one per size
  std::vector<Matrix> acts_;        // activations of forward_batch(), inputs first
  std::vector<Matrix> deltas_;      // dL/dz per layer, for backward()
  std::vector<Matrix> transposed_;  // W_l^T, scratch of backward()
  std::vector<Matrix> grad_t_;      // dL/dW_l^T, scratch of backward()
  Eigen::Index batch_ = 0;          // columns of the last forward_batch
};

using Mlp = BasicMlp<float>;

// Text of a shape, e.g. "9-32-32-3", for messages.
inline std::string shape_text(const std::vector<int>& sizes) {
  std::string text;
  for (const int n : sizes) {
    if (!text.empty()) {
      text += '-';
    }
    text += std::to_string(n);
  }
  return text;
}

}  // namespace mrta::nn

#endif  // MRTA_NN_MLP_HPP
