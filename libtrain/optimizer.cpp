#include "xyolo/train/optimizer.h"

#include <cmath>

namespace xyolo::train {

void sgd_update(std::vector<float>& w, std::vector<float>& gradient, std::vector<float>& v,
                float rate, float momentum, float decay, int images) {
  v.resize(w.size(), 0.f);
  const float step = rate / float(images), weight_decay = decay * float(images);
  for (size_t i = 0; i < w.size(); ++i) {
    v[i] += -gradient[i] - weight_decay * w[i];
    w[i] += step * v[i];
    v[i] *= momentum;
    gradient[i] = 0;  // used: zeroed for the next step
  }
}

float learning_rate(const infer::NetOptions& net, int batch_number) {
  if (batch_number < net.burn_in)
    return net.learning_rate * std::pow(float(batch_number) / net.burn_in, net.power);
  float rate = net.learning_rate;
  if (net.policy == "steps")
    for (size_t i = 0; i < net.steps.size(); ++i) {
      if (net.steps[i] > batch_number) return rate;
      rate *= net.scales[i];
    }
  return rate;
}

}  // namespace xyolo::train
