// The authors' LUT row n 4, Ts 0.02 s, copied from the CSV (docs/method.md §1.8) in full
// precision: the parameters the tests compute with and the benchmark's sparsity comes from.
#ifndef CLOTHMPC_LINEAR_COM_TESTS_LUT_N4_TS002_H_
#define CLOTHMPC_LINEAR_COM_TESTS_LUT_N4_TS002_H_

#include "linear_cloth_model.h"

namespace clothmpc::linear_com {

inline Params LutN4Ts002() {
  Params p;
  p.stiffness_n_per_m = {-41.7998405537012, -39.1879707090799, -91.4967890838762};
  p.damping_n_s_per_m = {-1.72864429464933, -1.33085664353071, -2.2554123678956};
  p.delta_l0z_m = 0.0709542759848484;
  return p;
}

}  // namespace clothmpc::linear_com

#endif  // CLOTHMPC_LINEAR_COM_TESTS_LUT_N4_TS002_H_
