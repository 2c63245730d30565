// Darknet's SGD and learning-rate schedule (src/convolutional_layer.c update_convolutional_layer,
// src/network.c get_current_rate), with true gradients: our `gradient` is Darknet's -delta.
#pragma once

#include <vector>

#include "xyolo/infer/network.h"

namespace xyolo::train {

// One parameter tensor's SGD state. Per update, with B = batch x subdivisions images:
//   momentum_buffer += -gradient - (decay ? decay * B * w : 0)
//   w += rate / B * momentum_buffer
//   momentum_buffer *= momentum
// Darknet applies decay to convolution weights only, not to biases or batch-norm scales.
void sgd_update(std::vector<float>& weights, std::vector<float>& gradient,
                std::vector<float>& momentum_buffer, float rate, float momentum, float decay,
                int images_per_update);

// The learning rate at update `batch_number` (1 at the first update): burn-in
// rate * (batch_number / burn_in)^power below burn_in, then policy steps (rate times every scale
// whose step is <= batch_number) or constant.
float learning_rate(const infer::NetOptions& net, int batch_number);

}  // namespace xyolo::train
