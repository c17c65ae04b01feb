// Model entries the integration tests share.
#ifndef CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_
#define CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::testing {

/// The linear SOM of configs/sim_lin.json (the authors' n 4, 20 ms LUT row), world frame.
inline nlohmann::json LinearComN4Ts20() {
  return {{"plugin", "model/linear_com"}, {"n_rows", 4},
          {"stiffness_n_per_m", {-41.7998405537012, -39.1879707090799, -91.4967890838762}},
          {"damping_n_s_per_m", {-1.72864429464933, -1.33085664353071, -2.2554123678956}},
          {"delta_l0z_m", 0.0709542759848484}, {"local_frame", false}};
}

/// The --set overrides of configs/paper/sim_lin_traj6.json that make bench_mpc's n 10 loop (rows
/// "n:10-ts10"): the LUT's n 7 row of Ts 10 ms written out on a 10 x 10 mesh, COM and SOM alike,
/// at Ts 10 ms and Hp 50, where it tracks (docs/results.md, "An n 10 loop that tracks"). The LUT
/// has no n 10 row (docs/method.md §1.8).
inline std::vector<std::string> N10LoopOverrides() {
  std::vector<std::string> overrides = {"/controller/ts_s=0.01", "/controller/horizon_steps=50"};
  for (const std::string model : {"/com", "/som"}) {
    overrides.push_back(model + "/n_rows=10");
    overrides.push_back(model + "/stiffness_n_per_m=[-158.660823064454,-101.557234099259,-295.835820532978]");
    overrides.push_back(model + "/damping_n_s_per_m=[-3.25292489651444,-2.94978411015342,-3.95719901343738]");
    overrides.push_back(model + "/delta_l0z_m=0.097232721019398");
  }
  return overrides;
}

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTS_INTEGRATION_TEST_MODELS_H_
