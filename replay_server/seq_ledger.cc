#include "replay_server/seq_ledger.h"

namespace mtq::replay {

bool SeqLedger::IsNew(uint32_t actor, uint64_t first_seq) const {
  return accounts_.find({actor, first_seq}) == accounts_.end();
}

void SeqLedger::Start(const storage::IncarnationStart& start) {
  auto [it, added] = accounts_.try_emplace({start.actor, start.first_seq});
  if (added) it->second.next_seq = start.first_seq;
}

void SeqLedger::Record(uint32_t actor, uint64_t first_seq, uint64_t seq, bool accepted) {
  storage::SeqAccount* a = nullptr;
  if (first_seq != 0 && first_seq <= seq) {
    Start({actor, first_seq});
    a = &accounts_[{actor, first_seq}];
  } else {
    // The newest incarnation of this actor that starts at or below seq.
    auto it = accounts_.upper_bound({actor, seq});
    if (it != accounts_.begin() && std::prev(it)->first.first == actor) {
      a = &std::prev(it)->second;
    } else {
      Start({actor, seq});
      a = &accounts_[{actor, seq}];
    }
  }
  if (seq < a->next_seq) return;  // counted already
  a->gaps += seq - a->next_seq;
  a->next_seq = seq + 1;
  ++(accepted ? a->accepted : a->rejected);
}

SeqLedger::Totals SeqLedger::totals() const {
  Totals t;
  for (const auto& [key, a] : accounts_) {
    t.accepted += a.accepted;
    t.rejected += a.rejected;
    t.gaps += a.gaps;
  }
  return t;
}

Json SeqLedger::ToJson() const {
  const Totals t = totals();
  Json incarnations = Json::array();
  for (const auto& [key, a] : accounts_) {
    incarnations.push_back({{"actor", key.first},
                            {"first_seq", key.second},
                            {"next_seq", a.next_seq},
                            {"accepted", a.accepted},
                            {"rejected", a.rejected},
                            {"gaps", a.gaps}});
  }
  return Json{{"accepted", t.accepted},
              {"rejected", t.rejected},
              {"gaps", t.gaps},
              {"incarnations", incarnations}};
}

}  // namespace mtq::replay
