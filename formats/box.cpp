// box: validation of the edges; the hot members are inline in box.hpp.
#include "formats/box.hpp"

#include <fmt/core.h>

#include <stdexcept>
#include <string>

namespace jamlines {

Box::Box(const Vec3& edges) : edges_(edges) {
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(edges[a]) || edges[a] <= 0.0)
      throw std::invalid_argument("box edge " + std::to_string(a) + " must be finite and > 0, got " +
                                  std::to_string(edges[a]));
    inv_[a] = 1.0 / edges[a];
  }
}

std::string far_outside_message(const Box& box, const Vec3& x) {
  return fmt::format("position ({:g}, {:g}, {:g}) lies {:.3g} box edges outside the box (more than {:g}): a broken "
                     "coordinate, not a periodic image",
                     x[0], x[1], x[2], box.edges_away(x), Box::kMaxEdgesAway);
}

}  // namespace jamlines
