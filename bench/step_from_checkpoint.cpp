// step_from_checkpoint: the integrator's steps (Dynamics::advance, calls of up to 64 steps as
// the producer's run loop makes them) at a fixed box from the state of a jamlines-produce
// checkpoint (OUTPUT.ckpt, e.g. left by interrupting a run with SIGINT in the cycle), timed
// as the minimum over many short blocks: a machine's speed can drift by more than the changes
// being measured, and a slow stretch only makes blocks slower, so the fastest block is the
// most repeatable figure. For A/B comparisons of the pair loop and the integrator
// (producer/README_producer.md, "Performance"); not a test.
//
// Usage: step_from_checkpoint CKPT --n N --delta D --xs X [--blocks B]
//          [--steps S] [--skin F] [--near-shell F] [--dt-factor F] [--builds]
// --builds times the neighbour-list build at that state instead (steps = builds per block).
// The scene flags must be those of the run that wrote CKPT (the particle count is checked).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "producer/checkpoint.hpp"
#include "producer/contact_model.hpp"
#include "producer/integrator.hpp"
#include "producer/run.hpp"
#include "producer/scene.hpp"

int main(int argc, char** argv) {
  using namespace jamlines::producer;
  std::string path;
  SceneParams sp;
  int blocks = 40, steps = 100, warm = 200;
  bool builds = false;
  double skin = RunOptions{}.skin, near_shell = RunOptions{}.near_shell, dt_factor = RunOptions{}.dt_factor;
  CLI::App app{"step_from_checkpoint: minimum time per Dynamics::step at a fixed box from a checkpoint's state"};
  app.add_option("checkpoint", path, "a jamlines-produce checkpoint (OUTPUT.ckpt)")->required();
  app.add_option("--n", sp.n, "N of the run that wrote it")->required();
  app.add_option("--delta", sp.delta, "delta of that run")->required();
  app.add_option("--xs", sp.x_s, "X_S of that run")->required();
  app.add_option("--blocks", blocks, "timed blocks (the minimum is reported)")->capture_default_str()->check(CLI::Range(1, 100000));
  app.add_option("--steps", steps, "steps per block")->capture_default_str()->check(CLI::Range(1, 100000000));
  app.add_option("--warm", warm, "untimed steps first")->capture_default_str()->check(CLI::Range(0, 100000000));
  app.add_option("--skin", skin, "Verlet skin, units of the smallest diameter present (as jamlines-produce)")
      ->capture_default_str();
  app.add_option("--near-shell", near_shell, "near-list shell, same unit (as jamlines-produce; 0: none)")
      ->capture_default_str();
  app.add_flag("--builds", builds, "time NeighborList::build at the state (a copy of the dynamics' list) instead of the step");
  app.add_option("--dt-factor", dt_factor, "dt = t_c / dt-factor (as jamlines-produce)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const Checkpoint c = load_checkpoint(path);
    sp.validate();
    const Scene scene = make_scene(sp);
    Particles p = Particles::of_scene(scene);
    load_particles(c, p);  // throws if N differs
    DynamicsParams dp;
    dp.contact = make_contact_params(scene, ContactMaterial{}, dt_factor);
    dp.gamma_b = ContactMaterial{}.gamma_n;  // jamlines-produce's default: gamma_b = gamma_n
    const double unit = scene.n_small > 0 ? 2.0 * scene.r_small : 2.0 * scene.r_large;
    dp.skin = skin * unit;
    dp.near_shell = near_shell * unit;
    const jamlines::Box box({c.ref_edges[0] * c.scale, c.ref_edges[1] * c.scale, c.ref_edges[2] * c.scale});
    Dynamics d(p, box, dp);
    // Blocks of steps at the fixed box in one Dynamics::advance call each, as the producer's
    // run loop makes them (up to 64 steps a call).
    const Dynamics::StepBox fixed{d.scale(), d.scale(), 0.0};
    const std::vector<Dynamics::StepBox> boxes(64, fixed);
    auto run_steps = [&](int count) {
      for (int done = 0; done < count;) {
        const int len = std::min(64, count - done);
        StepReport rep;
        if (d.advance(boxes.data(), static_cast<std::size_t>(len), false, INFINITY, rep) != static_cast<std::size_t>(len))
          throw std::runtime_error("the dynamics became non-finite");
        done += len;
      }
    };
    run_steps(warm);
    double best = INFINITY;
    if (builds) {
      NeighborList list = d.list();
      double sum = 0.0;
      for (int b = 0; b < blocks; ++b) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int s = 0; s < steps; ++s) list.build(d.particles(), d.box());
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
        best = std::min(best, t);
        sum += t;
      }
      std::printf("%s: %.1f us per list build (fastest of %d blocks of %d; mean %.1f us), %zu pairs\n", path.c_str(),
                  best * 1e6, blocks, steps, sum / blocks * 1e6, list.pairs());
      return 0;
    }
    double total = 0.0;
    for (int b = 0; b < blocks; ++b) {
      const auto t0 = std::chrono::steady_clock::now();
      run_steps(steps);
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
      best = std::min(best, t);
      total += t;
    }
    if (!std::isfinite(d.particles().x[0])) throw std::runtime_error("the dynamics became non-finite");
    std::printf("%s: %.1f us per step (fastest of %d blocks of %d; mean %.1f us), %.3e particle-steps/s, %lld list "
                "builds, %lld near-list builds\n",
                path.c_str(), best * 1e6, blocks, steps, total / blocks * 1e6, static_cast<double>(sp.n) / best,
                static_cast<long long>(d.list().builds()), static_cast<long long>(d.near_builds()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "step_from_checkpoint: %s\n", e.what());
    return 1;
  }
  return 0;
}
