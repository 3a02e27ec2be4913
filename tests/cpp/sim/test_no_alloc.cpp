// Stepping a warmed-up world and rendering into a sized image do not touch the heap (docs/style.rst 6):
// a counting operator new, and Bullet's own aligned allocator hooked to the same counter, prove it.
#include <d2f/sim/world.hpp>

#include <LinearMath/btAlignedAllocator.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "alloc_counter.hpp"
#include "no_malloc.hpp"
#include "sim/sim_support.hpp"

namespace {

void* counting_alloc(std::size_t size) {
  ++g_allocations;
  return std::malloc(size);
}
void counting_free(void* p) { std::free(p); }

struct HookBullet : ::testing::Environment {
  void SetUp() override { btAlignedAllocSetCustom(counting_alloc, counting_free); }
};
const auto* const kHook = ::testing::AddGlobalTestEnvironment(new HookBullet);

TEST(SimNoAlloc, SteppingAWarmWorldDoesNotAllocate) {
  for (const char* name : {"push_t", "bread_in_bowl", "open_door"}) {
    d2f::sim::World w = d2f::test::load_world(name, 1);
    w.step(240);  // contacts, islands and solver pools reach their steady size
    const long before = g_allocations.load(), mallocs_before = g_mallocs.load();
    d2f::test::NoEigenMalloc no_eigen_malloc;
    w.step(240);
    EXPECT_EQ(g_allocations.load() - before, 0) << name;
    EXPECT_EQ(g_mallocs.load() - mallocs_before, 0) << name;  // every malloc, in any library
    EXPECT_EQ(no_eigen_malloc.count(), 0) << name;
  }
}

TEST(SimNoAlloc, RenderingIntoASizedImageDoesNotAllocate) {
  d2f::sim::World w = d2f::test::load_world("bread_in_bowl", 1);
  w.step(240);
  d2f::sim::RgbdImage img;
  w.render(w.cameras()[0], img);
  const long before = g_allocations.load(), mallocs_before = g_mallocs.load();
  d2f::test::NoEigenMalloc no_eigen_malloc;
  w.render(w.cameras()[0], img);
  w.step(1);
  w.render(w.cameras()[0], img);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(g_mallocs.load() - mallocs_before, 0);  // every malloc, in any library
  EXPECT_EQ(no_eigen_malloc.count(), 0);
}

}  // namespace
