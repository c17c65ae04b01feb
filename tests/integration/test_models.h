// Model entries the integration tests share.
#ifndef CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_
#define CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_

#include <nlohmann/json.hpp>

namespace clothmpc::testing {

/// The linear SOM of configs/sim_lin.json (the authors' n 4, 20 ms LUT row), world frame.
inline nlohmann::json LinearComN4Ts20() {
  return {{"plugin", "model/linear_com"}, {"n_rows", 4},
          {"stiffness_n_per_m", {-41.7998405537012, -39.1879707090799, -91.4967890838762}},
          {"damping_n_s_per_m", {-1.72864429464933, -1.33085664353071, -2.2554123678956}},
          {"delta_l0z_m", 0.0709542759848484}, {"local_frame", false}};
}

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_
