# solver/nlopt: the MPC open-loop problem solved by an NLopt algorithm (SLSQP by default). The
# authors' solver is Ipopt (solver/ipopt); this one is the comparison of docs/method.md §8.
clothmpc_add_plugin(solver nlopt
  SOURCES src/plugin.cc src/nlopt_solver.cc src/algorithms.cc src/settings.cc
  LINK NLopt::nlopt Eigen3::Eigen clothmpc::plugin_kit)
