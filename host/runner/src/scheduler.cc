#include "scheduler.h"

#include "clothmpc/runner/modelled_optimiser.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace clothmpc::runner {

void Scheduler::Run(ControlSteps& steps, Kpis& kpis) {
  kpis.steps = kpis.steps_planned = num_steps_;
  if (wall_) {
    RunWall(steps, kpis);
  } else if (solve_time_s_ > 0) {
    RunModelled(steps, kpis);
  } else {
    RunDeterministic(steps, kpis);
  }
}

// The deterministic clock: each step's solve runs inline and its sequence plays at once.
void Scheduler::RunDeterministic(ControlSteps& steps, Kpis& kpis) {
  for (int k = 0; k < num_steps_; ++k) {
    if (steps.Interrupted(k)) break;
    const mpc::PlanRequest req = steps.Request(k);
    SolveOutcome s = steps.Solve(req, 0.0, nullptr);
    steps.Finished(s);
    steps.Step(k, s.usable ? &s.sequence : nullptr, false, &s);
  }
}

// The deterministic clock with a modelled solve time: each solve still runs inline (the run
// stays reproducible), but its sequence reaches the loop when the robot's computer would have
// finished it, and the optimiser takes no request until then.
void Scheduler::RunModelled(ControlSteps& steps, Kpis& kpis) {
  ModelledOptimiser<SolveOutcome> optimiser(solve_time_s_, ts_s_, hard_limit_s_);
  for (int k = 0; k < num_steps_; ++k) {
    if (steps.Interrupted(k)) break;
    std::optional<SolveOutcome> finished = optimiser.Arrived(k);
    if (finished) steps.Finished(*finished);
    if (optimiser.Free(k)) {
      SolveOutcome s = steps.Solve(steps.Request(k), 0.0, nullptr);
      if (optimiser.Take(k)) {
        optimiser.Hold(std::move(s));
      } else {  // past the hard limit: dropped, as the authors' node drops it
        s.usable = false;
        s.timed_out = true;
        steps.Finished(s);
      }
    }
    mpc::Sequence* fresh = finished && finished->usable ? &finished->sequence : nullptr;
    steps.Step(k, fresh, time_align_, finished ? &*finished : nullptr);
  }
}

// The paper's real-time scheme (Sec. III-C): the optimiser runs on its own thread and
// publishes whole sequences; the loop outputs one input every Ts from the newest one, plays it
// on while solves are late (up to Hp steps, then holds), and drops any solve that reaches the
// hard limit Ts Hp / 4.
void Scheduler::RunWall(ControlSteps& steps, Kpis& kpis) {
  // The state shared with the optimiser thread lives on the heap, owned by both: a solver
  // that never returns (a hang past the hard limit) makes the loop abandon the thread
  // (kpis.solver_abandoned), which then must not find this frame gone.
  struct Shared {
    std::mutex mu;
    std::condition_variable cv;
    std::optional<mpc::PlanRequest> pending;
    std::optional<SolveOutcome> newest;
    std::vector<SolveOutcome> finished;  // for Finished() on the loop thread
    std::atomic<bool> stop{false};
    std::exception_ptr failure;
    StopContext stop_ctx;
    bool done = false;
  };
  auto sh = std::make_shared<Shared>();
  sh->stop_ctx.abort = &sh->stop;
  const double hard_limit_s = hard_limit_s_;

  std::thread optimiser([&steps, sh, hard_limit_s] {
    try {
      while (true) {
        mpc::PlanRequest req;
        {
          std::unique_lock<std::mutex> lock(sh->mu);
          sh->cv.wait(lock, [&] { return sh->stop.load() || sh->pending.has_value(); });
          if (sh->stop.load()) break;
          req = std::move(*sh->pending);
          sh->pending.reset();
        }
        SolveOutcome s = steps.Solve(req, hard_limit_s, &sh->stop_ctx);
        std::lock_guard<std::mutex> lock(sh->mu);
        sh->finished.push_back(s);
        if (s.usable) sh->newest = std::move(s);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(sh->mu);
      sh->failure = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(sh->mu);
    sh->done = true;
    sh->cv.notify_all();
  });
  // Stops the optimiser; joins it if it returns within the grace time, else abandons it.
  auto finish = [&] {
    sh->stop = true;
    sh->cv.notify_all();
    const double grace_s = std::max(1.0, 10 * hard_limit_s);
    std::unique_lock<std::mutex> lock(sh->mu);
    if (sh->cv.wait_for(lock, std::chrono::duration<double>(grace_s), [&] { return sh->done; })) {
      lock.unlock();
      optimiser.join();
    } else {
      optimiser.detach();
      kpis.solver_abandoned = true;
    }
  };

  const Clock::time_point started = Clock::now();
  try {
    for (int k = 0; k < num_steps_; ++k) {
      std::this_thread::sleep_until(
          started + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(k * ts_s_)));
      if (steps.Interrupted(k)) break;
      std::optional<mpc::Sequence> fresh;
      std::optional<SolveOutcome> last_finished;
      {
        std::lock_guard<std::mutex> lock(sh->mu);
        if (sh->failure) std::rethrow_exception(sh->failure);
        for (const SolveOutcome& s : sh->finished) steps.Finished(s);
        if (!sh->finished.empty()) last_finished = sh->finished.back();
        sh->finished.clear();
        if (sh->newest) {
          fresh = std::move(sh->newest->sequence);
          sh->newest.reset();
        }
        sh->pending = steps.Request(k);  // the latest request replaces an untaken one
      }
      sh->cv.notify_one();
      steps.Step(k, fresh ? &*fresh : nullptr, time_align_, last_finished ? &*last_finished : nullptr);
    }
  } catch (...) {
    finish();
    throw;
  }
  finish();
  std::lock_guard<std::mutex> lock(sh->mu);
  for (const SolveOutcome& s : sh->finished) steps.Finished(s);
  if (kpis.solver_abandoned) {
    // The solve still running never reported: count it as a timeout.
    ++kpis.solves;
    ++kpis.timeouts;
  }
}

}  // namespace clothmpc::runner
