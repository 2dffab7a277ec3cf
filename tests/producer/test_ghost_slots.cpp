// The ghost slots of the thread domains (threads > 1): after a list build their owners
// copy them; in the other steps a thread that reads them advances them in place from the
// forces their owners' kicks used (integrator.cpp: drift_ghosts). Either way every slot
// must hold its particle's records to the bit, or the forces would depend on the split.
#include <cstring>

#include <gtest/gtest.h>

#include "producer_test_util.hpp"

using namespace jamlines;
using namespace jamlines::producer;
using namespace jamlines::producer::testing;

namespace {

bool same_record(const Packed4& a, const Packed4& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }

}  // namespace

TEST(GhostSlots, AdvancedInPlaceTheyHoldTheirParticlesRecordsToTheBit) {
  for (int threads : {2, 3}) {
    SCOPED_TRACE(::testing::Message() << threads << " threads");
    // N = 800 at phi = 0.6, compressed a little every step: the box scale and the affine
    // rate enter the drift, and the list is rebuilt (slots copied) now and then.
    auto [p, box] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
    DynamicsParams dp;
    dp.contact = make_contact_params(scene_of(800, 0.41, 0.3), {}, 50.0);
    dp.skin = 0.1;
    dp.near_shell = 0.02;
    dp.threads = threads;
    Dynamics d(std::move(p), box, dp);
    double scale = 1.0;
    int advanced = 0, copied = 0;
    for (int k = 0; k < 600; ++k) {
      const std::int64_t builds = d.list().builds();
      const double next = scale * (1.0 - 4e-6);
      d.step(next, 0.5 * (scale + next), -4e-6 / dp.contact.dt);
      scale = next;
      (d.list().builds() == builds ? advanced : copied) += 1;
      const NeighborList& list = d.list();
      const std::size_t n = d.state().size();
      ASSERT_GT(list.ghosts(), 0u);
      const Packed4Array& pos = d.position_records();
      const Packed4Array& vel = d.velocity_records();
      ASSERT_GE(pos.size(), n + list.ghosts());
      for (std::size_t s = 0; s < list.ghosts(); ++s) {
        const std::uint32_t i = list.ghost_particles()[s];
        ASSERT_TRUE(same_record(pos[n + s], pos[i])) << "step " << k + 1 << ", slot " << s << " (particle " << i << ")";
        ASSERT_TRUE(same_record(vel[n + s], vel[i])) << "step " << k + 1 << ", slot " << s << " (particle " << i << ")";
      }
    }
    EXPECT_GT(advanced, 300);  // most steps advance the slots in place
    EXPECT_GT(copied, 0);      // and some rebuild the list (the slots copied)
  }
}
