// run_setup: what both protocol drivers derive from the options once (scene, contact
// constants, schedule, the file's parameters) and the resume bookkeeping they share.
#pragma once

#include <memory>
#include <string>

#include "formats/h5md_writer.hpp"
#include "producer/checkpoint.hpp"

#include "formats/snapshot.hpp"
#include "producer/contact_model.hpp"
#include "producer/protocol.hpp"
#include "producer/run.hpp"
#include "producer/scene.hpp"

namespace jamlines::producer {

/// Everything derived from the options once: scene, contact constants, protocol.
struct Setup {
  Scene scene;
  ContactModel::Params contact;
  Protocol protocol;
  double gamma_b;     // units of m_u / t_u
  double skin;        // units of 2 r_L
  double near_shell;  // units of 2 r_L
};

/// Validates every option (std::invalid_argument naming the flag) and derives the Setup.
Setup make_setup(const RunOptions& o);
/// The file's run information: species, radii and every parameter that made it (the
/// protocol's own keys only: a quasi-static file has no durations or time step).
RunInfo make_info(const RunOptions& o, const Setup& s);
/// A warning for a protocol so fast that the results depend strongly on its rate (empty:
/// none); make_info() records it as the parameter "warnings".
std::string protocol_warning(const Protocol& pr);
/// Canonical text of the parameters that determine the trajectory (resume must match).
std::string fingerprint(const Parameters& p);
/// The first differing key of two fingerprints with both values, for the resume error.
std::string first_difference(const std::string& a, const std::string& b);
/// Throws std::invalid_argument naming the first differing parameter when the checkpoint
/// was written with other parameters than those of fingerprint `fp`.
void require_same_parameters(const Checkpoint& c, const std::string& fp);
/// The columns both drivers write: observables of a frame, columns of a trace sample.
H5mdWriterOptions output_columns();
/// The output of the dynamic protocol: room for every frame its schedule can write (phase
/// ends and phi targets on both branches) and every trace sample, allocated up front.
H5mdWriterOptions output_options(const Protocol& pr);
/// The output of a resumed run as its checkpoint left it: the frames it counts, and the
/// trace samples after the last of them appended again; `room` as the run was started with.
std::unique_ptr<H5mdWriter> reopen_output(const std::string& output, const Checkpoint& c, const H5mdWriterOptions& room);
/// "1h02m", "3m05s", "12s" ("?" for a negative or non-finite time), for progress lines.
std::string duration(double seconds);

}  // namespace jamlines::producer
