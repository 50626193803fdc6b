// BatchLog: batches round-trip, and records logged before
// TransitionBatch.incarnation_first_seq existed still decode (as 0).
#include "storage/batch_log.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/wire_codec.h"
#include "tests/common/batches.h"

namespace mtq::storage {
namespace {

wire::TransitionBatch WireBatch(uint64_t first_seq, uint64_t incarnation) {
  Batch b = testing::MakeBatch(8, 2, 100.f);
  for (int i = 0; i < b.size; ++i) b.terminal[i] = 1;  // nonzero to the last byte
  wire::TransitionBatch w;
  BatchToWire(b, first_seq, &w);
  w.incarnation_first_seq(incarnation);
  return w;
}

TEST(BatchLogTest, BatchesRoundTripWithTheirIncarnation) {
  testing::TempDir tmp;
  {
    BatchLog log(tmp / "log", 16);
    EXPECT_TRUE(log.Recover().empty());
    log.Append(WireBatch(5000, 4990));
  }
  BatchLog log(tmp / "log", 16);
  const auto back = log.Recover();
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].first_transition_seq(), 5000u);
  EXPECT_EQ(back[0].incarnation_first_seq(), 4990u);
}

// The CDR bytes an earlier build wrote: the same batch, ending after the
// terminal flags (no alignment, no incarnation_first_seq).
TEST(BatchLogTest, RecordsOfEarlierBuildsDecodeWithIncarnationZero) {
  testing::TempDir tmp;
  wire::TransitionBatch w = WireBatch(7000, 0);
  wire::TransitionBatchPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t p(type.getSerializedSizeProvider(&w)());
  ASSERT_TRUE(type.serialize(&w, &p));
  uint32_t old_length = p.length;
  while (old_length > 0 && p.data[old_length - 1] == 0) --old_length;  // the zero field and pad
  ASSERT_LT(old_length, p.length);
  ASSERT_EQ(p.data[old_length - 1], 1) << "the last terminal flag";
  {
    Wal wal(Wal::Options{tmp / "log", 1u << 20, 0});
    wal.Append(std::string_view(reinterpret_cast<const char*>(p.data), old_length), Wal::Key{0, 0});
    wal.Flush();
  }
  BatchLog log(tmp / "log", 16);
  const auto back = log.Recover();
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].first_transition_seq(), 7000u);
  EXPECT_EQ(back[0].incarnation_first_seq(), 0u);
  EXPECT_EQ(back[0].count(), 8u);
  EXPECT_EQ(back[0].obs(), w.obs());
  EXPECT_EQ(back[0].terminal(), w.terminal());
}

}  // namespace
}  // namespace mtq::storage
