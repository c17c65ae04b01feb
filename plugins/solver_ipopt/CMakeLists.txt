# solver/ipopt: the MPC open-loop problem solved by Ipopt (interior point, exact Hessian), as the
# authors did through CasADi (docs/method.md §2.1).
clothmpc_add_plugin(solver ipopt
  SOURCES src/plugin.cc src/ipopt_solver.cc src/dense_tnlp.cc src/settings.cc
  LINK PkgConfig::IPOPT clothmpc::plugin_kit)
