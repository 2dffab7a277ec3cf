// rattlers: `jamlines rattlers FILE --frame K -o out.tsv`: per particle its species, contact
// number, k-core number and rattler flag (for pictures and checks).
#include <fmt/core.h>
#include <optional>
#include <string>

#include "analysis/cli/output_file.hpp"
#include "analysis/cli/integer_flag.hpp"
#include "analysis/cli/read_flags.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/series.hpp"
#include "formats/error.hpp"
#include "formats/lammps_dump.hpp"

namespace jamlines::cli {
namespace {

struct RattlersArgs {
  std::string file, output;
  std::optional<std::size_t> frame;
  std::optional<std::int64_t> step;
  int k = 4;
  ReadFlags read;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<RattlersArgs>();
  sub.add_option("FILE", a->file, "trajectory: H5MD, LAMMPS dump or MercuryDPM .data")->required();
  auto* fr = sub.add_option("--frame", a->frame, "frame index (0-based); one of --frame, --step is required")
                 ->check(integer_in(0));
  auto* st = sub.add_option("--step", a->step, "the frame with this simulation step (instead of --frame)");
  fr->excludes(st);
  st->excludes(fr);
  sub.add_option("-o,--output", a->output, "TSV to write, one row per particle ('-' for stdout)")->required();
  sub.add_option("--k", a->k, "rattlers: particles with fewer than k contacts are removed recursively")
      ->default_val(4)
      ->check(integer_in(1, INT32_MAX));
  a->read.add_to(sub);
  return [a] {
    if (!a->frame && !a->step) throw std::invalid_argument("give --frame K or --step S");
    analysis::RattlerOptions ro{a->k};
    ro.validate();
    if (a->output != "-") refuse_overwriting_input("-o", a->output, {a->file});
    auto reader = open_any(a->file, a->read.options());
    for (const auto& w : reader->warnings()) fmt::print(stderr, "jamlines rattlers: warning: {}\n", w);
    const std::size_t k = a->step ? analysis::find_frame_by_step(*reader, *a->step) : *a->frame;
    analysis::check_frame_index(*reader, k);
    const Frame frame = reader->read_frame(k);
    const RunInfo& info = reader->info();
    analysis::ContactNetwork net;
    analysis::Rattlers rat(ro);
    try {
      net.compute(info, frame);
      rat.compute(net);
    } catch (const std::exception& e) {
      throw FormatError(info.path, e.what(), static_cast<std::int64_t>(k));
    }
    // LAMMPS dumps: also the atom id, so that rows can be matched with the dump.
    const auto* dump = dynamic_cast<const LammpsDumpReader*>(reader.get());
    std::string text = fmt::format(
        "# jamlines rattlers: {} ({}), frame {} (step {}, time {}, phase {}), k = {}\n"
        "# index: particle index (0-based, file order; LAMMPS: ascending atom id); id: LAMMPS atom id, else index\n"
        "# species L/S; radius, x, y, z in file units; Z: contacts (overlap > 0); core: k-core number;\n"
        "# rattler: 1 if core < k (removed by recursive pruning of particles with fewer than k contacts)\n"
        "index\tid\tspecies\tradius\tx\ty\tz\tZ\tcore\trattler\n",
        info.path, info.format, k, frame.step, frame.time, to_string(frame.phase), a->k);
    const auto& deg = net.degree();
    const auto& core = rat.core_number();
    for (std::size_t i = 0; i < info.size(); ++i) {
      const auto id = dump ? dump->atom_ids()[i] : static_cast<std::int64_t>(i);
      fmt::format_to(std::back_inserter(text), "{}\t{}\t{}\t{:.17g}\t{:.17g}\t{:.17g}\t{:.17g}\t{}\t{}\t{}\n", i, id,
                     info.species[i] == Species::Large ? "L" : "S", info.radius[i], frame.position[i][0],
                     frame.position[i][1], frame.position[i][2], deg[i], core[i], rat.is_rattler(i) ? 1 : 0);
    }
    if (a->output == "-") {
      fmt::print("{}", text);
      return 0;
    }
    write_output("-o", a->output, {a->file}, [&](std::ostream& out) { out << text; });
    fmt::print(stderr, "jamlines rattlers: {} particles, {} rattlers (k = {}) -> {}\n", info.size(),
               info.size() - rat.non_rattler_count(), a->k, a->output);
    return 0;
  };
}

const Registration reg{"rattlers", "per particle of one frame: species, contact number, k-core number, rattler flag",
                       setup};

}  // namespace
}  // namespace jamlines::cli
