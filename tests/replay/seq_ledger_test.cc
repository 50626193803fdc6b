// SeqLedger: a new incarnation is no gap, a hole inside one is; rejected rows
// are not gaps; rows of an unknown incarnation go to the actor's newest one.
#include "replay_server/seq_ledger.h"

#include <gtest/gtest.h>

#include "core/json.h"

namespace mtq::replay {
namespace {

TEST(SeqLedgerTest, IncarnationsAreCountedApartAndOnlyHolesInsideOneAreGaps) {
  SeqLedger ledger;
  for (uint64_t s = 1000; s < 1100; ++s) ledger.Record(1, 1000, s, true);
  // The actor restarts at 5000 (its time-based base): no gap between them.
  EXPECT_TRUE(ledger.IsNew(1, 5000));
  ledger.Start({1, 5000});
  for (uint64_t s = 5000; s < 5050; ++s) ledger.Record(1, 5000, s, true);
  // 5050..5059 never arrive; one row is invalid.
  ledger.Record(1, 5000, 5060, false);
  for (uint64_t s = 5061; s < 5070; ++s) ledger.Record(1, 5000, s, true);
  // A late row of the first incarnation is counted there.
  ledger.Record(1, 1000, 1100, true);
  const auto t = ledger.totals();
  EXPECT_EQ(t.accepted, 100u + 50u + 9u + 1u);
  EXPECT_EQ(t.rejected, 1u);
  EXPECT_EQ(t.gaps, 10u);
  const auto& a = ledger.accounts();
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.at({1, 1000}).next_seq, 1101u);
  EXPECT_EQ(a.at({1, 1000}).gaps, 0u);
  const storage::SeqAccount& second = a.at({1, 5000});
  EXPECT_EQ(second.accepted + second.rejected + second.gaps, second.next_seq - 5000);
  // A row below the account's mark was counted already.
  ledger.Record(1, 5000, 5001, true);
  EXPECT_EQ(ledger.totals().accepted, t.accepted);
}

TEST(SeqLedgerTest, RowsOfAnUnknownIncarnationGoToTheNewestAtOrBelowThem) {
  SeqLedger ledger;
  ledger.Record(3, 0, 100, true);  // first contact starts one: no gap
  ledger.Record(3, 0, 105, true);  // a jump without a known start is a gap
  ledger.Start({3, 9000});
  ledger.Record(3, 0, 9000, true);  // recovered WAL rows carry no start
  ledger.Record(3, 0, 106, true);   // and land in the incarnation they are of
  EXPECT_EQ(ledger.accounts().at({3, 100}).accepted, 3u);
  EXPECT_EQ(ledger.accounts().at({3, 100}).gaps, 4u);
  EXPECT_EQ(ledger.accounts().at({3, 9000}).accepted, 1u);
  // A start above the row is not this row's: treated as not known.
  ledger.Record(4, 500, 20, true);
  EXPECT_TRUE(ledger.IsNew(4, 500));
  EXPECT_FALSE(ledger.IsNew(4, 20));
}

TEST(SeqLedgerTest, RestoreReplacesAndJsonListsEveryIncarnation) {
  SeqLedger ledger;
  ledger.Record(1, 10, 10, true);
  storage::SeqAccounts saved;
  saved[{2, 50}] = {60, 8, 1, 1};
  ledger.Restore(saved);
  EXPECT_EQ(ledger.accounts(), saved);
  const Json j = ledger.ToJson();
  EXPECT_EQ(j.at("accepted"), 8);
  EXPECT_EQ(j.at("gaps"), 1);
  ASSERT_EQ(j.at("incarnations").size(), 1u);
  EXPECT_EQ(j.at("incarnations")[0].at("first_seq"), 50);
  EXPECT_EQ(j.at("incarnations")[0].at("next_seq"), 60);
}

// A sender minting incarnations cannot grow the status row without bound:
// the totals count every incarnation, the list only the newest.
TEST(SeqLedgerTest, JsonListsTheNewestIncarnationsAndCountsTheRest) {
  SeqLedger ledger;
  const size_t n = SeqLedger::kListed + 500;
  for (size_t i = 0; i < n; ++i) ledger.Record(7, 1000 * (i + 1), 1000 * (i + 1), true);
  const Json j = ledger.ToJson();
  EXPECT_EQ(j.at("accepted"), n);
  EXPECT_EQ(j.at("incarnations_total"), n);
  EXPECT_EQ(j.at("incarnations_omitted"), 500u);
  ASSERT_EQ(j.at("incarnations").size(), SeqLedger::kListed);
  EXPECT_EQ(j.at("incarnations")[0].at("first_seq"), 1000 * (n - SeqLedger::kListed + 1));
  EXPECT_EQ(j.at("incarnations").back().at("first_seq"), 1000 * n);
  EXPECT_LT(JsonText(j).size(), 16u << 10);
  // The control: under the bound, every incarnation is listed.
  SeqLedger few;
  few.Record(7, 10, 10, true);
  few.Record(8, 20, 20, true);
  EXPECT_EQ(few.ToJson().at("incarnations").size(), 2u);
  EXPECT_EQ(few.ToJson().at("incarnations_omitted"), 0u);
}

}  // namespace
}  // namespace mtq::replay
